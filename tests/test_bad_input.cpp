// Bad input everywhere the core takes input: the tension distribution (all
// three algorithms) under NaN, infinite, huge and subnormal torques and
// under refused limits; the controllers under non-finite and out-of-range
// readings and references, with the fault hold and the recovery; map
// construction at the edges of the floating-point range. Every case asserts
// a defined status and a finite, safe output.
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"

namespace {

using tendon::Algorithm;
using tendon::ControlMode;
using tendon::ControlStatus;
using tendon::LimitsStatus;
using tendon::MapStatus;
using tendon::SolveStatus;

template <class S>
constexpr S kNaN = std::numeric_limits<S>::quiet_NaN();
template <class S>
constexpr S kInf = std::numeric_limits<S>::infinity();

constexpr Algorithm kAlgorithms[] = {Algorithm::exact, Algorithm::paper, Algorithm::simplex};

template <class S>
tendon::TendonMap<3, S> r2_map() {
  return *tendon::presets::r2_index<S>();
}

template <class S>
tendon::TensionDistribution<3, S> r2_tda(Algorithm a, S f_min = S(8.9), S f_max = S(178)) {
  return *tendon::TensionDistribution<3, S>::create(r2_map<S>(), {f_min, f_max}, a);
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
void expect_safe(const tendon::TensionDistribution<3, S>& tda, const Eigen::Matrix<S, 3, 1>& tau,
                 const tendon::TdaResult<3, S>& r, const char* what) {
  const auto& lim = tda.limits();
  ASSERT_TRUE(r.f.allFinite()) << what;
  ASSERT_TRUE(std::isfinite(r.alpha) && std::isfinite(r.t)) << what;
  EXPECT_GE(r.alpha, S(0)) << what;
  EXPECT_LE(r.alpha, S(1)) << what;
  if (r.status == SolveStatus::ok || r.status == SolveStatus::scaled || r.status == SolveStatus::invalid_input) {
    EXPECT_GE(r.f.minCoeff(), lim.f_min) << what;
    EXPECT_LE(r.f.maxCoeff(), lim.f_max) << what;
  }
  if (r.status == SolveStatus::ok || r.status == SolveStatus::scaled) {
    // alpha tau* computed in double: for a huge tau* and a tiny alpha the
    // product is of the order of R f, well inside the range.
    const Eigen::Vector3d want = static_cast<double>(r.alpha) * tau.template cast<double>();
    const Eigen::Vector3d got = tda.map().R().template cast<double>() * r.f.template cast<double>();
    EXPECT_LT((got - want).cwiseAbs().maxCoeff(), torque_tolerance<S>()) << what;
  }
  if (r.status == SolveStatus::invalid_input) {
    // The defined output: alpha = 0, f = t w with min f = f_min.
    EXPECT_EQ(r.alpha, S(0)) << what;
    EXPECT_EQ(r.iterations, 0) << what;
    const auto w = tda.w();
    EXPECT_NEAR(static_cast<double>(r.f.minCoeff()), static_cast<double>(lim.f_min),
                4 * static_cast<double>(std::numeric_limits<S>::epsilon() * lim.f_max))
        << what;
    EXPECT_LT((r.f - r.t * w).cwiseAbs().maxCoeff(), S(16) * std::numeric_limits<S>::epsilon() * lim.f_max) << what;
  }
  if (tda.algorithm() == Algorithm::exact) {
    EXPECT_NE(r.status, SolveStatus::capped) << what;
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
        EXPECT_EQ(tda.solve(tau, r), SolveStatus::invalid_input) << tendon::to_string(a) << " joint " << j;
        EXPECT_EQ(r.status, SolveStatus::invalid_input);
        expect_safe(tda, tau, r, tendon::to_string(a));
      }
    }
    // All of them at once, and NaN beside infinities.
    const V mixed(kNaN<S>, kInf<S>, -kInf<S>);
    tendon::TdaResult<3, S> r;
    EXPECT_EQ(tda.solve(mixed, r), SolveStatus::invalid_input);
    expect_safe(tda, mixed, r, "mixed");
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
      EXPECT_EQ(tda.solve(tau, r), SolveStatus::invalid_input) << tendon::to_string(a);
      expect_safe(tda, tau, r, tendon::to_string(a));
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
    EXPECT_EQ(exact.solve(tau, r), SolveStatus::scaled);
    EXPECT_GT(r.alpha, S(0));
    expect_safe(exact, tau, r, "exact");
    // Direction: R f = alpha tau* with alpha tau* of order one.
    const Eigen::Vector3d tau_out = exact.map().R().template cast<double>() * r.f.template cast<double>();
    const Eigen::Vector3d d = dir.template cast<double>().normalized();
    EXPECT_LT((tau_out - tau_out.dot(d) * d).norm(), 10 * torque_tolerance<S>());
    EXPECT_GT(tau_out.dot(d), 0.0);
    for (Algorithm a : {Algorithm::paper, Algorithm::simplex}) {
      const auto tda = r2_tda<S>(a);
      tendon::TdaResult<3, S> q;
      (void)tda.solve(tau, q);
      expect_safe(tda, tau, q, tendon::to_string(a));
    }
  }
}

TYPED_TEST(TdaBadTorque, SubnormalTorqueIsTheZeroTorqueSolution) {
  using S = TypeParam;
  using V = Eigen::Matrix<S, 3, 1>;
  const S sub = std::numeric_limits<S>::denorm_min();
  for (Algorithm a : kAlgorithms) {
    const auto tda = r2_tda<S>(a);
    const auto zero = tda.solve(V::Zero());
    ASSERT_EQ(zero.status, SolveStatus::ok);
    for (const V& tau : {V(sub, S(0), S(0)), V(-sub, sub, -sub), V(S(0), S(0), S(1e3) * sub),
                         V(V::Constant(std::numeric_limits<S>::min() / S(3)))}) {
      tendon::TdaResult<3, S> r;
      EXPECT_EQ(tda.solve(tau, r), SolveStatus::ok) << tendon::to_string(a);
      EXPECT_EQ(r.alpha, S(1));
      expect_safe(tda, tau, r, tendon::to_string(a));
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
      const auto tda = Tda::create(map, {c.f_min, c.f_max}, a, Tda::kDefaultMaxIterations, &st);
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
        (void)tda->solve(tau, r);
        ASSERT_TRUE(r.f.allFinite()) << tendon::to_string(a) << " [" << c.f_min << ", " << c.f_max << "]";
        EXPECT_GE(r.alpha, S(0));
        EXPECT_LE(r.alpha, S(1));
        if (r.status != SolveStatus::capped) {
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
  const auto tda = Tda::create(r2_map<float>(), {19.6107483f, std::numeric_limits<float>::max()}, Algorithm::exact,
                               Tda::kDefaultMaxIterations, &st);
  EXPECT_FALSE(tda.has_value());
  EXPECT_EQ(st, LimitsStatus::not_finite);
  // The largest accepted f_max still gives exact answers there.
  const float top = std::numeric_limits<float>::max() / 4 * r2_map<float>().W().minCoeff();
  const auto ok = Tda::create(r2_map<float>(), {19.6107483f, top}, Algorithm::exact);
  ASSERT_TRUE(ok.has_value());
  const Eigen::Vector3f tau(1.30578145e+36f, 9.99999994e+32f, -1.9997654f);
  tendon::TdaResult<3, float> r;
  (void)ok->solve(tau, r);
  ASSERT_TRUE(r.f.allFinite());
  EXPECT_GE(r.alpha, 0.0f);
  EXPECT_LE(r.alpha, 1.0f);
  EXPECT_LE(r.f.maxCoeff(), top);
  if (r.status == SolveStatus::ok || r.status == SolveStatus::scaled) {
    // Relative to the size of the torques a tension of f_max makes.
    const Eigen::Vector3d err = r2_map<double>().R() * r.f.cast<double>() - double(r.alpha) * tau.cast<double>();
    EXPECT_LT(err.cwiseAbs().maxCoeff(), 1e-5 * 0.0134 * double(top)) << tendon::to_string(r.status);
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
      (void)tda.solve(tau, r);
      ASSERT_TRUE(r.f.allFinite());
      ASSERT_TRUE(r.status == SolveStatus::scaled || r.status == SolveStatus::invalid_input);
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
    const auto tda = Tda::create(r2_map<double>(), {8.9, 178.0}, Algorithm::paper, cap);
    ASSERT_TRUE(tda.has_value());
    EXPECT_EQ(tda->max_iterations(), 1);
    const auto r = tda->solve(Eigen::Vector3d(0.0, 3.0, 0.0));
    EXPECT_TRUE(r.f.allFinite());
    EXPECT_LE(r.iterations, 1);
  }
  const auto big = Tda::create(r2_map<double>(), {8.9, 178.0}, Algorithm::paper, std::numeric_limits<int>::max());
  ASSERT_TRUE(big.has_value());
  const auto r = big->solve(Eigen::Vector3d(0.0, 3.0, 0.0));
  EXPECT_LE(r.iterations, Tda::kMaxUsefulIterations);
}

// ------------------------------------------------------------- controllers

template <class S>
tendon::ControllerGains<3, S> gains() {
  tendon::ControllerGains<3, S> g;
  g.kp = S(30);
  g.kp_internal = S(0.05);
  g.kd = S(20);
  g.stiffness = Eigen::Matrix<S, 3, 1>(S(0.3), S(0.2), S(0.2));
  g.u_max = S(24);
  g.fault_decay_time = S(0.01);
  return g;
}

template <class S>
tendon::ControllerInput<3, S> good_input() {
  tendon::ControllerInput<3, S> in;
  in.tension << S(20), S(30), S(25), S(25);
  in.actuator_velocity << S(0.001), S(-0.002), S(0), S(0.0005);
  in.joint_angle << S(0.05), S(0.4), S(0.8);
  return in;
}

template <class S>
tendon::ControllerReference<3, S> good_reference() {
  tendon::ControllerReference<3, S> r;
  r.mode = ControlMode::stiffness;
  r.q_d << S(0), S(0.7), S(1.2);
  return r;
}

// Both laws in both scalars, through one interface.
template <class C>
struct LawCase {
  using Controller = C;
};
template <class T>
class ControllerBadInput : public ::testing::Test {};
using Laws = ::testing::Types<LawCase<tendon::JointSpaceController<3, double>>,
                              LawCase<tendon::TendonSpaceController<3, double>>,
                              LawCase<tendon::JointSpaceController<3, float>>,
                              LawCase<tendon::TendonSpaceController<3, float>>>;
TYPED_TEST_SUITE(ControllerBadInput, Laws);

template <class C>
C make_controller() {
  using S = typename C::Tda::scalar_type;
  return *C::create(r2_tda<S>(Algorithm::exact), gains<S>());
}

// Every output of a tick: finite, within the rated voltage, and a status
// that is a fault exactly when expected.
template <class C>
void expect_finite_and_bounded(const typename C::Output& out, const char* what) {
  using S = typename C::Tda::scalar_type;
  ASSERT_TRUE(out.u.allFinite()) << what;
  EXPECT_LE(out.u.cwiseAbs().maxCoeff(), S(24)) << what;
}

// The preload tick, independently: the same law in torque mode, run by a
// fresh controller, on the substituted readings and the decayed torque.
template <class C>
typename C::Output torque_mode_tick(const typename C::Input& in,
                                    const Eigen::Matrix<typename C::Tda::scalar_type, 3, 1>& tau) {
  C fresh = make_controller<C>();
  typename C::Reference ref;
  ref.mode = ControlMode::torque;
  ref.tau_d = tau;
  typename C::Output out;
  (void)fresh.update(in, ref, out);
  return out;
}

template <class S>
S command_tolerance() {
  return std::is_same_v<S, float> ? S(2e-3) : S(1e-9);
}

TYPED_TEST(ControllerBadInput, NonFiniteOrOutOfRangeReadingsRaiseSensorFaultAndRideThrough) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  const auto ref = good_reference<S>();
  const S lim_f = gains<S>().max_tension_reading, lim_v = gains<S>().max_velocity_reading,
          lim_q = gains<S>().max_angle_reading;
  const S beyond = S(1.0001);
  // (channel, element, value) for every reading and every kind of bad value.
  struct Bad {
    int channel, index;
    S value;
  };
  std::vector<Bad> bads;
  for (S v : {kNaN<S>, kInf<S>, -kInf<S>}) {
    for (int i = 0; i < 4; ++i) bads.push_back({0, i, v}), bads.push_back({1, i, v});
    for (int i = 0; i < 3; ++i) bads.push_back({2, i, v});
  }
  for (S sign : {S(1), S(-1)}) {
    for (int i = 0; i < 4; ++i) bads.push_back({0, i, sign * beyond * lim_f}), bads.push_back({1, i, sign * beyond * lim_v});
    for (int i = 0; i < 3; ++i) bads.push_back({2, i, sign * beyond * lim_q});
    bads.push_back({0, 0, sign * std::numeric_limits<S>::max()});
  }
  const S decay = std::exp(S(-0.001) / S(0.01));
  for (const Bad& b : bads) {
    C c = make_controller<C>();
    typename C::Output out;
    ASSERT_NE(c.update(good_input<S>(), ref, out), ControlStatus::sensor_fault);
    const auto tau_good = out.tau_d;
    auto in = good_input<S>();
    auto substituted = good_input<S>();  // the last good tension, zero velocity
    if (b.channel == 0) in.tension(b.index) = b.value;
    if (b.channel == 1) in.actuator_velocity(b.index) = b.value, substituted.actuator_velocity(b.index) = S(0);
    if (b.channel == 2) in.joint_angle(b.index) = b.value;
    EXPECT_EQ(c.update(in, ref, out), ControlStatus::sensor_fault) << b.channel << " " << b.index << " " << b.value;
    EXPECT_EQ(out.status, ControlStatus::sensor_fault);
    expect_finite_and_bounded<C>(out, "degraded");
    if (b.channel == 0) {
      // A bad load cell: the whole law on its last good reading.
      C fresh = make_controller<C>();
      typename C::Output want;
      (void)fresh.update(substituted, ref, want);
      EXPECT_LT((out.u - want.u).cwiseAbs().maxCoeff(), command_tolerance<S>()) << b.index;
      EXPECT_EQ(out.tau_d, want.tau_d);
    } else {
      // Load cells sane: the torque request decays, the tension loop runs.
      const auto want = torque_mode_tick<C>(substituted, (decay * tau_good).eval());
      EXPECT_LT((out.u - want.u).cwiseAbs().maxCoeff(), command_tolerance<S>()) << b.channel << " " << b.index;
      EXPECT_LT((out.tau_d - decay * tau_good).cwiseAbs().maxCoeff(), S(1e-6));
    }
    EXPECT_GE(out.f_d.minCoeff(), S(8.9) * (S(1) - S(1e-5)));
    EXPECT_LE(out.f_d.maxCoeff(), S(178));
  }
}

TYPED_TEST(ControllerBadInput, ReadingsAtTheLimitsAreAccepted) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  const auto g = gains<S>();
  C c = make_controller<C>();
  auto in = good_input<S>();
  in.tension(0) = g.max_tension_reading;
  in.tension(1) = -g.max_tension_reading;  // a load cell may read below zero
  in.actuator_velocity(2) = -g.max_velocity_reading;
  in.joint_angle(0) = g.max_angle_reading;
  in.joint_angle(1) = std::numeric_limits<S>::denorm_min();
  typename C::Output out;
  const ControlStatus st = c.update(in, good_reference<S>(), out);
  EXPECT_NE(st, ControlStatus::sensor_fault);
  EXPECT_NE(st, ControlStatus::reference_fault);
  expect_finite_and_bounded<C>(out, "at the limits");
}

TYPED_TEST(ControllerBadInput, NonFiniteReferenceRaisesReferenceFault) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  const S decay = std::exp(S(-0.001) / S(0.01));
  for (S bad : {kNaN<S>, kInf<S>, -kInf<S>}) {
    for (int j = 0; j < 3; ++j) {
      C c = make_controller<C>();
      typename C::Output out;
      (void)c.update(good_input<S>(), good_reference<S>(), out);
      const auto tau_good = out.tau_d;
      auto ref = good_reference<S>();
      ref.q_d(j) = bad;
      EXPECT_EQ(c.update(good_input<S>(), ref, out), ControlStatus::reference_fault);
      expect_finite_and_bounded<C>(out, "q_d");
      // The tension loop runs on, with the torque request decaying.
      const auto want = torque_mode_tick<C>(good_input<S>(), (decay * tau_good).eval());
      EXPECT_LT((out.u - want.u).cwiseAbs().maxCoeff(), command_tolerance<S>());
      // Torque mode reads tau_d, not q_d.
      ref.mode = ControlMode::torque;
      ref.tau_d.setZero();
      EXPECT_NE(c.update(good_input<S>(), ref, out), ControlStatus::reference_fault);
      ref.tau_d(j) = bad;
      EXPECT_EQ(c.update(good_input<S>(), ref, out), ControlStatus::reference_fault);
      expect_finite_and_bounded<C>(out, "tau_d");
      // And stiffness mode ignores tau_d.
      ref.mode = ControlMode::stiffness;
      ref.q_d = good_reference<S>().q_d;
      EXPECT_NE(c.update(good_input<S>(), ref, out), ControlStatus::reference_fault);
    }
  }
}

TYPED_TEST(ControllerBadInput, HugeFiniteReferenceNeverGivesANonFiniteCommand) {
  // A finite q_d far outside the angle range makes -K (q - q_d) overflow to
  // infinity; the TDA then answers alpha = 0, and 0 * inf would be NaN in
  // the law. Such a reference is refused like a non-finite one. (With K
  // below 1 N·m/rad the product stays finite; a stiffness of 5 N·m/rad
  // overflows, and before the range check this gave NaN commands.)
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  const S big = std::numeric_limits<S>::max();
  auto stiff = gains<S>();
  stiff.stiffness.setConstant(S(5));
  for (S q : {big, -big, S(2) * gains<S>().max_angle_reading}) {
    C c = *C::create(r2_tda<S>(Algorithm::exact), stiff);
    typename C::Output out;
    auto ref = good_reference<S>();
    ref.q_d(1) = q;
    EXPECT_EQ(c.update(good_input<S>(), ref, out), ControlStatus::reference_fault) << q;
    expect_finite_and_bounded<C>(out, "huge q_d");
  }
  // Torque mode: a huge finite torque is the TDA's business; the command is
  // finite either way (alpha = 0 or tiny).
  for (S t : {big, -big, big / S(1e6)}) {
    C c = make_controller<C>();
    typename C::Output out;
    auto ref = good_reference<S>();
    ref.mode = ControlMode::torque;
    ref.tau_d << S(0), t, S(0);
    (void)c.update(good_input<S>(), ref, out);
    expect_finite_and_bounded<C>(out, "huge tau_d");
    EXPECT_GE(out.f_d.minCoeff(), S(8.9) * (S(1) - S(1e-5)));
    EXPECT_LE(out.f_d.maxCoeff(), S(178));
  }
}

TYPED_TEST(ControllerBadInput, OverflowingGainsNeverGiveANonFiniteCommand) {
  // Gains so large that gain * reading overflows pass the configuration
  // check (they are finite); the tick must still hold a finite command.
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  auto g = gains<S>();
  g.kp = std::numeric_limits<S>::max();
  g.kp_internal = std::numeric_limits<S>::max();
  g.kd = std::numeric_limits<S>::max();
  C c = *C::create(r2_tda<S>(Algorithm::exact), g);
  typename C::Output out;
  for (int k = 0; k < 5; ++k) {
    (void)c.update(good_input<S>(), good_reference<S>(), out);
    expect_finite_and_bounded<C>(out, "huge gains");
  }
}

TYPED_TEST(ControllerBadInput, PreloadTicksSettleAtThePreloadAndTheLawResumesWhenSane) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  C c = make_controller<C>();
  C fresh = make_controller<C>();
  typename C::Output out, want;
  const auto in = good_input<S>();
  const auto ref = good_reference<S>();
  (void)c.update(in, ref, out);
  auto tau = out.tau_d;
  ASSERT_GT(tau.cwiseAbs().maxCoeff(), S(0));
  const S decay = std::exp(S(-0.001) / S(0.01));
  for (int k = 0; k < 300; ++k) {
    // Every fault that leaves the load cells sane, in turn: the decay runs
    // on through all of them.
    auto bad = in;
    auto r = ref;
    if (k % 3 == 0) bad.actuator_velocity(3) = kNaN<S>;
    if (k % 3 == 1) r.q_d(0) = kNaN<S>;
    if (k % 3 == 2) bad.joint_angle(1) = -kInf<S>;
    const ControlStatus st = c.update(bad, r, out);
    ASSERT_EQ(st, k % 3 == 1 ? ControlStatus::reference_fault : ControlStatus::sensor_fault) << k;
    tau *= decay;
    ASSERT_TRUE(out.u.allFinite());
    ASSERT_LT((out.tau_d - tau).cwiseAbs().maxCoeff(), S(1e-5)) << k;
  }
  // After 30 time constants the request is the zero-torque preload (the
  // last tick had sane velocities).
  const auto preload = torque_mode_tick<C>(in, Eigen::Matrix<S, 3, 1>::Zero());
  EXPECT_LT((out.f_d - preload.f_d).cwiseAbs().maxCoeff(), S(1e-3));
  EXPECT_LT((out.u - preload.u).cwiseAbs().maxCoeff(), S(100) * command_tolerance<S>());
  // Sane again: the very next tick is the law's own command.
  EXPECT_EQ(c.update(in, ref, out), fresh.update(in, ref, want));
  EXPECT_LT((out.u - want.u).cwiseAbs().maxCoeff(), command_tolerance<S>());
}

TYPED_TEST(ControllerBadInput, OneBadLoadCellRunsTheLawOnItsLastGoodReading) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  C c = make_controller<C>();
  typename C::Output out, want;
  auto in = good_input<S>();
  const auto ref = good_reference<S>();
  (void)c.update(in, ref, out);
  const S last = in.tension(2);
  // The finger moves on; load cell 2 is lost, the others and the angles
  // keep coming, and the law follows them.
  for (int k = 0; k < 50; ++k) {
    in.joint_angle(1) += S(0.01);
    in.tension(0) += S(0.2);
    auto bad = in;
    bad.tension(2) = k % 2 ? kNaN<S> : -S(2) * gains<S>().max_tension_reading;
    ASSERT_EQ(c.update(bad, ref, out), ControlStatus::sensor_fault);
    auto substituted = in;
    substituted.tension(2) = last;
    C fresh = make_controller<C>();
    (void)fresh.update(substituted, ref, want);
    ASSERT_LT((out.u - want.u).cwiseAbs().maxCoeff(), command_tolerance<S>()) << k;
    ASSERT_EQ(out.tau_d, want.tau_d);
  }
  // Not with an angle or the reference bad too, nor in torque mode: there
  // the position feedback that closes the loop is missing, and it holds.
  for (int variant = 0; variant < 3; ++variant) {
    C h = make_controller<C>();
    (void)h.update(in, ref, out);
    const auto u_last = out.u;
    auto bad = in;
    bad.tension(2) = kNaN<S>;
    auto r = ref;
    if (variant == 0) bad.joint_angle(0) = kNaN<S>;
    if (variant == 1) r.q_d(0) = kInf<S>;
    if (variant == 2) r.mode = ControlMode::torque;
    EXPECT_EQ(h.update(bad, r, out), ControlStatus::sensor_fault) << variant;
    const S decay = std::exp(S(-0.001) / S(0.01));
    EXPECT_LT((out.u - decay * u_last).cwiseAbs().maxCoeff(), S(1e-5) * S(24)) << variant;
  }
}

TYPED_TEST(ControllerBadInput, TwoBadTensionsHoldTheLastCommandDecayingToZeroVolts) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  C c = make_controller<C>();
  typename C::Output out;
  const auto in = good_input<S>();
  (void)c.update(in, good_reference<S>(), out);
  auto u = out.u;
  ASSERT_GT(u.cwiseAbs().maxCoeff(), S(0));
  auto bad = in;
  bad.tension(0) = kNaN<S>;
  bad.tension(2) = S(2) * gains<S>().max_tension_reading;
  const S decay = std::exp(S(-0.001) / S(0.01));
  for (int k = 0; k < 2000; ++k) {
    ASSERT_EQ(c.update(bad, good_reference<S>(), out), ControlStatus::sensor_fault);
    u *= decay;
    ASSERT_LT((out.u - u).cwiseAbs().maxCoeff(), S(1e-4) * S(24) + S(1e-30)) << k;
    ASSERT_EQ(out.saturated, 0);
  }
  EXPECT_LT(out.u.cwiseAbs().maxCoeff(), S(1e-30));
  // One sane tick and the law is back.
  EXPECT_NE(c.update(in, good_reference<S>(), out), ControlStatus::sensor_fault);
  EXPECT_GT(out.u.cwiseAbs().maxCoeff(), S(0));
}

TYPED_TEST(ControllerBadInput, FaultBeforeTheFirstSaneTickHoldsZeroVolts) {
  // With no good reading yet there is nothing to substitute.
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  C c = make_controller<C>();
  typename C::Output out;
  out.u.setConstant(S(7));
  auto bad = good_input<S>();
  bad.tension(1) = kNaN<S>;
  EXPECT_EQ(c.update(bad, good_reference<S>(), out), ControlStatus::sensor_fault);
  EXPECT_EQ(out.u, (Eigen::Matrix<S, 4, 1>::Zero()));
  auto rbad = good_reference<S>();
  rbad.q_d(2) = kNaN<S>;
  EXPECT_EQ(c.update(good_input<S>(), rbad, out), ControlStatus::reference_fault);
  EXPECT_EQ(out.u, (Eigen::Matrix<S, 4, 1>::Zero()));
  // reset() forgets the last good readings as well.
  (void)c.update(good_input<S>(), good_reference<S>(), out);
  c.reset();
  EXPECT_EQ(c.update(bad, good_reference<S>(), out), ControlStatus::sensor_fault);
  EXPECT_EQ(out.u, (Eigen::Matrix<S, 4, 1>::Zero()));
}

TYPED_TEST(ControllerBadInput, FaultTicksDoNotAllocate) {
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  C c = make_controller<C>();
  auto bad = good_input<S>();
  bad.joint_angle(2) = kInf<S>;
  auto rbad = good_reference<S>();
  rbad.q_d(0) = std::numeric_limits<S>::max();
  auto two_bad = good_input<S>();
  two_bad.tension.template head<2>().setConstant(kNaN<S>);
  auto one_bad = good_input<S>();
  one_bad.tension(1) = kNaN<S>;
  typename C::Output out;
  ControlStatus a = ControlStatus::ok, b = ControlStatus::ok, h = ControlStatus::ok, d = ControlStatus::ok;
  TENDON_EXPECT_NO_ALLOCATION({
    h = c.update(bad, good_reference<S>(), out);  // before any sane tick: held
    (void)c.update(good_input<S>(), good_reference<S>(), out);
    a = c.update(bad, good_reference<S>(), out);  // preload
    b = c.update(good_input<S>(), rbad, out);     // preload
    (void)c.update(one_bad, good_reference<S>(), out);  // stale
    d = c.update(two_bad, good_reference<S>(), out);  // held
  });
  EXPECT_EQ(h, ControlStatus::sensor_fault);
  EXPECT_EQ(a, ControlStatus::sensor_fault);
  EXPECT_EQ(b, ControlStatus::reference_fault);
  EXPECT_EQ(d, ControlStatus::sensor_fault);
}

TEST(ControllerBadConfig, EveryRuleIsRefusedWithItsStatus) {
  using C = tendon::JointSpaceController<3, double>;
  using tendon::ControllerConfigStatus;
  using G = tendon::ControllerGains<3, double>;
  const auto tda = r2_tda<double>(Algorithm::exact);
  struct Case {
    void (*change)(G&);
    ControllerConfigStatus want;
  };
  const Case cases[] = {
      {[](G& g) { g.kd = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.stiffness(2) = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.fault_decay_time = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.max_angle_reading = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.kp_internal = -1e-300; }, ControllerConfigStatus::negative_gain},
      {[](G& g) { g.stiffness(0) = -0.1; }, ControllerConfigStatus::negative_gain},
      {[](G& g) { g.ki = -1; }, ControllerConfigStatus::negative_gain},
      {[](G& g) { g.lock_gain = -1; }, ControllerConfigStatus::negative_gain},
      {[](G& g) { g.slack_guard_gain = -0.5; }, ControllerConfigStatus::negative_gain},
      {[](G& g) { g.lock_gain = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.slack_guard_gain = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](G& g) { g.u_max = -24; }, ControllerConfigStatus::bad_voltage_limit},
      {[](G& g) { g.dt = -1e-3; }, ControllerConfigStatus::bad_period},
      {[](G& g) { g.max_tension_reading = 0; }, ControllerConfigStatus::bad_fault_limits},
      {[](G& g) { g.max_velocity_reading = -1; }, ControllerConfigStatus::bad_fault_limits},
      {[](G& g) { g.fault_decay_time = 0; }, ControllerConfigStatus::bad_fault_limits},
      {[](G& g) { g.integrator_limit = -1; }, ControllerConfigStatus::bad_fault_limits},
  };
  for (const Case& c : cases) {
    G g = gains<double>();
    c.change(g);
    ControllerConfigStatus st = ControllerConfigStatus::ok;
    EXPECT_FALSE(C::create(tda, g, &st).has_value());
    EXPECT_EQ(st, c.want);
    EXPECT_FALSE((tendon::TendonSpaceController<3, double>::create(tda, g, &st).has_value()));
    EXPECT_EQ(st, c.want);
    EXPECT_STRNE(tendon::to_string(st), "unknown");
  }
}

// ---------------------------------------------------------------- the map

TEST(MapBadInput, ExtremeMagnitudesAreRefusedOrGiveAFiniteMap) {
  using Map = tendon::TendonMap<3, double>;
  const auto r2 = tendon::presets::r2_index_radii<double>();
  const auto w_ref = r2_map<double>().W();
  // R is scale-free: any scale whose R R^T stays a normal number gives the
  // same W. (R R^T ~ 1e-5 s^2 for R2.)
  for (double s : {1e-140, 1e-100, 1e-10, 1e10, 1e100, 1e150}) {
    MapStatus st = MapStatus::not_finite;
    const auto map = Map::create(r2 * s, &st);
    ASSERT_TRUE(map.has_value()) << s << ": " << tendon::to_string(st);
    EXPECT_LT((map->W() - w_ref).cwiseAbs().maxCoeff(), 1e-12) << s;
  }
  // Scales whose R R^T overflows or underflows are refused, never accepted
  // with infinities or zeros inside.
  for (double s : {1e160, 1e200, 1e305, 1e-165, 1e-200, 1e-320}) {
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r2 * s, &st);
    if (map) {
      ADD_FAILURE() << s << " accepted";
      continue;
    }
    EXPECT_EQ(st, MapStatus::out_of_range) << s;
  }
  // Entries at the ends of the range.
  for (double v : {std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::min()}) {
    Map::RMatrix r = r2;
    r(1, 2) = v;
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r, &st);
    EXPECT_STRNE(tendon::to_string(st), "unknown");
    if (map) {
      EXPECT_TRUE(map->P().allFinite() && map->P_inverse().allFinite() && map->pseudo_inverse().allFinite());
      EXPECT_GT(map->W().minCoeff(), 0.0);
    }
  }
  Map::RMatrix all_max = Map::RMatrix::Constant(std::numeric_limits<double>::max());
  EXPECT_NE(Map::check(all_max), MapStatus::ok);
  EXPECT_EQ(Map::check(Map::RMatrix::Constant(kNaN<double>)), MapStatus::not_finite);
}

// Maps whose R R^T is a normal number but whose LDL^T pivots (smaller by
// about cond(R)^2) would not be: create() works on R scaled by a power of
// two, so W and R^+ are as accurate as for the same map in metres.
template <class S>
void expect_scale_free(const typename tendon::TendonMap<3, S>::RMatrix& r, double tol) {
  using Map = tendon::TendonMap<3, S>;
  const auto ref = Map::create(r);
  ASSERT_TRUE(ref.has_value());
  const S row = std::sqrt(r.rowwise().squaredNorm().maxCoeff());
  const S lo = std::sqrt(std::numeric_limits<S>::min());
  const S hi = std::sqrt(std::numeric_limits<S>::max() / S(4));
  for (S target : {S(1.01) * lo, S(8) * lo, S(1e3) * lo, S(0.9) * hi, S(1e-3) * hi}) {
    const S s = target / row;
    MapStatus st = MapStatus::ok;
    const auto map = Map::create(r * s, &st);
    ASSERT_TRUE(map.has_value()) << "largest row norm " << target << ": " << tendon::to_string(st);
    EXPECT_LT((map->W() - ref->W()).cwiseAbs().maxCoeff(), tol) << target;
    const auto pinv = (map->pseudo_inverse() * s).eval();
    EXPECT_LT((pinv - ref->pseudo_inverse()).cwiseAbs().maxCoeff(), tol * ref->pseudo_inverse().cwiseAbs().maxCoeff())
        << target;
    EXPECT_TRUE(map->RRt().allFinite() && map->P_inverse().allFinite()) << target;
  }
  // Just outside the normal range of R R^T: refused by name.
  for (S target : {S(0.99) * lo, S(2.01) * std::sqrt(std::numeric_limits<S>::max())}) {
    MapStatus st = MapStatus::ok;
    EXPECT_FALSE(Map::create(r * (target / row), &st).has_value()) << target;
    EXPECT_EQ(st, MapStatus::out_of_range) << target;
  }
}

TEST(MapBadInput, TinyAndHugeMapsKeepTheirNullSpaceAndPseudoInverse) {
  const auto r2 = tendon::presets::r2_index_radii<double>();
  expect_scale_free<double>(r2, 1e-12);
  // An ill-conditioned one (cond(R) about 114, null vector (0.55, 0.56,
  // 0.52, 0.32)): its smallest pivot is about 1e4 times below its largest.
  tendon::TendonMap<3, double>::RMatrix ill;
  ill << 1.0, -1.0, 0.02, 0.01,  //
      1.0, -0.97, 0.0, -0.01,    //
      0.0, 0.5, -0.6, 0.1;
  expect_scale_free<double>(ill, 1e-10);
  expect_scale_free<float>(tendon::presets::r2_index_radii<float>(), 1e-5);
}

TEST(MapBadInput, FloatMapAtTheEdgesOfItsRange) {
  using Map = tendon::TendonMap<3, float>;
  const auto r2 = tendon::presets::r2_index_radii<float>();
  for (float s : {1e-12f, 1e12f}) EXPECT_EQ(Map::check(r2 * s), MapStatus::ok) << s;
  for (float s : {1e22f, 1e-22f}) EXPECT_NE(Map::check(r2 * s), MapStatus::ok) << s;
  Map::RMatrix r = r2;
  r(0, 0) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(Map::check(r), MapStatus::not_finite);
}

}  // namespace
