// TensionDistribution on the R2 index finger and its edge cases: limits
// validation, statuses, the safe output, huge and non-finite torques, the
// iteration cap of Algorithm 2, the section 5.2 study on a subgrid, and
// bad input (NaN, infinite, overflowing and subnormal torques, refused
// limits) in every algorithm and both scalars.
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "instances.hpp"
#include "random.hpp"
#include "tda_solve.hpp"

namespace {

using tendon::Algorithm;
using tendon::LimitsStatus;
using tendon::SolveStatus;
using tendon::TdaSettings;
using tendon::TensionDistribution3d;
using tendon::TensionDistribution3f;
using tendon::TensionLimits;
using tendon_test::solve;

constexpr double kInLb = 0.1129848;  // N·m per in-lb
constexpr Algorithm kAlgorithms[] = {Algorithm::exact, Algorithm::paper, Algorithm::simplex};

tendon::TendonMap3d r2() { return *tendon::presets::r2_index<double>(); }

// ---------------------------------------------------------------- names

TEST(TdaNames, ToStringNamesEveryValue) {
  EXPECT_STREQ(tendon::to_string(LimitsStatus::ok), "ok");
  EXPECT_STREQ(tendon::to_string(LimitsStatus::not_finite), "not_finite");
  EXPECT_STREQ(tendon::to_string(LimitsStatus::negative_f_min), "negative_f_min");
  EXPECT_STREQ(tendon::to_string(LimitsStatus::f_min_not_below_f_max), "f_min_not_below_f_max");
  EXPECT_STREQ(tendon::to_string(LimitsStatus::breaks_condition_15), "breaks_condition_15");
  EXPECT_STREQ(tendon::to_string(SolveStatus::ok), "ok");
  EXPECT_STREQ(tendon::to_string(SolveStatus::scaled), "scaled");
  EXPECT_STREQ(tendon::to_string(SolveStatus::capped), "capped");
  EXPECT_STREQ(tendon::to_string(SolveStatus::invalid_input), "invalid_input");
  EXPECT_STREQ(tendon::to_string(Algorithm::exact), "exact");
  EXPECT_STREQ(tendon::to_string(Algorithm::paper), "paper");
  EXPECT_STREQ(tendon::to_string(Algorithm::simplex), "simplex");
  static_assert(tendon::to_string(Algorithm::paper)[0] == 'p', "to_string is constexpr");
}

// ---------------------------------------------------------------- limits

TEST(TdaLimits, EachRuleIsReportedInOrder) {
  const auto map = r2();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, 178.0}), LimitsStatus::ok);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{nan, 178.0}), LimitsStatus::not_finite);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, inf}), LimitsStatus::not_finite);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{-inf, 1.0}), LimitsStatus::not_finite);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{-0.1, 178.0}), LimitsStatus::negative_f_min);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{-5.0, -10.0}), LimitsStatus::negative_f_min);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{10.0, 10.0}), LimitsStatus::f_min_not_below_f_max);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{20.0, 10.0}), LimitsStatus::f_min_not_below_f_max);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{0.0, 0.0}), LimitsStatus::f_min_not_below_f_max);
  // (15): the paper's "a solution always exists given f_max > 16 N" at f_min = 8.9 N.
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, 16.0}), LimitsStatus::breaks_condition_15);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, 16.3}), LimitsStatus::ok);
  // The boundary of (15) itself is accepted; one ulp below it is not.
  const double edge = map.min_f_max(8.9);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, edge}), LimitsStatus::ok);
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{8.9, std::nextafter(edge, 0.0)}),
            LimitsStatus::breaks_condition_15);
  // f_min = 0 satisfies (15) for any f_max > 0.
  EXPECT_EQ(tendon::check_limits(map, TensionLimits<double>{0.0, 1e-3}), LimitsStatus::ok);
}

TEST(TdaLimits, CreateRefusesBadLimitsAndSaysWhy) {
  const auto map = r2();
  LimitsStatus st = LimitsStatus::ok;
  EXPECT_FALSE(TensionDistribution3d::create(map, {8.9, 10.0}, {Algorithm::exact, 3}, &st).has_value());
  EXPECT_EQ(st, LimitsStatus::breaks_condition_15);
  EXPECT_FALSE(TensionDistribution3d::create(map, {-1.0, 10.0}, {Algorithm::paper, 3}, &st).has_value());
  EXPECT_EQ(st, LimitsStatus::negative_f_min);
  const auto tda = TensionDistribution3d::create(map, {8.9, 178.0}, {Algorithm::simplex, 3}, &st);
  ASSERT_TRUE(tda.has_value());
  EXPECT_EQ(st, LimitsStatus::ok);
  EXPECT_EQ(tda->settings().algorithm, Algorithm::simplex);
  EXPECT_EQ(tda->settings().max_iterations, 3);
  EXPECT_EQ(tda->limits().f_min, 8.9);
  EXPECT_EQ(tda->limits().f_max, 178.0);
  EXPECT_EQ(tda->map().R(), map.R());
  // No status pointer is fine.
  EXPECT_FALSE(TensionDistribution3d::create(map, {1.0, 1.0}).has_value());
  // Float limits are checked with the float map's ratio.
  EXPECT_EQ(tendon::check_limits(*tendon::presets::r2_index<float>(), TensionLimits<float>{8.9f, 16.0f}),
            LimitsStatus::breaks_condition_15);
}

TEST(TdaLimits, DefaultsAndIterationCap) {
  const auto map = r2();
  const auto tda = TensionDistribution3d::create(map, {8.9, 178.0});
  ASSERT_TRUE(tda.has_value());
  EXPECT_EQ(tda->settings().algorithm, Algorithm::exact);
  EXPECT_EQ(tda->settings().max_iterations, 3);
  EXPECT_EQ(TdaSettings{}.algorithm, Algorithm::exact);
  EXPECT_EQ(TdaSettings{}.max_iterations, 3);
  EXPECT_EQ(TensionDistribution3d::kMaxUsefulIterations, 13);
  // A cap below 1 acts as 1: lines 1-2 always run.
  const auto zero = TensionDistribution3d::create(map, {8.9, 178.0}, {Algorithm::paper, 0});
  ASSERT_TRUE(zero.has_value());
  EXPECT_EQ(zero->settings().max_iterations, 1);
  const auto [st, r] = solve(*zero, Eigen::Vector3d(100 * kInLb, 100 * kInLb, 100 * kInLb));
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(st, SolveStatus::capped);
  // A huge cap is bounded by the algorithm itself.
  const auto huge = TensionDistribution3d::create(map, {8.9, 178.0}, {Algorithm::paper, 1 << 30});
  EXPECT_EQ(huge->settings().max_iterations, 1 << 30);
  EXPECT_LE(solve(*huge, Eigen::Vector3d(100 * kInLb, -50 * kInLb, 100 * kInLb)).result.iterations, 13);
}

// ---------------------------------------------------------------- R2 solutions

TEST(TdaR2, ZeroTorqueGivesTheLeastPreload) {
  const auto map = r2();
  for (Algorithm alg : kAlgorithms) {
    const auto tda = TensionDistribution3d::create(map, {8.9, 178.0}, {alg});
    const auto [st, r] = solve(*tda, Eigen::Vector3d::Zero());
    EXPECT_EQ(st, SolveStatus::ok) << tendon::to_string(alg);
    EXPECT_EQ(r.alpha, 1.0);
    // f = t w with the smallest element at f_min: t = f_min / min w.
    EXPECT_NEAR(r.t, 8.9 / map.W().minCoeff(), 1e-12);
    EXPECT_NEAR(r.f.minCoeff(), 8.9, 1e-12);
    EXPECT_LT((r.f - r.t * map.w()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(TdaR2, FeasibleTorqueIsMetExactlyWithLeastTension) {
  const auto map = r2();
  // 1 N·m of proximal flexion is well inside the finger's 2.9 N·m.
  const Eigen::Vector3d tau(0.1, 1.0, -0.2);
  for (Algorithm alg : kAlgorithms) {
    const auto tda = TensionDistribution3d::create(map, {8.9, 178.0}, {alg});
    const auto [st, r] = solve(*tda, tau);
    EXPECT_EQ(st, SolveStatus::ok) << tendon::to_string(alg);
    EXPECT_EQ(r.alpha, 1.0);
    EXPECT_LT((map.R() * r.f - tau).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(r.f.minCoeff(), 8.9, 1e-10);  // t least: one tendon at f_min
    EXPECT_LE(r.f.maxCoeff(), 178.0);
    EXPECT_NEAR(r.t, map.internal_tension(r.f), 1e-10);
  }
}

TEST(TdaR2, SaturatedTorqueIsScaledKeepingItsDirection) {
  const auto map = r2();
  const Eigen::Vector3d tau(100 * kInLb, -50 * kInLb, 100 * kInLb);  // a corner of the 5.2 grid
  double alpha[3];
  int k = 0;
  for (Algorithm alg : kAlgorithms) {
    const auto tda = TensionDistribution3d::create(map, {8.9, 178.0}, {alg, 13});
    const auto [st, r] = solve(*tda, tau);
    EXPECT_EQ(st, SolveStatus::scaled) << tendon::to_string(alg);
    EXPECT_GT(r.alpha, 0.0);
    EXPECT_LT(r.alpha, 1.0);
    EXPECT_LT((map.R() * r.f - r.alpha * tau).cwiseAbs().maxCoeff(), 1e-12);
    // At the greatest alpha both a lower and an upper bound are active.
    EXPECT_NEAR(r.f.minCoeff(), 8.9, 1e-10);
    EXPECT_NEAR(r.f.maxCoeff(), 178.0, 1e-10);
    EXPECT_GE(r.f.minCoeff(), 8.9);
    EXPECT_LE(r.f.maxCoeff(), 178.0);
    alpha[k++] = r.alpha;
  }
  EXPECT_NEAR(alpha[0], alpha[1], 1e-12);
  EXPECT_NEAR(alpha[0], alpha[2], 1e-12);
}

// Fuzz findings: limits many orders of magnitude from the torque made the
// simplex tableau stop far outside the box (status ok, R f != alpha tau*).
// The simplex now answers with the closed form there; without that these
// fail on the equality.
TEST(TdaR2, SimplexKeepsTheAnswerWhenLimitsAndTorqueDifferByManyOrders) {
  {
    const auto map = *tendon::presets::r2_index<float>();
    const auto simplex = TensionDistribution3f::create(map, {5.48442666e-19f, 9.99999994e-09f}, {Algorithm::simplex});
    const auto exact = TensionDistribution3f::create(map, {5.48442666e-19f, 9.99999994e-09f}, {Algorithm::exact});
    const Eigen::Vector3f tau(-1.99987602f, 0.0f, 0.0f);
    const auto [st, r] = solve(*simplex, tau);
    const auto [e_st, e] = solve(*exact, tau);
    EXPECT_EQ(st, SolveStatus::scaled);
    EXPECT_EQ(e_st, SolveStatus::scaled);
    EXPECT_EQ(r.alpha, e.alpha);
    EXPECT_LT((map.R() * r.f - r.alpha * tau).cwiseAbs().maxCoeff(), 1e-12f);
  }
  {
    const auto map = r2();
    const auto simplex = TensionDistribution3d::create(map, {19.9998474, 1e14}, {Algorithm::simplex});
    const Eigen::Vector3d tau(0.177728653, 0.0, 0.0);
    const auto [st, r] = solve(*simplex, tau);
    EXPECT_EQ(st, SolveStatus::ok);
    EXPECT_LT((map.R() * r.f - tau).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_GE(r.f.minCoeff(), 19.9998474);
  }
}

// Two more fuzz findings (docs/fuzzing.md), on maps far from any finger.
TEST(TdaFuzzFindings, PaperAlphaStaysInZeroOneWhenRoundingWouldCarryItOut) {
  // Float, (15) met with equality (f_max / f_min = max w / min w = 10) and
  // radii from 1e-38 to 1e8 m: the second iterate's 2 x 2 solve divides a
  // rounding-sized numerator by a small den and gave alpha = -8.8e-5,
  // which would have reversed the torque.
  tendon::TendonMap<3, float>::RMatrix R;
  R << -100000000.0f, 10000000.0f, 0.0078417398035526276f, -1.1754943508222875e-38f,  //
      0.0015147399390116334f, 1000000.0f, 0.019998988136649132f, -1000000.0f,         //
      9.999999424161284e-19f, -1000000.0f, 1000000.0f, 0.014196070842444897f;
  const auto map = tendon::TendonMap<3, float>::create(R);
  ASSERT_TRUE(map.has_value());
  const auto tda =
      TensionDistribution3f::create(*map, {14.196033477783203f, 141.9603271484375f}, {Algorithm::paper, 206});
  ASSERT_TRUE(tda.has_value());
  const auto [st, r] = solve(*tda, Eigen::Vector3f(1.9483022237632569e-13f, -100000.0f, -100000000.0f));
  EXPECT_GE(r.alpha, 0.0f);
  EXPECT_LE(r.alpha, 1.0f);
  EXPECT_TRUE(r.f.allFinite());
}

TEST(TdaFuzzFindings, SimplexHandingOverToAnInvalidInputKeepsZeroIterations) {
  // Radii of 1e-40 to 1e-34 m and a torque of 1e270 N·m: v = R^+ tau* is
  // finite in double but u = v / w is not, so the closed form the simplex
  // hands over to answers invalid_input; that answer keeps its defined
  // iterations = 0 (it had the simplex's pivot count).
  tendon::TendonMap<3, double>::RMatrix R;
  R << -9.9999999999999993e-41, 9.9999999999999993e-41, -9.9999999999999994e-37, 9.9999999999999993e-41,  //
      -9.9999999999999994e-37, 9.9999999999999993e-41, 9.9999999999999993e-41, 9.9999999999999993e-41,    //
      -9.9999999999999993e-41, 9.9999999999999993e-41, 9.9999999999999993e-41, -1.0000000000000001e-34;
  const auto map = tendon::TendonMap<3, double>::create(R);
  ASSERT_TRUE(map.has_value());
  const tendon::TensionLimits<double> lim{1.0000000000000001e-29, 2.2204460492503131e-16};
  const Eigen::Vector3d tau(-0.37061500549316406, -1.0565886352043736e+270, -9.9999999999999993e-40);
  for (Algorithm a : {Algorithm::exact, Algorithm::simplex}) {
    const auto [st, r] = solve(*TensionDistribution3d::create(*map, lim, {a}), tau);
    EXPECT_EQ(st, SolveStatus::invalid_input) << tendon::to_string(a);
    EXPECT_EQ(r.iterations, 0) << tendon::to_string(a);
    EXPECT_EQ(r.alpha, 0.0) << tendon::to_string(a);
  }
}

TEST(TdaR2, ExactReportsOneIteration) {
  const auto tda = TensionDistribution3d::create(r2(), {8.9, 178.0});
  EXPECT_EQ(solve(*tda, Eigen::Vector3d(0.1, 0.2, 0.3)).result.iterations, 1);
  EXPECT_EQ(solve(*tda, Eigen::Vector3d(10, 20, 30)).result.iterations, 1);
}

TEST(TdaR2, CappedReturnsTheLastIterateAsComputed) {
  const auto map = r2();
  const Eigen::Vector3d tau(100 * kInLb, 100 * kInLb, 100 * kInLb);
  // Cap 1: lines 1-2 only, alpha = 1 and t = max_i (f_min - v_i) / w_i.
  const auto one = TensionDistribution3d::create(map, {8.9, 178.0}, {Algorithm::paper, 1});
  const auto [st, r] = solve(*one, tau);
  EXPECT_EQ(st, SolveStatus::capped);
  EXPECT_EQ(r.iterations, 1);
  EXPECT_EQ(r.alpha, 1.0);
  EXPECT_LT((map.R() * r.f - tau).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.f.minCoeff(), 8.9, 1e-10);
  EXPECT_GT(r.f.maxCoeff(), 178.0);
  const Eigen::Vector4d v = map.pseudo_inverse() * tau;
  EXPECT_NEAR(r.t, ((8.9 - v.array()) / map.w().array()).maxCoeff(), 1e-10);
  EXPECT_LT((r.f - (v + r.t * map.w())).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(TdaR2, FloatAgreesWithDouble) {
  const auto md = r2();
  const auto mf = *tendon::presets::r2_index<float>();
  for (Algorithm alg : kAlgorithms) {
    const auto td = TensionDistribution3d::create(md, {8.9, 178.0}, {alg, 13});
    const auto tf = TensionDistribution3f::create(mf, {8.9f, 178.0f}, {alg, 13});
    ASSERT_TRUE(td && tf);
    for (const Eigen::Vector3d& tau :
         {Eigen::Vector3d(0.1, 1.0, -0.2), Eigen::Vector3d(11.3, -5.6, 11.3), Eigen::Vector3d(-1.0, 2.0, 0.5)}) {
      const auto [rd_st, rd] = solve(*td, tau);
      const auto [rf_st, rf] = solve(*tf, tau.cast<float>());
      EXPECT_EQ(rd_st, rf_st) << tendon::to_string(alg);
      // float: R^+ to ~1e-6 relative; f_max = 178 N.
      EXPECT_NEAR(rd.alpha, static_cast<double>(rf.alpha), 1e-5);
      EXPECT_LT((rd.f - rf.f.cast<double>()).cwiseAbs().maxCoeff(), 2e-3);
      EXPECT_GE(rf.f.minCoeff(), 8.9f);
      EXPECT_LE(rf.f.maxCoeff(), 178.0f);
    }
  }
}

// ---------------------------------------------------------------- bad and extreme inputs

template <class Tda>
void expect_safe_output(const Tda& tda, SolveStatus st, const typename Tda::Result& r, const std::string& what) {
  using S = typename Tda::scalar_type;
  EXPECT_EQ(st, SolveStatus::invalid_input) << what;
  EXPECT_EQ(r.alpha, S(0)) << what;
  EXPECT_EQ(r.iterations, 0) << what;
  EXPECT_EQ(r.t, tda.limits().f_min / tda.w().minCoeff()) << what;
  EXPECT_LT((r.f - r.t * tda.w()).cwiseAbs().maxCoeff(), 4 * std::numeric_limits<S>::epsilon() * tda.limits().f_max)
      << what;
  EXPECT_GE(r.f.minCoeff(), tda.limits().f_min) << what;
  EXPECT_NEAR(r.f.minCoeff(), tda.limits().f_min, 2 * std::numeric_limits<S>::epsilon() * tda.limits().f_min) << what;
  EXPECT_LE(r.f.maxCoeff(), tda.limits().f_max) << what;
}

template <class Tda>
void non_finite_inputs_get_the_safe_output(const typename Tda::Map& map) {
  using S = typename Tda::scalar_type;
  const S values[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                      -std::numeric_limits<S>::infinity()};
  for (Algorithm alg : kAlgorithms) {
    const auto tda = Tda::create(map, {S(8.9), S(178)}, {alg});
    for (S bad : values) {
      for (int j = 0; j < 3; ++j) {
        typename Tda::JointVector tau(S(0.1), S(-0.2), S(0.3));
        tau(j) = bad;
        typename Tda::Result r;
        r.alpha = S(7);  // overwritten
        const SolveStatus st = tda->solve(tau, r);
        EXPECT_EQ(st, SolveStatus::invalid_input);
        expect_safe_output(*tda, st, r, std::string(tendon::to_string(alg)) + " joint " + std::to_string(j));
      }
    }
  }
}

TEST(TdaInput, NonFiniteTorqueGetsTheSafeOutput) {
  non_finite_inputs_get_the_safe_output<TensionDistribution3d>(r2());
  non_finite_inputs_get_the_safe_output<TensionDistribution3f>(*tendon::presets::r2_index<float>());
}

TEST(TdaInput, SafeOutputWithZeroFminIsSlack) {
  const auto tda = TensionDistribution3d::create(r2(), {0.0, 50.0}, {Algorithm::paper});
  const auto [st, r] = solve(*tda, Eigen::Vector3d(std::nan(""), 0, 0));
  EXPECT_EQ(st, SolveStatus::invalid_input);
  EXPECT_EQ(r.f, Eigen::Vector4d::Zero());
  EXPECT_EQ(r.t, 0.0);
}

// A torque of 1e308 N·m overflows v = R^+ tau* (R^+ ~ 1e2 / m): invalid
// input, the safe output. 1e300 does not: exact scales it into the bounds
// with a tiny alpha, and no algorithm returns a NaN or an infinity.
template <class Tda>
void huge_torques_are_defined(const typename Tda::Map& map, typename Tda::scalar_type overflowing,
                              typename Tda::scalar_type huge) {
  using S = typename Tda::scalar_type;
  using JV = typename Tda::JointVector;
  for (Algorithm alg : kAlgorithms) {
    const auto tda = Tda::create(map, {S(8.9), S(178)}, {alg});
    const std::string name = tendon::to_string(alg);
    for (const JV& tau : {JV(overflowing, overflowing, -overflowing), JV(overflowing, S(0), S(0)),
                          JV(std::numeric_limits<S>::max(), -std::numeric_limits<S>::max(), S(1))}) {
      const auto [st, r] = solve(*tda, tau);
      expect_safe_output(*tda, st, r, name + " overflowing");
    }
    for (const JV& tau : {JV(huge, S(0), S(0)), JV(huge, -huge, huge), JV(S(0), S(0), -huge)}) {
      const auto [st, r] = solve(*tda, tau);
      EXPECT_TRUE(tendon::detail::all_finite(r.f) && std::isfinite(r.alpha) && std::isfinite(r.t)) << name;
      if (alg == Algorithm::exact) {
        EXPECT_EQ(st, SolveStatus::scaled) << name;
        EXPECT_GT(r.alpha, S(0));
        EXPECT_LT(r.alpha, S(10) / huge);  // alpha tau* within the finger's ~3 N·m
      }
      if (st == SolveStatus::ok || st == SolveStatus::scaled) {
        EXPECT_GE(r.f.minCoeff(), S(8.9)) << name;
        EXPECT_LE(r.f.maxCoeff(), S(178)) << name;
        // Direction kept: R f is parallel to tau* (relative to |R f| ~ 1 N·m).
        const JV rf = map.R() * r.f;
        const JV dir = tau.stableNormalized();  // |tau*|^2 overflows
        EXPECT_LT((rf - rf.dot(dir) * dir).norm(), S(64) * std::numeric_limits<S>::epsilon() * S(178) * S(0.02))
            << name;
        EXPECT_GT(rf.dot(dir), S(0)) << name;
      }
    }
  }
}

TEST(TdaInput, HugeTorquesAreDefined) {
  huge_torques_are_defined<TensionDistribution3d>(r2(), 1e308, 1e300);
  huge_torques_are_defined<TensionDistribution3f>(*tendon::presets::r2_index<float>(), 1e37f, 1e33f);
}

TEST(TdaInput, SubnormalTorquesAreMet) {
  for (Algorithm alg : kAlgorithms) {
    const auto tda = TensionDistribution3d::create(r2(), {8.9, 178.0}, {alg});
    const auto [st, r] = solve(*tda, Eigen::Vector3d(1e-310, -3e-310, 5e-320));
    EXPECT_EQ(st, SolveStatus::ok) << tendon::to_string(alg);
    EXPECT_EQ(r.alpha, 1.0);
    EXPECT_NEAR(r.f.minCoeff(), 8.9, 1e-12);
  }
}

TEST(TdaInput, OutputArgumentFormDoesNotAllocate) {
  const auto map = r2();
  for (Algorithm alg : kAlgorithms) {
    const auto tda = TensionDistribution3d::create(map, {8.9, 178.0}, {alg});
    TensionDistribution3d::Result r;
    SolveStatus st = SolveStatus::ok;
    TENDON_EXPECT_NO_ALLOCATION(st = tda->solve(Eigen::Vector3d(11.0, -5.0, 11.0), r));
    EXPECT_EQ(st, SolveStatus::scaled);
  }
}

// ---------------------------------------------------------------- section 5.2 on a subgrid

struct GridStats {
  long points = 0, outside = 0, scaled = 0, capped = 0, iterations = 0;
  int max_iterations = 0;
  double max_f = -1e300, min_f = 1e300;
};

// Every other point of the paper's grid ([-50, 100] in-lb in steps of 2:
// 76^3 = 438,976 points; the full grid is tendon-sim tda-grid's job).
GridStats run_subgrid(const TensionDistribution3d& tda, const TensionDistribution3d* exact, int* disagreements) {
  GridStats s;
  TensionDistribution3d::Result r, e;
  for (int a = -50; a <= 100; a += 2) {
    for (int b = -50; b <= 100; b += 2) {
      for (int c = -50; c <= 100; c += 2) {
        const Eigen::Vector3d tau(a * kInLb, b * kInLb, c * kInLb);
        const SolveStatus st = tda.solve(tau, r);
        ++s.points;
        if (r.f.maxCoeff() > 178.0 + 1e-9 || r.f.minCoeff() < 8.9 - 1e-9) ++s.outside;
        if (r.alpha < 1.0) ++s.scaled;
        if (st == SolveStatus::capped) ++s.capped;
        s.iterations += r.iterations;
        s.max_iterations = std::max(s.max_iterations, r.iterations);
        s.max_f = std::max(s.max_f, r.f.maxCoeff());
        s.min_f = std::min(s.min_f, r.f.minCoeff());
        if (exact != nullptr && st != SolveStatus::capped) {
          static_cast<void>(exact->solve(tau, e));
          if (std::abs(e.alpha - r.alpha) > 1e-9 || (e.f - r.f).cwiseAbs().maxCoeff() > 1e-7 * 178.0) ++*disagreements;
        }
      }
    }
  }
  return s;
}

// The subgrid's figures, one test per solver so that they run in parallel.
TEST(TdaSection52, ExactMeetsTheBoundsOnTheSubgrid) {
  const auto map = r2();
  const auto exact = TensionDistribution3d::create(map, {8.9, 178.0});
  const GridStats ex = run_subgrid(*exact, nullptr, nullptr);
  EXPECT_EQ(ex.outside, 0);
  EXPECT_LE(ex.max_f, 178.0);
  EXPECT_GE(ex.min_f, 8.9);
  EXPECT_EQ(ex.max_iterations, 1);
  // The grid reaches 11.3 N·m per joint against a finger that makes 2.9:
  // nearly every point is scaled.
  EXPECT_GT(ex.scaled, ex.points * 99 / 100);
}

// Algorithm 2 with `cap` iterations on the subgrid; whenever it stops
// inside the bounds it has the exact solver's optimum.
GridStats paper_on_subgrid(int cap) {
  const auto map = r2();
  const auto exact = TensionDistribution3d::create(map, {8.9, 178.0});
  int disagreements = 0;
  const GridStats p =
      run_subgrid(*TensionDistribution3d::create(map, {8.9, 178.0}, {Algorithm::paper, cap}), &*exact, &disagreements);
  EXPECT_EQ(disagreements, 0) << "cap " << cap;
  return p;
}

TEST(TdaSection52, PaperWithTwoIterationsLeavesTheBoundsLikeThePaperSays) {
  // "less than 2%" outside with two iterations, extremes 183 N and 5.3 N.
  const GridStats p2 = paper_on_subgrid(2);
  EXPECT_GT(p2.outside, 0);
  EXPECT_LT(p2.outside, p2.points * 3 / 100);
  EXPECT_EQ(p2.outside, p2.capped);
  EXPECT_GT(p2.max_f, 180.0);
  EXPECT_LT(p2.max_f, 184.0);
  EXPECT_LT(p2.min_f, 6.5);
  EXPECT_GT(p2.min_f, 5.0);
}

TEST(TdaSection52, PaperWithThreeIterationsIsEffectivelyInside) {
  // "effectively 0%" with three, extremes 179 N and 8.9 N.
  const GridStats p3 = paper_on_subgrid(3);
  EXPECT_LT(p3.outside, p3.points / 10000);
  EXPECT_LT(p3.max_f, 179.5);
  EXPECT_GT(p3.min_f, 8.5);
}

TEST(TdaSection52, PaperWithFourIterationsIsAlwaysInside) {
  const GridStats p4 = paper_on_subgrid(4);
  EXPECT_EQ(p4.outside, 0);
  EXPECT_EQ(p4.capped, 0);
}

// ---------------------------------------------------------------- the status

// The status is reported in one place, solve()'s return value; the result
// holds data only, and the status agrees with what the data imply.
template <class T, class = void>
struct HasStatusMember : std::false_type {};
template <class T>
struct HasStatusMember<T, std::void_t<decltype(std::declval<T&>().status)>> : std::true_type {};
static_assert(!HasStatusMember<tendon::TdaResult<3, double>>::value, "the status is solve()'s return value only");
static_assert(!HasStatusMember<tendon::TdaResult<3, float>>::value, "the status is solve()'s return value only");

TEST(TdaStatus, ReturnedStatusAgreesWithTheResult) {
  const auto map = r2();
  const TensionLimits<double> lim{8.9, 178.0};
  auto rng = tendon_test::make_rng(8100);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int seen[4] = {0, 0, 0, 0};
  for (Algorithm alg : kAlgorithms) {
    for (int cap : {1, 2, 3}) {
      if (alg != Algorithm::paper && cap != 3) continue;
      const auto tda = TensionDistribution3d::create(map, lim, {alg, cap});
      ASSERT_TRUE(tda.has_value());
      for (int c = 0; c < tendon_test::random_cases(); ++c) {
        // Torques from well inside the finger's reach to ten times beyond
        // it, and now and then a NaN.
        Eigen::Vector3d tau;
        for (int j = 0; j < 3; ++j) tau(j) = (u01(rng) - 0.5) * std::pow(10.0, 2.0 * u01(rng) - 1.0);
        if (c % 50 == 49) tau(c % 3) = std::numeric_limits<double>::quiet_NaN();
        TensionDistribution3d::Result r;
        const SolveStatus st = tda->solve(tau, r);
        ++seen[static_cast<int>(st)];
        const std::string what = std::string(tendon::to_string(alg)) + " cap " + std::to_string(cap) + " case " +
                                 std::to_string(c) + ": " + tendon::to_string(st);
        const bool inside = r.f.minCoeff() >= lim.f_min && r.f.maxCoeff() <= lim.f_max;
        EXPECT_EQ(st == SolveStatus::invalid_input, !tau.allFinite()) << what;
        EXPECT_EQ(st == SolveStatus::ok, tau.allFinite() && r.alpha == 1.0 && inside) << what << ", alpha " << r.alpha;
        if (st == SolveStatus::scaled) {
          EXPECT_LT(r.alpha, 1.0) << what;
          EXPECT_TRUE(inside) << what;
        }
        if (st == SolveStatus::capped) {
          EXPECT_EQ(alg, Algorithm::paper) << what;
          EXPECT_FALSE(inside) << what;
          EXPECT_EQ(r.iterations, cap) << what;
        }
        if (st == SolveStatus::invalid_input) {
          EXPECT_EQ(r.alpha, 0.0) << what;
        }
        if (st == SolveStatus::ok || st == SolveStatus::scaled) {
          EXPECT_EQ(st == SolveStatus::scaled, r.alpha < 1.0) << what;
        }
      }
    }
  }
  // The draw reaches every status.
  for (int k = 0; k < 4; ++k) EXPECT_GT(seen[k], 0) << tendon::to_string(static_cast<SolveStatus>(k));
}

// ---------------------------------------------------------------- bad input
// NaN, infinite, overflowing and subnormal torques in every algorithm, in
// both scalars, and refused limits: a defined status and a finite, safe
// output every time.

template <class S>
constexpr S kNaN = std::numeric_limits<S>::quiet_NaN();
template <class S>
constexpr S kInf = std::numeric_limits<S>::infinity();

template <class S>
tendon::TendonMap<3, S> r2_map() {
  return *tendon::presets::r2_index<S>();
}

template <class S>
tendon::TensionDistribution<3, S> r2_tda(Algorithm a, S f_min = S(8.9), S f_max = S(178)) {
  return *tendon::TensionDistribution<3, S>::create(r2_map<S>(), {f_min, f_max}, {a});
}

// The rounding allowance of R f = alpha tau*: the TDA clamps f into the box
// by at most 16 ulps of f_max, and R (entries below 7 mm, four per row)
// turns that into at most 4 * 0.0067 m * 16 eps * 178 N; a few ulps of the
// products themselves come on top. 1e-12 N·m in double is ~100 times that;
// in float the same reasoning gives ~1e-5, so 1e-4 N·m.
template <class S>
double torque_tolerance() {
  return std::is_same_v<S, float> ? 1e-4 : 1e-12;
}

// ------------------------------------------------------------------- TDA

template <class S>
class TdaBadTorque : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(TdaBadTorque, Scalars);

// What every solve must give, whatever the input: a finite result, alpha in
// [0, 1], and for ok / scaled the box and R f = alpha tau* (for capped, the
// paper's last iterate, only finiteness).
template <class S>
void expect_safe(const tendon::TensionDistribution<3, S>& tda, const Eigen::Matrix<S, 3, 1>& tau, SolveStatus st,
                 const tendon::TdaResult<3, S>& r, const char* what) {
  const auto& lim = tda.limits();
  ASSERT_TRUE(r.f.allFinite()) << what;
  ASSERT_TRUE(std::isfinite(r.alpha) && std::isfinite(r.t)) << what;
  EXPECT_GE(r.alpha, S(0)) << what;
  EXPECT_LE(r.alpha, S(1)) << what;
  if (st == SolveStatus::ok || st == SolveStatus::scaled || st == SolveStatus::invalid_input) {
    EXPECT_GE(r.f.minCoeff(), lim.f_min) << what;
    EXPECT_LE(r.f.maxCoeff(), lim.f_max) << what;
  }
  if (st == SolveStatus::ok || st == SolveStatus::scaled) {
    // alpha tau* computed in double: for a huge tau* and a tiny alpha the
    // product is of the order of R f, well inside the range.
    const Eigen::Vector3d want = static_cast<double>(r.alpha) * tau.template cast<double>();
    const Eigen::Vector3d got = tda.map().R().template cast<double>() * r.f.template cast<double>();
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), torque_tolerance<S>()) << what;
  }
  if (st == SolveStatus::invalid_input) {
    // The defined output: alpha = 0, f = t w with min f = f_min.
    EXPECT_EQ(r.alpha, S(0)) << what;
    EXPECT_EQ(r.iterations, 0) << what;
    const auto w = tda.w();
    EXPECT_NEAR(static_cast<double>(r.f.minCoeff()), static_cast<double>(lim.f_min),
                4 * static_cast<double>(std::numeric_limits<S>::epsilon() * lim.f_max))
        << what;
    EXPECT_LT((r.f - r.t * w).cwiseAbs().maxCoeff(), S(16) * std::numeric_limits<S>::epsilon() * lim.f_max) << what;
  }
  if (tda.settings().algorithm == Algorithm::exact) {
    EXPECT_NE(st, SolveStatus::capped) << what;
  }
}

TYPED_TEST(TdaBadTorque, NonFiniteTorqueGivesTheSafeOutputInEveryAlgorithm) {
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  for (Algorithm a : kAlgorithms) {
    const auto tda = r2_tda<S>(a);
    for (S bad : {kNaN<S>, kInf<S>, -kInf<S>}) {
      for (int j = 0; j < 3; ++j) {
        V tau(S(0.1), S(-0.2), S(0.05));
        tau(j) = bad;
        tendon::TdaResult<3, S> r;
        r.f.setConstant(S(-1));  // must be overwritten
        const SolveStatus st = tda.solve(tau, r);
        EXPECT_EQ(st, SolveStatus::invalid_input) << tendon::to_string(a) << " joint " << j;
        expect_safe(tda, tau, st, r, tendon::to_string(a));
      }
    }
    // All of them at once, and NaN beside infinities.
    const V mixed(kNaN<S>, kInf<S>, -kInf<S>);
    tendon::TdaResult<3, S> r;
    const SolveStatus st = tda.solve(mixed, r);
    EXPECT_EQ(st, SolveStatus::invalid_input);
    expect_safe(tda, mixed, st, r, "mixed");
  }
}

TYPED_TEST(TdaBadTorque, OverflowingTorqueGivesTheSafeOutput) {
  // v = R^+ tau* holds entries up to ~100 1/m for R2, so the largest finite
  // torques overflow v: the documented invalid_input.
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  const S big = std::numeric_limits<S>::max();
  for (Algorithm a : kAlgorithms) {
    const auto tda = r2_tda<S>(a);
    for (const V& tau : {V(big, S(0), S(0)), V(S(0), -big, S(0)), V(big, big, -big), V(S(0), S(0), big)}) {
      tendon::TdaResult<3, S> r;
      const SolveStatus st = tda.solve(tau, r);
      EXPECT_EQ(st, SolveStatus::invalid_input) << tendon::to_string(a);
      expect_safe(tda, tau, st, r, tendon::to_string(a));
    }
  }
}

TYPED_TEST(TdaBadTorque, HugeFiniteTorqueKeepsItsDirectionInExact) {
  // Just below the overflow of v, exact still answers: alpha tiny, f in the
  // box, R f parallel to tau*. The other two answer finitely and safely.
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  const S huge = std::is_same_v<S, float> ? S(1e34) : S(1e300);
  const auto exact = r2_tda<S>(Algorithm::exact);
  for (const V& dir : {V(S(0), S(1), S(0)), V(S(1), S(-1), S(0.5)), V(S(-0.2), S(0.3), S(-1))}) {
    const V tau = huge * dir;
    tendon::TdaResult<3, S> r;
    const SolveStatus st = exact.solve(tau, r);
    EXPECT_EQ(st, SolveStatus::scaled);
    EXPECT_GT(r.alpha, S(0));
    expect_safe(exact, tau, st, r, "exact");
    // Direction: R f = alpha tau* with alpha tau* of order one.
    const Eigen::Vector3d tau_out = exact.map().R().template cast<double>() * r.f.template cast<double>();
    const Eigen::Vector3d d = dir.template cast<double>().normalized();
    EXPECT_LT((tau_out - tau_out.dot(d) * d).norm(), 10 * torque_tolerance<S>());
    EXPECT_GT(tau_out.dot(d), 0.0);
    for (Algorithm a : {Algorithm::paper, Algorithm::simplex}) {
      const auto tda = r2_tda<S>(a);
      tendon::TdaResult<3, S> q;
      const SolveStatus qs = tda.solve(tau, q);
      expect_safe(tda, tau, qs, q, tendon::to_string(a));
    }
  }
}

TYPED_TEST(TdaBadTorque, SubnormalTorqueIsTheZeroTorqueSolution) {
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  const S sub = std::numeric_limits<S>::denorm_min();
  for (Algorithm a : kAlgorithms) {
    const auto tda = r2_tda<S>(a);
    const auto [zero_status, zero] = tendon_test::solve(tda, V::Zero());
    ASSERT_EQ(zero_status, SolveStatus::ok);
    for (const V& tau : {V(sub, S(0), S(0)), V(-sub, sub, -sub), V(S(0), S(0), S(1e3) * sub),
                         V(V::Constant(std::numeric_limits<S>::min() / S(3)))}) {
      tendon::TdaResult<3, S> r;
      const SolveStatus st = tda.solve(tau, r);
      EXPECT_EQ(st, SolveStatus::ok) << tendon::to_string(a);
      EXPECT_EQ(r.alpha, S(1));
      expect_safe(tda, tau, st, r, tendon::to_string(a));
      EXPECT_LT((r.f - zero.f).cwiseAbs().maxCoeff(), S(16) * std::numeric_limits<S>::epsilon() * S(178));
    }
  }
}

TYPED_TEST(TdaBadTorque, BadInputDoesNotAllocate) {
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  const auto exact = r2_tda<S>(Algorithm::exact);
  const auto paper = r2_tda<S>(Algorithm::paper);
  const auto simplex = r2_tda<S>(Algorithm::simplex);
  const V bad(kNaN<S>, S(0), kInf<S>);
  const V big = V::Constant(std::numeric_limits<S>::max());
  tendon::TdaResult<3, S> r;
  SolveStatus s1 = SolveStatus::ok, s2 = SolveStatus::ok, s3 = SolveStatus::ok;
  TENDON_EXPECT_NO_ALLOCATION({
    s1 = exact.solve(bad, r);
    s2 = paper.solve(big, r);
    s3 = simplex.solve(bad, r);
  });
  EXPECT_EQ(s1, SolveStatus::invalid_input);
  EXPECT_EQ(s2, SolveStatus::invalid_input);
  EXPECT_EQ(s3, SolveStatus::invalid_input);
}

// Limits are a configuration: refused at setup, each with the rule it breaks.
TYPED_TEST(TdaBadTorque, BadLimitsAreRefusedWithTheirRule) {
  using S = TypeParam;
  using Tda = tendon::TensionDistribution<3, S>;
  const auto map = r2_map<S>();
  struct Case {
    S f_min, f_max;
    LimitsStatus want;
  };
  const S lo = S(8.9);
  const S least = map.min_f_max(lo);  // (15) with equality
  const std::vector<Case> cases = {
      {kNaN<S>, S(178), LimitsStatus::not_finite},
      {lo, kNaN<S>, LimitsStatus::not_finite},
      {lo, kInf<S>, LimitsStatus::not_finite},
      {-kInf<S>, S(178), LimitsStatus::not_finite},
      {kNaN<S>, kNaN<S>, LimitsStatus::not_finite},
      {S(-1), S(178), LimitsStatus::negative_f_min},
      {-std::numeric_limits<S>::denorm_min(), S(178), LimitsStatus::negative_f_min},
      {S(178), lo, LimitsStatus::f_min_not_below_f_max},
      {lo, lo, LimitsStatus::f_min_not_below_f_max},
      {S(0), S(0), LimitsStatus::f_min_not_below_f_max},
      {lo, S(16), LimitsStatus::breaks_condition_15},  // the paper: f_max > 16 N needed for 8.9 N
      {lo, std::nextafter(least, S(0)), LimitsStatus::breaks_condition_15},
      {lo, least, LimitsStatus::ok},
      {S(0), std::numeric_limits<S>::denorm_min(), LimitsStatus::ok},
      // So close to the top of the range that f_max / w_i overflows: before
      // this was refused, exact answered ok with an f clamped from infinity.
      {S(0), std::numeric_limits<S>::max(), LimitsStatus::not_finite},
      {S(1), std::numeric_limits<S>::max() / S(2), LimitsStatus::not_finite},
      {S(0), std::numeric_limits<S>::max() / S(16), LimitsStatus::ok},
      {std::numeric_limits<S>::denorm_min(), S(1), LimitsStatus::ok},
  };
  for (const Case& c : cases) {
    for (Algorithm a : kAlgorithms) {
      LimitsStatus st = LimitsStatus::ok;
      const auto tda = Tda::create(map, {c.f_min, c.f_max}, {a}, &st);
      EXPECT_EQ(st, c.want) << c.f_min << " " << c.f_max;
      EXPECT_EQ(tda.has_value(), c.want == LimitsStatus::ok);
      EXPECT_EQ(tendon::check_limits(map, tendon::TensionLimits<S>{c.f_min, c.f_max}), c.want);
      EXPECT_STRNE(tendon::to_string(st), "unknown");
      if (!tda) continue;
      // Accepted extremes still solve safely, zero torque and a bad one.
      for (const Eigen::Matrix<S, 3, 1>& tau :
           {Eigen::Matrix<S, 3, 1>::Zero().eval(), Eigen::Matrix<S, 3, 1>(S(0.1), S(-0.3), S(0.2)),
            Eigen::Matrix<S, 3, 1>(kNaN<S>, S(0), S(0))}) {
        tendon::TdaResult<3, S> r;
        const SolveStatus solved = tda->solve(tau, r);
        ASSERT_TRUE(r.f.allFinite()) << tendon::to_string(a) << " [" << c.f_min << ", " << c.f_max << "]";
        EXPECT_GE(r.alpha, S(0));
        EXPECT_LE(r.alpha, S(1));
        if (solved != SolveStatus::capped) {
          EXPECT_GE(r.f.minCoeff(), c.f_min);
          EXPECT_LE(r.f.maxCoeff(), c.f_max);
        }
      }
    }
  }
}

TEST(TdaBadLimits, AnUpperLimitNearOverflowIsRefused) {
  // Found by fuzz_tda_exact: f_max = FLT_MAX was accepted; f_max / w_i then
  // overflowed to infinity, the upper bounds vanished, and this torque got
  // status ok with f_0 clamped from infinity, so that R f was off by 1e36.
  using Tda = tendon::TensionDistribution<3, float>;
  LimitsStatus st = LimitsStatus::ok;
  const auto tda =
      Tda::create(r2_map<float>(), {19.6107483f, std::numeric_limits<float>::max()}, {Algorithm::exact}, &st);
  EXPECT_FALSE(tda.has_value());
  EXPECT_EQ(st, LimitsStatus::not_finite);
  // The largest accepted f_max still gives exact answers there.
  const float top = std::numeric_limits<float>::max() / 4 * r2_map<float>().W().minCoeff();
  const auto ok = Tda::create(r2_map<float>(), {19.6107483f, top}, {Algorithm::exact});
  ASSERT_TRUE(ok.has_value());
  const Eigen::Vector3f tau(1.30578145e+36f, 9.99999994e+32f, -1.9997654f);
  tendon::TdaResult<3, float> r;
  const SolveStatus solved = ok->solve(tau, r);
  ASSERT_TRUE(r.f.allFinite());
  EXPECT_GE(r.alpha, 0.0f);
  EXPECT_LE(r.alpha, 1.0f);
  EXPECT_LE(r.f.maxCoeff(), top);
  if (solved == SolveStatus::ok || solved == SolveStatus::scaled) {
    // Relative to the size of the torques a tension of f_max makes.
    const Eigen::Vector3d err = r2_map<double>().R() * r.f.cast<double>() - double(r.alpha) * tau.cast<double>();
    EXPECT_LT(err.cwiseAbs().maxCoeff(), 1e-5 * 0.0134 * double(top)) << tendon::to_string(solved);
  }
}

TEST(TdaBadTorque, SubnormalAlphaIsFlushedToZeroInExact) {
  // Found by fuzz_tda_exact (the map and limits below, rounded to nine
  // digits): when tau* is so large against f_max that alpha falls below the
  // smallest normal number, alpha keeps only a few significant bits; the
  // pair bound it came from was then missed by a relative 1e-7, and the
  // clamp into the box broke R f = alpha tau* by that much (here w_1 = 6e-8
  // makes G = diag(w)^-1 R^+ large enough for it to show).
  tendon::TendonMap<3, double>::RMatrix R;
  R << -0.00443365097, 2.22044605e-16, 0.000244102478, 0.01999506, 1.60592525e-295, 0.00999818802, -1e-09, 0,
      0.0134089661, -2.22507386e-308, -0.0190882492, 0.0137277031;
  const auto map = tendon::TendonMap<3, double>::create(R);
  ASSERT_TRUE(map.has_value());
  for (double f_max : {2.22507386e-308, 1e-300, 1e-100}) {
    const auto tda = *tendon::TensionDistribution<3, double>::create(*map, {-0.0, f_max});
    for (const Eigen::Vector3d& tau : {Eigen::Vector3d(1.99998474, -1.86785698, 0.0), Eigen::Vector3d(0.0, 1e12, 0.0),
                                       Eigen::Vector3d(2e200, -1.9e200, 0.0), Eigen::Vector3d(-1e210, 3e209, 1e211)}) {
      tendon::TdaResult<3, double> r;
      const SolveStatus st = tda.solve(tau, r);
      ASSERT_TRUE(r.f.allFinite());
      ASSERT_TRUE(st == SolveStatus::scaled || st == SolveStatus::invalid_input);
      EXPECT_TRUE(r.alpha == 0.0 || r.alpha >= std::numeric_limits<double>::min()) << r.alpha;
      // Relative to the torques f_max makes (|R| < 0.03 m).
      const Eigen::Vector3d err = R * r.f - r.alpha * tau;
      EXPECT_LE(err.cwiseAbs().maxCoeff(), 1e-12 * 0.03 * f_max) << f_max << " alpha " << r.alpha;
    }
  }
}

TEST(TdaBadLimits, IterationCapBelowOneActsAsOne) {
  using Tda = tendon::TensionDistribution<3, double>;
  for (int cap : {0, -1, std::numeric_limits<int>::min()}) {
    const auto tda = Tda::create(r2_map<double>(), {8.9, 178.0}, {Algorithm::paper, cap});
    ASSERT_TRUE(tda.has_value());
    EXPECT_EQ(tda->settings().max_iterations, 1);
    const auto [st, r] = tendon_test::solve(*tda, Eigen::Vector3d(0.0, 3.0, 0.0));
    EXPECT_TRUE(r.f.allFinite());
    EXPECT_LE(r.iterations, 1);
  }
  const auto big = Tda::create(r2_map<double>(), {8.9, 178.0}, {Algorithm::paper, std::numeric_limits<int>::max()});
  ASSERT_TRUE(big.has_value());
  const auto [st, r] = tendon_test::solve(*big, Eigen::Vector3d(0.0, 3.0, 0.0));
  EXPECT_LE(r.iterations, Tda::kMaxUsefulIterations);
}

}  // namespace
