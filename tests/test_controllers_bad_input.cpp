// The controllers under bad input, both laws in both scalars: non-finite
// and out-of-range readings and references, huge references and gains, a
// defined status and a finite command within the rated voltage every tick,
// the documented fault hold (docs/faults.md) and its recovery; and every
// configuration rule refused with its status. (Part of test_controllers.)
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "instances.hpp"

namespace {

using tendon::Algorithm;
using tendon::ControllerConfigStatus;
using tendon::ControlMode;
using tendon::ControlStatus;

template <class S>
constexpr S kNaN = std::numeric_limits<S>::quiet_NaN();
template <class S>
constexpr S kInf = std::numeric_limits<S>::infinity();

template <class S>
tendon::TensionDistribution<3, S> tda_for(Algorithm a) {
  return *tendon::TensionDistribution<3, S>::create(*tendon::presets::r2_index<S>(), {S(8.9), S(178)}, {a});
}

// The fault tests' configuration: the same gains for both laws (k_pi for
// the joint-space law), a rated 24 V and a 10 ms fault decay.
template <class S>
void set_law_gains(tendon::JointSpaceGains<3, S>& g) {
  g.kp.setConstant(S(30));
  g.kp_internal = S(0.05);
  g.kd = S(20);
}
template <class S>
void set_law_gains(tendon::TendonSpaceGains<S>& g) {
  g.kp = S(30);
  g.kd = S(20);
}

template <class C>
typename C::Config fault_config() {
  using S = typename C::Scalar;
  typename C::Config c;
  set_law_gains(c.gains);
  c.stiffness.k = Eigen::Matrix<S, 3, 1>(S(0.3), S(0.2), S(0.2));
  c.safety.u_max = S(24);
  c.safety.fault_decay_time = S(0.01);
  return c;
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
using Laws =
    ::testing::Types<LawCase<tendon::JointSpaceController<3, double>>,
                     LawCase<tendon::TendonSpaceController<3, double>>, LawCase<tendon::JointSpaceController<3, float>>,
                     LawCase<tendon::TendonSpaceController<3, float>>>;
TYPED_TEST_SUITE(ControllerBadInput, Laws);

template <class C>
C make_controller() {
  using S = typename C::Tda::scalar_type;
  return *C::create(tda_for<S>(Algorithm::exact), fault_config<C>());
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
  const auto& safety = fault_config<C>().safety;
  const S lim_f = safety.max_tension_reading, lim_v = safety.max_velocity_reading, lim_q = safety.max_angle_reading;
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
    for (int i = 0; i < 4; ++i)
      bads.push_back({0, i, sign * beyond * lim_f}), bads.push_back({1, i, sign * beyond * lim_v});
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
  const auto g = fault_config<C>().safety;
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
  auto stiff = fault_config<C>();
  stiff.stiffness.k.setConstant(S(5));
  for (S q : {big, -big, S(2) * stiff.safety.max_angle_reading}) {
    C c = *C::create(tda_for<S>(Algorithm::exact), stiff);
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

template <class S>
void set_huge_gains(tendon::JointSpaceGains<3, S>& g) {
  g.kp.setConstant(std::numeric_limits<S>::max());
  g.kp_internal = std::numeric_limits<S>::max();
  g.kd = std::numeric_limits<S>::max();
}
template <class S>
void set_huge_gains(tendon::TendonSpaceGains<S>& g) {
  g.kp = std::numeric_limits<S>::max();
  g.kd = std::numeric_limits<S>::max();
}

TYPED_TEST(ControllerBadInput, OverflowingGainsNeverGiveANonFiniteCommand) {
  // Gains so large that gain * reading overflows pass the configuration
  // check (they are finite); the tick must still hold a finite command.
  using C = typename TypeParam::Controller;
  using S = typename C::Tda::scalar_type;
  auto g = fault_config<C>();
  set_huge_gains(g.gains);
  C c = *C::create(tda_for<S>(Algorithm::exact), g);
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
    bad.tension(2) = k % 2 ? kNaN<S> : -S(2) * fault_config<C>().safety.max_tension_reading;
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
  bad.tension(2) = S(2) * fault_config<C>().safety.max_tension_reading;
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
    a = c.update(bad, good_reference<S>(), out);        // preload
    b = c.update(good_input<S>(), rbad, out);           // preload
    (void)c.update(one_bad, good_reference<S>(), out);  // stale
    d = c.update(two_bad, good_reference<S>(), out);    // held
  });
  EXPECT_EQ(h, ControlStatus::sensor_fault);
  EXPECT_EQ(a, ControlStatus::sensor_fault);
  EXPECT_EQ(b, ControlStatus::reference_fault);
  EXPECT_EQ(d, ControlStatus::sensor_fault);
}

// Every configuration rule, in both laws: the shared blocks and k_d.
template <class C>
void every_rule_is_refused_with_its_status() {
  using Config = typename C::Config;
  const auto tda = tda_for<double>(Algorithm::exact);
  struct Case {
    void (*change)(Config&);
    ControllerConfigStatus want;
  };
  const Case cases[] = {
      {[](auto& g) { g.gains.kd = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.stiffness.k(2) = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.safety.fault_decay_time = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.safety.max_angle_reading = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.gains.kd = -1e-300; }, ControllerConfigStatus::negative_gain},
      {[](auto& g) { g.stiffness.k(0) = -0.1; }, ControllerConfigStatus::negative_gain},
      {[](auto& g) { g.stiffness.ki = -1; }, ControllerConfigStatus::negative_gain},
      {[](auto& g) { g.safety.lock_gain = -1; }, ControllerConfigStatus::negative_gain},
      {[](auto& g) { g.safety.slack_guard_gain = -0.5; }, ControllerConfigStatus::negative_gain},
      {[](auto& g) { g.safety.lock_gain = kNaN<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.safety.slack_guard_gain = kInf<double>; }, ControllerConfigStatus::not_finite},
      {[](auto& g) { g.safety.u_max = -24; }, ControllerConfigStatus::bad_voltage_limit},
      {[](auto& g) { g.dt = -1e-3; }, ControllerConfigStatus::bad_period},
      {[](auto& g) { g.safety.max_tension_reading = 0; }, ControllerConfigStatus::bad_fault_limits},
      {[](auto& g) { g.safety.max_velocity_reading = -1; }, ControllerConfigStatus::bad_fault_limits},
      {[](auto& g) { g.safety.fault_decay_time = 0; }, ControllerConfigStatus::bad_fault_limits},
      {[](auto& g) { g.stiffness.integrator_limit = -1; }, ControllerConfigStatus::bad_fault_limits},
  };
  for (const Case& c : cases) {
    Config g = fault_config<C>();
    c.change(g);
    ControllerConfigStatus st = ControllerConfigStatus::ok;
    EXPECT_FALSE(C::create(tda, g, st).has_value());
    EXPECT_EQ(st, c.want);
    EXPECT_EQ(C::check(g), c.want);
    EXPECT_STRNE(tendon::to_string(st), "unknown");
  }
  // k_d = 0 is allowed: damping is optional.
  Config g = fault_config<C>();
  g.gains.kd = 0.0;
  EXPECT_TRUE(C::create(tda, g).has_value());
}

TEST(ControllerBadConfig, EveryRuleIsRefusedWithItsStatus) {
  every_rule_is_refused_with_its_status<tendon::JointSpaceController<3, double>>();
  every_rule_is_refused_with_its_status<tendon::TendonSpaceController<3, double>>();
  // The law's own gains: k_pi exists in joint space only.
  using C = tendon::JointSpaceController<3, double>;
  auto g = fault_config<C>();
  g.gains.kp_internal = -1e-300;
  ControllerConfigStatus st = ControllerConfigStatus::ok;
  EXPECT_FALSE(C::create(tda_for<double>(Algorithm::exact), g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::kp_internal_not_positive);
}

}  // namespace
