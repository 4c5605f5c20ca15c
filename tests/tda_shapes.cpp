// The per-shape half of the TDA properties (tda_properties.hpp), compiled
// once per N: tests/CMakeLists.txt builds this file into one object per
// N = 1..6 with TENDON_TEST_SHAPE_N set, each holding both scalars.
//
// Each object also instantiates TensionDistribution<N, float> and
// <N, double> explicitly, so that every member compiles, not only those a
// test calls; the members the properties use are instantiated here anyway.
// N = 3 is instantiated once for all test binaries, in
// support/instances.cpp.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>
#include <tendon/tension_distribution.hpp>

#include "alloc_probe.hpp"
#include "random.hpp"
#include "random_maps.hpp"
#include "tda_properties.hpp"
#include "tda_reference.hpp"

#ifndef TENDON_TEST_SHAPE_N
#error "compile with TENDON_TEST_SHAPE_N (1..6): tests/CMakeLists.txt does"
#endif

#if TENDON_TEST_SHAPE_N == 3
#include "instances.hpp"
#else
template class tendon::TensionDistribution<TENDON_TEST_SHAPE_N, float>;
template class tendon::TensionDistribution<TENDON_TEST_SHAPE_N, double>;
template struct tendon::TdaResult<TENDON_TEST_SHAPE_N, float>;
template struct tendon::TdaResult<TENDON_TEST_SHAPE_N, double>;
#endif
#if TENDON_TEST_SHAPE_N == 1
template struct tendon::TensionLimits<float>;
template struct tendon::TensionLimits<double>;
#endif

namespace tendon_test {

namespace {

/// Random limits that satisfy (15): f_min = 0 in 10% of the cases, (15)
/// with equality in 10%, otherwise f_max = f_min ratio (1 + U(0.01, 5)).
template <int N, class S>
tendon::TensionLimits<S> draw_limits(std::mt19937_64& rng, const tendon::TendonMap<N, S>& map) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double kind = u01(rng);
  S f_min = S(0);
  if (kind >= 0.1) f_min = static_cast<S>(0.5 + 19.5 * u01(rng));
  S f_max;
  if (f_min == S(0)) {
    f_max = static_cast<S>(1.0 + 199.0 * u01(rng));
  } else if (kind < 0.2) {
    f_max = map.min_f_max(f_min);  // (15) with equality
  } else {
    f_max = static_cast<S>(static_cast<double>(map.min_f_max(f_min)) * (1.01 + 4.0 * u01(rng)));
  }
  return {f_min, f_max};
}

/// A random torque for the map, in its scalar.
template <int N, class S>
typename tendon::TendonMap<N, S>::JointVector draw_torque(std::mt19937_64& rng, const tendon::TendonMap<N, S>& map,
                                                          const tendon::TensionLimits<S>& lim, TorqueKind& kind) {
  const Eigen::MatrixXd r = map.R().template cast<double>();
  const Eigen::VectorXd tau =
      tendon_test::draw_torque(rng, r, static_cast<double>(lim.f_min), static_cast<double>(lim.f_max), kind);
  typename tendon::TendonMap<N, S>::JointVector out;
  for (int j = 0; j < N; ++j) out(j) = static_cast<S>(tau(j));
  return out;
}

template <int N, class S>
SolveView view(tendon::SolveStatus status, const tendon::TdaResult<N, S>& r) {
  SolveView v;
  v.status = status;
  v.f = r.f.template cast<double>();
  v.alpha = static_cast<double>(r.alpha);
  v.t = static_cast<double>(r.t);
  v.iterations = r.iterations;
  return v;
}

template <class Tda>
SolveView solve_view(const Tda& tda, const typename Tda::JointVector& tau) {
  typename Tda::Result r;
  const tendon::SolveStatus st = tda.solve(tau, r);
  return view(st, r);
}

constexpr tendon::Algorithm kAlgorithms[3] = {tendon::Algorithm::exact, tendon::Algorithm::paper,
                                              tendon::Algorithm::simplex};

}  // namespace

template <int N, class S>
void run_random_agreement(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  constexpr Tolerance tol = Tolerances<S>::value;
  auto rng = make_rng(salt);
  ErrorStats stats[3];
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, tol.max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::MatrixXd rd = map->R().template cast<double>();
    const Eigen::VectorXd taud = tau.template cast<double>();
    const double fmin = static_cast<double>(lim.f_min);
    const double fmax = static_cast<double>(lim.f_max);
    const ReferenceSolution ref = reference_by_vertices(rd, taud, fmin, fmax, tol.ref_feas_rel * fmax);
    ASSERT_TRUE(ref.ok) << "case " << c;
    const RangeAndNull vw = range_and_null(rd, taud);
    if (kind == TorqueKind::feasible && !std::is_same<S, float>::value) {
      EXPECT_EQ(ref.alpha, 1.0) << "case " << c << ": R f with f inside the box must be feasible";
    }
    for (int a = 0; a < 3; ++a) {
      // The paper algorithm with a cap it never needs: it must reach the optimum.
      const auto tda = Tda::create(*map, lim, {kAlgorithms[a], Tda::kMaxUsefulIterations});
      ASSERT_TRUE(tda.has_value());
      typename Tda::Result res;
      const tendon::SolveStatus st = tda->solve(tau, res);
      const std::string what = std::string(tendon::to_string(kAlgorithms[a])) + " case " + std::to_string(c) +
                               " (kind " + std::to_string(static_cast<int>(kind)) + ", f_min " + std::to_string(fmin) +
                               ", f_max " + std::to_string(fmax) + ")";
      // The status is solve()'s return value alone; it agrees with the result.
      EXPECT_EQ(st == tendon::SolveStatus::scaled, res.alpha < S(1)) << what;
      expect_solution(rd, fmin, fmax, taud, view(st, res), ref, vw, what, tol, stats[a]);
      // R f for an f 2% inside the box is met in full: alpha is exactly 1.
      if (kind == TorqueKind::feasible) {
        EXPECT_EQ(st, tendon::SolveStatus::ok) << what;
      }
      ++stats[a].cases;
      if (st == tendon::SolveStatus::scaled) ++stats[a].scaled;
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "stopping at the first failing case; R =\n" << map->R() << "\ntau = " << tau.transpose();
        return;
      }
      if (kAlgorithms[a] == tendon::Algorithm::paper) {
        // With the R2 cap of 3: whenever it stops inside the bounds its
        // answer is the optimum (section 5.1); otherwise it says capped.
        const auto tda3 = Tda::create(*map, lim, {tendon::Algorithm::paper, 3});
        const SolveView r3 = solve_view(*tda3, tau);
        EXPECT_LE(r3.iterations, 3);
        if (r3.status != tendon::SolveStatus::capped) {
          ErrorStats ignored;
          expect_solution(rd, fmin, fmax, taud, r3, ref, vw, what + " cap 3", tol, ignored);
        } else {
          EXPECT_EQ(r3.iterations, 3);
          EXPECT_TRUE(r3.f.maxCoeff() > fmax || r3.f.minCoeff() < fmin) << what;
        }
      }
    }
  }
  const std::string shape = "N=" + std::to_string(N) + (std::is_same<S, float>::value ? " float" : " double");
  for (int a = 0; a < 3; ++a) stats[a].print((shape + " " + tendon::to_string(kAlgorithms[a])).c_str());
}

template <int N, class S>
void run_glpk_agreement(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  constexpr Tolerance tol = Tolerances<S>::value;
  auto rng = make_rng(salt);
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, tol.max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::MatrixXd rd = map->R().template cast<double>();
    const Eigen::VectorXd taud = tau.template cast<double>();
    const double fmin = static_cast<double>(lim.f_min);
    const double fmax = static_cast<double>(lim.f_max);
    const RangeAndNull vw = range_and_null(rd, taud);
    GlpkTda lp(rd, vw.w, fmin, fmax);
    ReferenceSolution ref;
    ref.f.resize(N + 1);
    ASSERT_TRUE(lp.solve(taud.data(), ref.alpha, ref.t, ref.f.data())) << "case " << c;
    ref.ok = true;
    ErrorStats stats;
    for (auto alg : kAlgorithms) {
      const auto tda = Tda::create(*map, lim, {alg, Tda::kMaxUsefulIterations});
      expect_solution(rd, fmin, fmax, taud, solve_view(*tda, tau), ref, vw,
                      std::string("glpk vs ") + tendon::to_string(alg) + " case " + std::to_string(c), tol, stats);
    }
    if (::testing::Test::HasFailure()) return;
  }
}

template <int N, class S>
void run_paper_transcription(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  auto rng = make_rng(salt);
  int capped_seen = 0;
  for (int c = 0; c < cases; ++c) {
    const auto rm = random_map<N, S>(rng, Tolerances<S>::value.max_condition);
    const auto map = tendon::TendonMap<N, S>::create(rm.R);
    ASSERT_TRUE(map.has_value());
    const auto lim = draw_limits<N, S>(rng, *map);
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const Eigen::MatrixXd pinv = map->pseudo_inverse().template cast<double>();
    const Eigen::VectorXd v = pinv * tau.template cast<double>();
    const Eigen::VectorXd w = map->w().template cast<double>();
    const double fmin = static_cast<double>(lim.f_min);
    const double fmax = static_cast<double>(lim.f_max);
    for (int cap = 1; cap <= 4; ++cap) {
      const auto ref = paper_by_the_book(v, w, fmin, fmax, cap, 1e-9 * fmax);
      const auto tda = Tda::create(*map, lim, {tendon::Algorithm::paper, cap});
      ASSERT_TRUE(tda.has_value());
      const SolveView res = solve_view(*tda, tau);
      const std::string what = "case " + std::to_string(c) + " cap " + std::to_string(cap);
      EXPECT_EQ(res.iterations, ref.iterations) << what;
      EXPECT_EQ(res.status == tendon::SolveStatus::capped, ref.violated) << what;
      if (ref.violated) ++capped_seen;
      // Far-outside iterates carry tensions of up to 1e3 f_max.
      const double scale = std::max(fmax, ref.f.cwiseAbs().maxCoeff());
      EXPECT_LE((res.f - ref.f).cwiseAbs().maxCoeff(), 1e-9 * scale) << what;
      EXPECT_NEAR(res.alpha, ref.alpha, 1e-9) << what;
      if (::testing::Test::HasFailure()) return;
    }
  }
  // The draw must exercise the cap, or the comparison above proves little.
  EXPECT_GT(capped_seen, 0);
}

template <int N, class S>
void run_section_5_1_claims(std::uint64_t salt, int cases) {
  using Tda = tendon::TensionDistribution<N, S>;
  using Map = tendon::TendonMap<N, S>;
  auto rng = make_rng(salt);
  std::normal_distribution<double> g(0.0, 0.006);
  int second_iteration_used = 0;
  for (int c = 0; c < cases; ++c) {
    const bool equal_w = (c % 2) == 1;
    std::optional<Map> map;
    if (equal_w) {
      // R orthogonal to (1, ..., 1): every row sums to zero (section 5.1).
      typename Map::RMatrix r;
      for (int i = 0; i < N; ++i) {
        Eigen::Matrix<double, N + 1, 1> row;
        for (int j = 0; j < N + 1; ++j) row(j) = g(rng);
        row.array() -= row.mean();
        for (int j = 0; j < N + 1; ++j) r(i, j) = static_cast<S>(row(j));
      }
      map = Map::create(r);
      if (!map) continue;  // a rare rank-deficient draw
    } else {
      map = Map::create(random_map<N, S>(rng, Tolerances<S>::value.max_condition).R);
    }
    ASSERT_TRUE(map.has_value());
    tendon::TensionLimits<S> lim = draw_limits<N, S>(rng, *map);
    if (!equal_w) lim.f_min = S(0);
    if (!(lim.f_max > lim.f_min)) lim.f_max = S(2) * lim.f_min + S(1);  // (15) with equality is f_max = f_min here
    TorqueKind kind{};
    const auto tau = draw_torque<N, S>(rng, *map, lim, kind);
    const auto tda = Tda::create(*map, lim, {tendon::Algorithm::paper, 2});
    ASSERT_TRUE(tda.has_value()) << "f_min " << lim.f_min << " f_max " << lim.f_max;
    const SolveView res = solve_view(*tda, tau);
    EXPECT_NE(res.status, tendon::SolveStatus::capped)
        << (equal_w ? "equal w" : "f_min = 0") << ", case " << c << ", f " << res.f.transpose();
    EXPECT_LE(res.iterations, 2);
    if (res.iterations == 2) ++second_iteration_used;
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(second_iteration_used, cases / 10);  // the claim is about saturated torques: they must occur
}

template <int N, class S>
void run_no_allocation(std::uint64_t salt) {
  using Tda = tendon::TensionDistribution<N, S>;
  auto rng = make_rng(salt);
  const auto rm = random_map<N, S>(rng, Tolerances<S>::value.max_condition);
  const auto map = tendon::TendonMap<N, S>::create(rm.R);
  ASSERT_TRUE(map.has_value());
  const tendon::TensionLimits<S> lim{S(2), map->min_f_max(S(2)) * S(3)};
  typename Tda::JointVector taus[4];
  TorqueKind kind{};
  taus[0] = draw_torque<N, S>(rng, *map, lim, kind);
  taus[1] = Tda::JointVector::Constant(S(1e3));
  taus[2] = Tda::JointVector::Zero();
  taus[3] = Tda::JointVector::Constant(std::numeric_limits<S>::quiet_NaN());
  for (auto alg : kAlgorithms) {
    std::optional<Tda> tda;
    tendon::LimitsStatus ls = tendon::LimitsStatus::not_finite;
    TENDON_EXPECT_NO_ALLOCATION(tda = Tda::create(*map, lim, {alg, 3}, &ls));
    ASSERT_EQ(ls, tendon::LimitsStatus::ok);
    typename Tda::Result res;
    S sink = 0;
    for (const auto& tau : taus) {
      tendon::SolveStatus st = tendon::SolveStatus::ok;
      tendon::SolveStatus again = tendon::SolveStatus::ok;
      TENDON_EXPECT_NO_ALLOCATION(st = tda->solve(tau, res));
      // A result made on the spot does not allocate either; the same input
      // gives the same status.
      TENDON_EXPECT_NO_ALLOCATION({
        typename Tda::Result fresh;
        again = tda->solve(tau, fresh);
        sink += fresh.alpha;
      });
      EXPECT_EQ(again, st);
    }
    EXPECT_TRUE(std::isfinite(sink));
  }
}

#define TENDON_TEST_TDA_SHAPE(N, S)                               \
  template void run_random_agreement<N, S>(std::uint64_t, int);   \
  template void run_section_5_1_claims<N, S>(std::uint64_t, int); \
  template void run_no_allocation<N, S>(std::uint64_t);
TENDON_TEST_TDA_SHAPE(TENDON_TEST_SHAPE_N, double)
TENDON_TEST_TDA_SHAPE(TENDON_TEST_SHAPE_N, float)
// GLPK and the transcription are double properties (test_tda_random.cpp).
template void run_glpk_agreement<TENDON_TEST_SHAPE_N, double>(std::uint64_t, int);
template void run_paper_transcription<TENDON_TEST_SHAPE_N, double>(std::uint64_t, int);
#undef TENDON_TEST_TDA_SHAPE

}  // namespace tendon_test
