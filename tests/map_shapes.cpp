// The per-shape half of the map properties (map_properties.hpp), compiled
// once per N: tests/CMakeLists.txt builds this file into one object per
// N = 1..6 with TENDON_TEST_SHAPE_N set, each holding both scalars.
//
// Each object also instantiates TendonMap<N, float> and <N, double>
// explicitly, so that every member compiles, not only those a test calls;
// the members the properties use are instantiated here anyway. N = 3 is
// instantiated once for all test binaries, in support/instances.cpp.
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include <gtest/gtest.h>
#include <tendon/tendon_map.hpp>

#include "alloc_probe.hpp"
#include "map_properties.hpp"
#include "random.hpp"
#include "random_maps.hpp"

#ifndef TENDON_TEST_SHAPE_N
#error "compile with TENDON_TEST_SHAPE_N (1..6): tests/CMakeLists.txt does"
#endif

#if TENDON_TEST_SHAPE_N == 3
#include "instances.hpp"
#else
template class tendon::TendonMap<TENDON_TEST_SHAPE_N, float>;
template class tendon::TendonMap<TENDON_TEST_SHAPE_N, double>;
#endif

namespace tendon_test::map_properties {

namespace {

template <class S>
double eps() {
  return static_cast<double>(std::numeric_limits<S>::epsilon());
}

template <int N, class S>
MapView view(const tendon::TendonMap<N, S>& map) {
  MapView v;
  v.R = map.R().template cast<double>();
  v.W = map.W().template cast<double>();
  v.P = map.P().template cast<double>();
  v.P_inverse = map.P_inverse().template cast<double>();
  v.pseudo_inverse = map.pseudo_inverse().template cast<double>();
  v.w_ratio = static_cast<double>(map.w_ratio());
  v.w_min = static_cast<double>(map.W().minCoeff());
  return v;
}

// assign() of r onto `m` (a valid map of another R): its status, and on a
// refusal `m` exactly as it was.
template <int N, class S>
tendon::MapStatus assign_onto(tendon::TendonMap<N, S>& m, const typename tendon::TendonMap<N, S>::RMatrix& r) {
  const tendon::TendonMap<N, S> before = m;
  const tendon::MapStatus st = m.assign(r);
  if (st != tendon::MapStatus::ok) {
    EXPECT_EQ(m.R(), before.R());
    EXPECT_EQ(m.W(), before.W());
    EXPECT_EQ(m.P(), before.P());
    EXPECT_EQ(m.P_inverse(), before.P_inverse());
    EXPECT_EQ(m.pseudo_inverse(), before.pseudo_inverse());
    EXPECT_EQ(m.RRt(), before.RRt());
  }
  return st;
}

// A valid map to assign onto.
template <int N, class S>
tendon::TendonMap<N, S> some_map(std::mt19937_64& rng) {
  return *tendon::TendonMap<N, S>::create(random_map<N, S>(rng).R);
}

}  // namespace

template <int N, class S>
void recovers_the_null_space_and_identities() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(100 + N + (sizeof(S) == 4 ? 50 : 0));
  const int cases = random_cases() / 4;
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng);
    tendon::MapStatus st = tendon::MapStatus::not_finite;
    const auto map = Map::create(rm.R, &st);
    ASSERT_EQ(st, tendon::MapStatus::ok) << "case " << c << "\n" << rm.R;
    ASSERT_TRUE(map.has_value());
    const S ratio = rm.w.maxCoeff() / rm.w.minCoeff();
    expect_null_space_and_identities(view(*map), rm.w.template cast<double>(), static_cast<double>(ratio), rm.condition,
                                     eps<S>(), c);
    // assign()'s closed form (the per-tick rebuild of a pose-dependent
    // finger) against the same null space, and against create().
    auto moved = some_map<N, S>(rng);
    ASSERT_EQ(assign_onto(moved, rm.R), tendon::MapStatus::ok) << "case " << c << "\n" << rm.R;
    expect_null_space_and_identities(view(moved), rm.w.template cast<double>(), static_cast<double>(ratio),
                                     rm.condition, eps<S>(), c);
    EXPECT_EQ(moved.R(), map->R());
    // R R^T summed in another order: a few ulps of its largest entry.
    EXPECT_LE((moved.RRt() - map->RRt()).template cast<double>().cwiseAbs().maxCoeff(),
              8.0 * eps<S>() * static_cast<double>(map->RRt().cwiseAbs().maxCoeff()));
    const double tol = unit_tol(eps<S>(), rm.condition);
    EXPECT_LT((moved.W() - map->W()).template cast<double>().cwiseAbs().maxCoeff(), tol) << "case " << c;
    EXPECT_LT((moved.pseudo_inverse() - map->pseudo_inverse()).template cast<double>().cwiseAbs().maxCoeff(),
              tol * static_cast<double>(map->pseudo_inverse().cwiseAbs().maxCoeff()))
        << "case " << c;
  }
}

template <int N, class S>
void space_maps_are_consistent() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(200 + N + (sizeof(S) == 4 ? 50 : 0));
  std::uniform_real_distribution<double> uf(0.0, 100.0);
  const int cases = random_cases() / 4;
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng);
    const auto map = Map::create(rm.R);
    ASSERT_TRUE(map.has_value());
    typename Map::TendonVector f;
    for (int i = 0; i < N + 1; ++i) f(i) = static_cast<S>(uf(rng));
    const double tol = unit_tol(eps<S>(), rm.condition) * 100.0;  // tensions of ~100 N
    const auto tau_bar = map->augmented_torques(f);
    EXPECT_LT((map->tensions(tau_bar) - f).template cast<double>().cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((tau_bar.template head<N>() - map->joint_torques(f)).template cast<double>().cwiseAbs().maxCoeff(),
              1e-12 + tol * 0.01);
    EXPECT_NEAR(static_cast<double>(tau_bar(N)), static_cast<double>(map->internal_tension(f)), tol);
    // (5): f = R^+ tau + W^T t reproduces f from its own torques and internal tension.
    const auto f5 = map->tensions(typename Map::JointVector(map->joint_torques(f)), map->internal_tension(f));
    EXPECT_LT((f5 - f).template cast<double>().cwiseAbs().maxCoeff(), tol);
    // (8): xdot = P^T qbar_dot, and its split form (6)-(7).
    typename Map::AugmentedVector qbar;
    for (int i = 0; i < N + 1; ++i) qbar(i) = static_cast<S>(uf(rng) / 100.0 - 0.5);
    const auto x1 = map->actuator_velocity(qbar);
    const auto x2 = map->actuator_velocity(typename Map::JointVector(qbar.template head<N>()), qbar(N));
    EXPECT_LT((x1 - x2).template cast<double>().cwiseAbs().maxCoeff(), 1e-5);
    // Inextensible tendons (theta_dot = 0): xdot = R^T qdot.
    const auto x3 = map->actuator_velocity(typename Map::JointVector(qbar.template head<N>()), S(0));
    EXPECT_LT((x3 - map->R().transpose() * qbar.template head<N>()).template cast<double>().cwiseAbs().maxCoeff(),
              1e-6);
  }
}

template <int N, class S>
void construction_and_maps_do_not_allocate() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(300 + N);
  const auto rm = random_map<N, S>(rng);
  typename Map::TendonVector f = Map::TendonVector::Constant(S(10));
  typename Map::AugmentedVector qbar = Map::AugmentedVector::Constant(S(0.1));
  typename Map::JointVector tau = Map::JointVector::Constant(S(0.05));
  tendon::MapStatus st = tendon::MapStatus::not_finite;
  std::optional<Map> map;
  S sink = 0;
  auto moved = some_map<N, S>(rng);
  tendon::MapStatus moved_st = tendon::MapStatus::not_finite;
  TENDON_EXPECT_NO_ALLOCATION({
    st = Map::check(rm.R);
    moved_st = moved.assign(rm.R);
    map = Map::create(rm.R, &st);
    sink += map->joint_torques(f).sum() + map->internal_tension(f) + map->augmented_torques(f).sum() +
            map->tensions(qbar).sum() + map->tensions(tau, S(3)).sum() + map->actuator_velocity(qbar).sum() +
            map->actuator_velocity(tau, S(0.1)).sum() + map->w_ratio() + map->min_f_max(S(2)) + map->w().sum();
  });
  EXPECT_EQ(st, tendon::MapStatus::ok);
  EXPECT_EQ(moved_st, tendon::MapStatus::ok);
  EXPECT_TRUE(std::isfinite(sink));
  // Refusals do not allocate either.
  auto bad = rm.R;
  bad(0, 0) = std::numeric_limits<S>::quiet_NaN();
  TENDON_EXPECT_NO_ALLOCATION({
    st = Map::check(bad);
    moved_st = moved.assign(bad);
  });
  EXPECT_EQ(st, tendon::MapStatus::not_finite);
  EXPECT_EQ(moved_st, tendon::MapStatus::not_finite);
}

template <int N, class S>
void non_finite_is_refused() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(400 + N);
  for (S bad :
       {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), -std::numeric_limits<S>::infinity()}) {
    auto r = random_map<N, S>(rng).R;
    r(N - 1, N) = bad;
    tendon::MapStatus st = tendon::MapStatus::ok;
    EXPECT_FALSE(Map::create(r, &st).has_value());
    EXPECT_EQ(st, tendon::MapStatus::not_finite);
    auto moved = some_map<N, S>(rng);
    EXPECT_EQ(assign_onto(moved, r), tendon::MapStatus::not_finite);
  }
}

template <int N, class S>
void rank_deficient_is_refused() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(500 + N);
  // A zero row (a joint no tendon acts on).
  auto r = random_map<N, S>(rng).R;
  r.row(0).setZero();
  tendon::MapStatus st = tendon::MapStatus::ok;
  EXPECT_FALSE(Map::create(r, &st).has_value());
  EXPECT_EQ(st, tendon::MapStatus::rank_deficient);
  auto moved = some_map<N, S>(rng);
  EXPECT_EQ(assign_onto(moved, r), tendon::MapStatus::rank_deficient);
  // The all-zero map.
  EXPECT_EQ(Map::check(Map::RMatrix::Zero()), tendon::MapStatus::rank_deficient);
  EXPECT_EQ(assign_onto(moved, Map::RMatrix::Zero()), tendon::MapStatus::rank_deficient);
  if constexpr (N >= 2) {
    // Two joints driven identically (one row a multiple of another).
    r = random_map<N, S>(rng).R;
    r.row(N - 1) = S(-2) * r.row(0);
    EXPECT_EQ(Map::check(r), tendon::MapStatus::rank_deficient);
    EXPECT_EQ(assign_onto(moved, r), tendon::MapStatus::rank_deficient);
  }
}

template <int N, class S>
void mixed_sign_null_space_is_refused() {
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(600 + N);
  // Build R orthogonal to a null vector with one negative element: no set
  // of pulling tensions can then hold every torque.
  for (int k = 0; k < N + 1; ++k) {
    auto rm = random_map<N, S>(rng);
    Eigen::Matrix<double, N + 1, 1> w = rm.w.template cast<double>();
    w(k) = -w(k);
    w.normalize();
    Eigen::Matrix<double, N, N + 1> m = rm.R.template cast<double>();
    const Eigen::Matrix<double, N, N + 1> r = m - (m * w) * w.transpose();
    tendon::MapStatus st = tendon::MapStatus::ok;
    EXPECT_FALSE(Map::create(r.template cast<S>(), &st).has_value()) << "negative element " << k;
    EXPECT_EQ(st, tendon::MapStatus::not_tendon_controllable) << "negative element " << k;
    auto moved = some_map<N, S>(rng);
    EXPECT_EQ(assign_onto(moved, typename Map::RMatrix(r.template cast<S>())),
              tendon::MapStatus::not_tendon_controllable)
        << "negative element " << k;
  }
}

#define TENDON_TEST_MAP_SHAPE(N, S)                             \
  template void recovers_the_null_space_and_identities<N, S>(); \
  template void space_maps_are_consistent<N, S>();              \
  template void construction_and_maps_do_not_allocate<N, S>();  \
  template void non_finite_is_refused<N, S>();                  \
  template void rank_deficient_is_refused<N, S>();              \
  template void mixed_sign_null_space_is_refused<N, S>();
TENDON_TEST_MAP_SHAPE(TENDON_TEST_SHAPE_N, double)
TENDON_TEST_MAP_SHAPE(TENDON_TEST_SHAPE_N, float)
#undef TENDON_TEST_MAP_SHAPE

}  // namespace tendon_test::map_properties
