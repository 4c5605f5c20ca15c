// Properties of TendonMap: the R2 index finger against the paper's figures,
// random maps N = 1..6 in float and double against a null space known by
// construction, refusal of bad maps, and no heap allocation anywhere.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "random.hpp"
#include "random_maps.hpp"

namespace {

using tendon::MapStatus;
using tendon::TendonMap;

// ---------------------------------------------------------------- R2 index

TEST(R2IndexMap, MatchesNullSpaceOfEquation19) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  const Eigen::RowVector4d w19(0.347, 0.632, 0.490, 0.490);  // (19), three decimals
  EXPECT_LT((map->W() - w19).cwiseAbs().maxCoeff(), 1e-3) << map->W();
}

TEST(R2IndexMap, RadiiAreEquation18InMetres) {
  const auto r = tendon::presets::r2_index_radii<double>();
  EXPECT_DOUBLE_EQ(r(0, 0), 0.38e-2);
  EXPECT_DOUBLE_EQ(r(1, 1), -0.50e-2);
  EXPECT_DOUBLE_EQ(r(2, 2), 0.50e-2);
  EXPECT_DOUBLE_EQ(r(2, 0), 0.0);
}

TEST(R2IndexMap, IdentitiesHold) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  EXPECT_LT((map->R() * map->W().transpose()).norm(), 1e-15);
  EXPECT_NEAR(map->W().norm(), 1.0, 1e-14);
  EXPECT_LT((map->P() * map->P_inverse() - Eigen::Matrix4d::Identity()).norm(), 1e-13);
  EXPECT_LT((map->R() * map->pseudo_inverse() - Eigen::Matrix3d::Identity()).norm(), 1e-13);
  EXPECT_LT((map->RRt() - map->R() * map->R().transpose()).norm(), 1e-18);
}

TEST(R2IndexMap, ExistenceRatioOfCondition15) {
  const auto map = tendon::presets::r2_index<double>();
  ASSERT_TRUE(map.has_value());
  // max w / min w = 0.632 / 0.347 = 1.82 with the rounded (19).
  EXPECT_NEAR(map->w_ratio(), 1.819, 1e-3);
  // The paper: "a solution always exists given f_max > 16 N" for f_min = 8.9 N.
  EXPECT_NEAR(map->min_f_max(8.9), 16.2, 0.05);
  EXPECT_GT(map->min_f_max(8.9), 16.0);
}

TEST(R2IndexMap, FloatAgreesWithDouble) {
  const auto md = tendon::presets::r2_index<double>();
  const auto mf = tendon::presets::r2_index<float>();
  ASSERT_TRUE(md && mf);
  EXPECT_LT((mf->W().cast<double>() - md->W()).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((mf->P_inverse().cast<double>() - md->P_inverse()).cwiseAbs().maxCoeff(), 1e-6 * md->P_inverse().cwiseAbs().maxCoeff() * 10);
}

// ---------------------------------------------------------------- random maps

template <int N, class Scalar>
struct Shape {
  static constexpr int n = N;
  using scalar = Scalar;
};

template <class T>
class RandomMapTest : public ::testing::Test {};

using Shapes = ::testing::Types<Shape<1, double>, Shape<2, double>, Shape<3, double>, Shape<4, double>,
                                Shape<5, double>, Shape<6, double>, Shape<1, float>, Shape<2, float>,
                                Shape<3, float>, Shape<4, float>, Shape<5, float>, Shape<6, float>>;
TYPED_TEST_SUITE(RandomMapTest, Shapes);

// Tolerance on unit-scale quantities: the map is computed through R R^T, so
// errors grow with the square of the condition number (at most 30 here).
template <class Scalar>
double unit_tol(double cond) {
  return 64.0 * static_cast<double>(std::numeric_limits<Scalar>::epsilon()) * cond * cond;
}

TYPED_TEST(RandomMapTest, RecoversTheNullSpaceAndIdentities) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(100 + N + (sizeof(S) == 4 ? 50 : 0));
  const int cases = tendon_test::random_cases() / 4;
  for (int c = 0; c < cases; ++c) {
    const auto rm = tendon_test::random_map<N, S>(rng);
    MapStatus st = MapStatus::not_finite;
    const auto map = Map::create(rm.R, &st);
    ASSERT_EQ(st, MapStatus::ok) << "case " << c << "\n" << rm.R;
    ASSERT_TRUE(map.has_value());
    const double tol = unit_tol<S>(rm.condition);
    const auto Rd = rm.R.template cast<double>();
    const auto Wd = map->W().template cast<double>();
    // The all-positive unit null vector is unique: it must be the drawn one.
    EXPECT_LT((Wd.transpose() - rm.w.template cast<double>()).cwiseAbs().maxCoeff(), tol) << "case " << c;
    EXPECT_GT(map->W().minCoeff(), S(0));
    const double rscale = Rd.cwiseAbs().maxCoeff();
    EXPECT_LT((Rd * Wd.transpose()).cwiseAbs().maxCoeff(), tol * rscale);
    // Products with R^+ [1/m] carry its scale: W R^+ = 0 to eps |R^+|.
    const double ptol = tol * (1.0 + map->pseudo_inverse().template cast<double>().cwiseAbs().maxCoeff());
    using Id = Eigen::Matrix<double, N + 1, N + 1>;
    EXPECT_LT((map->P().template cast<double>() * map->P_inverse().template cast<double>() - Id::Identity())
                  .cwiseAbs()
                  .maxCoeff(),
              ptol);
    using IdN = Eigen::Matrix<double, N, N>;
    EXPECT_LT((Rd * map->pseudo_inverse().template cast<double>() - IdN::Identity()).cwiseAbs().maxCoeff(), ptol);
    EXPECT_NEAR(static_cast<double>(map->w_ratio()), rm.w.maxCoeff() / rm.w.minCoeff(),
                tol * static_cast<double>(rm.w.maxCoeff() / rm.w.minCoeff()) * 10.0);
  }
}

TYPED_TEST(RandomMapTest, SpaceMapsAreConsistent) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(200 + N + (sizeof(S) == 4 ? 50 : 0));
  std::uniform_real_distribution<double> uf(0.0, 100.0);
  const int cases = tendon_test::random_cases() / 4;
  for (int c = 0; c < cases; ++c) {
    const auto rm = tendon_test::random_map<N, S>(rng);
    const auto map = Map::create(rm.R);
    ASSERT_TRUE(map.has_value());
    typename Map::TendonVector f;
    for (int i = 0; i < N + 1; ++i) f(i) = static_cast<S>(uf(rng));
    const double tol = unit_tol<S>(rm.condition) * 100.0;  // tensions of ~100 N
    const auto tau_bar = map->augmented_torques(f);
    EXPECT_LT((map->tensions(tau_bar) - f).template cast<double>().cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((tau_bar.template head<N>() - map->joint_torques(f)).template cast<double>().cwiseAbs().maxCoeff(), 1e-12 + tol * 0.01);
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
    EXPECT_LT((x3 - map->R().transpose() * qbar.template head<N>()).template cast<double>().cwiseAbs().maxCoeff(), 1e-6);
  }
}

TYPED_TEST(RandomMapTest, ConstructionAndMapsDoNotAllocate) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(300 + N);
  const auto rm = tendon_test::random_map<N, S>(rng);
  typename Map::TendonVector f = Map::TendonVector::Constant(S(10));
  typename Map::AugmentedVector qbar = Map::AugmentedVector::Constant(S(0.1));
  typename Map::JointVector tau = Map::JointVector::Constant(S(0.05));
  MapStatus st = MapStatus::not_finite;
  std::optional<Map> map;
  S sink = 0;
  TENDON_EXPECT_NO_ALLOCATION({
    st = Map::check(rm.R);
    map = Map::create(rm.R, &st);
    sink += map->joint_torques(f).sum() + map->internal_tension(f) + map->augmented_torques(f).sum() +
            map->tensions(qbar).sum() + map->tensions(tau, S(3)).sum() + map->actuator_velocity(qbar).sum() +
            map->actuator_velocity(tau, S(0.1)).sum() + map->w_ratio() + map->min_f_max(S(2)) + map->w().sum();
  });
  EXPECT_EQ(st, MapStatus::ok);
  EXPECT_TRUE(std::isfinite(sink));
  // Refusals do not allocate either.
  auto bad = rm.R;
  bad(0, 0) = std::numeric_limits<S>::quiet_NaN();
  TENDON_EXPECT_NO_ALLOCATION(st = Map::check(bad));
  EXPECT_EQ(st, MapStatus::not_finite);
}

// ---------------------------------------------------------------- refusals

template <class T>
class RejectedMapTest : public ::testing::Test {};
TYPED_TEST_SUITE(RejectedMapTest, Shapes);

TYPED_TEST(RejectedMapTest, NonFiniteIsRefused) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(400 + N);
  for (S bad : {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                -std::numeric_limits<S>::infinity()}) {
    auto r = tendon_test::random_map<N, S>(rng).R;
    r(N - 1, N) = bad;
    MapStatus st = MapStatus::ok;
    EXPECT_FALSE(Map::create(r, &st).has_value());
    EXPECT_EQ(st, MapStatus::not_finite);
  }
}

TYPED_TEST(RejectedMapTest, RankDeficientIsRefused) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(500 + N);
  // A zero row (a joint no tendon acts on).
  auto r = tendon_test::random_map<N, S>(rng).R;
  r.row(0).setZero();
  MapStatus st = MapStatus::ok;
  EXPECT_FALSE(Map::create(r, &st).has_value());
  EXPECT_EQ(st, MapStatus::rank_deficient);
  // The all-zero map.
  EXPECT_EQ(Map::check(Map::RMatrix::Zero()), MapStatus::rank_deficient);
  if constexpr (N >= 2) {
    // Two joints driven identically (one row a multiple of another).
    r = tendon_test::random_map<N, S>(rng).R;
    r.row(N - 1) = S(-2) * r.row(0);
    EXPECT_EQ(Map::check(r), MapStatus::rank_deficient);
  }
}

TYPED_TEST(RejectedMapTest, MixedSignNullSpaceIsRefused) {
  constexpr int N = TypeParam::n;
  using S = typename TypeParam::scalar;
  using Map = TendonMap<N, S>;
  auto rng = tendon_test::make_rng(600 + N);
  // Build R orthogonal to a null vector with one negative element: no set
  // of pulling tensions can then hold every torque.
  for (int k = 0; k < N + 1; ++k) {
    auto rm = tendon_test::random_map<N, S>(rng);
    Eigen::Matrix<double, N + 1, 1> w = rm.w.template cast<double>();
    w(k) = -w(k);
    w.normalize();
    Eigen::Matrix<double, N, N + 1> m = rm.R.template cast<double>();
    const Eigen::Matrix<double, N, N + 1> r = m - (m * w) * w.transpose();
    MapStatus st = MapStatus::ok;
    EXPECT_FALSE(Map::create(r.template cast<S>(), &st).has_value()) << "negative element " << k;
    EXPECT_EQ(st, MapStatus::not_tendon_controllable) << "negative element " << k;
  }
}

TEST(RejectedMap, ZeroNullSpaceElementIsRefused) {
  // Tendon 3 alone drives joint 2: w_3 = 0, so no preload can keep it taut
  // without a torque on that joint.
  Eigen::Matrix<double, 2, 3> r;
  r << 0.01, -0.01, 0.0,
       0.0, 0.0, 0.01;
  tendon::MapStatus st = tendon::MapStatus::ok;
  EXPECT_FALSE(tendon::TendonMap<2>::create(r, &st).has_value());
  EXPECT_EQ(st, tendon::MapStatus::not_tendon_controllable);
}

TEST(MapStatus, EveryValueHasAName) {
  for (auto s : {MapStatus::ok, MapStatus::not_finite, MapStatus::rank_deficient, MapStatus::not_tendon_controllable,
                 MapStatus::out_of_range}) {
    EXPECT_STRNE(tendon::to_string(s), "unknown");
  }
}

TEST(R2IndexMap, SignOfWIsFixedPositive) {
  // Negating R negates nothing in the null space: W stays all-positive.
  auto r = tendon::presets::r2_index_radii<double>();
  const auto a = TendonMap<3>::create(r);
  const auto b = TendonMap<3>::create(-r);
  ASSERT_TRUE(a && b);
  EXPECT_LT((a->W() - b->W()).norm(), 1e-14);
}

}  // namespace
