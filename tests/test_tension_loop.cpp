// The tension loop's feedforward and integral (tendon::TensionLoopSettings)
// on the simulated finger. At rest a DC motor holds a tension f with
// u = r f (r = R rho / K_t), so a law u = A (f_d - f) + r_ff f_d leaves
// (A + r I)(f_d - f) = (r - r_ff) f_d: the error this file predicts on its
// own (A = P^T K_p P in joint space, k_p I in tendon space) and checks
// against the plant, for a motor whose r is 2.7 times R2's.
#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>

#include <tendon/experiments/experiments.hpp>

#include "alloc_probe.hpp"

namespace {

namespace tx = tendon::experiments;
using Vec4 = Eigen::Vector4d;

// R2 with a 12 V motor of 2.3 ohm and K_t 0.027 N·m/A behind 1:30 and a
// 6 mm spool: r = 2.3 * (0.006 / 30) / 0.027 = 0.017 V/N.
tx::FingerSpec weak_motor(tx::FingerSpec f) {
  for (auto& m : f.actuators) {
    m.resistance = 2.3;
    m.torque_constant = 0.027;
    m.back_emf_constant = 0.027;
    m.gear_ratio = 30.0;
    m.screw_lead = 2.0 * M_PI * 0.006;
    m.rated_voltage = 12.0;
    m.current_limit = 2.0;
  }
  return f;
}

double stall_voltage(const tx::FingerSpec& f) {
  const auto& m = f.actuators.front();
  return m.resistance * (m.screw_lead / (2.0 * M_PI * m.gear_ratio)) / m.torque_constant;
}

double last_speed = 0;  // the joints' largest speed at the end of the last hold() [rad/s]

struct Rest {
  Vec4 f_d, f;     // the last tick's request and the plant's true tension [N]
  Vec4 predicted;  // f_d - f by (A + r I)^-1 (r - r_ff) f_d [N]
};

// The finger held at q_d = 0 under a load on the proximal joint, with the
// floor off so that f_d is the TDA's alone, for 3 s; the last tick.
template <class Controller>
Rest hold(const tx::FingerSpec& finger, typename Controller::Config config, bool joint_space, int ticks = 0) {
  tx::SetupT<3> s = tx::make_setup<3>(finger, finger.f_min, finger.f_max, tx::GainRule::fastest_pole, 4.0, true);
  config.floor = {};
  tendon::sim::Plant<3> plant(s.plant);
  auto c = Controller::create(s.tda, config);
  EXPECT_TRUE(c.has_value());
  tx::preload(plant, s);
  plant.set_external_torque(Eigen::Vector3d(0.0, 0.15, 0.05));
  typename Controller::Input in;
  typename Controller::Reference ref;
  typename Controller::Output out;
  // Long enough for the slowest closed loop to come to rest: 3 s in joint
  // space (poles at 4 rad/s), 30 s in tendon space ((27) has a pole near 0.5 rad/s).
  if (ticks == 0) ticks = joint_space ? 3000 : 30000;
  for (int k = 0; k < ticks; ++k) (void)tendon::sim::tick(plant, *c, in, ref, out, 1e-3);
  last_speed = plant.state().qdot.cwiseAbs().maxCoeff();
  Rest r{out.f_d, plant.state().tension, Vec4::Zero()};
  Eigen::Matrix4d A;
  if constexpr (std::is_same_v<Controller, tendon::JointSpaceController<3, double>>) {
    Vec4 kp;
    kp << config.gains.kp, config.gains.kp_internal;
    A = s.map.P().transpose() * kp.asDiagonal() * s.map.P();
  } else {
    A = Eigen::Matrix4d::Identity() * config.gains.kp;
  }
  const double r_plant = stall_voltage(finger);
  r.predicted =
      (A + r_plant * Eigen::Matrix4d::Identity()).inverse() * ((r_plant - config.tension.feedforward) * r.f_d);
  return r;
}

const tx::FingerSpec& finger() {
  static const tx::FingerSpec f = weak_motor(tx::builtin_finger());
  return f;
}

tx::SetupT<3> setup() {
  return tx::make_setup<3>(finger(), finger().f_min, finger().f_max, tx::GainRule::fastest_pole, 4.0, true);
}

TEST(TensionLoop, TheExperimentsFeedForwardTheFilesStallVoltage) {
  const tx::SetupT<3> s = setup();
  EXPECT_NEAR(s.joint_config.tension.feedforward, stall_voltage(finger()), 1e-12);
  EXPECT_NEAR(s.tendon_config.tension.feedforward, stall_voltage(finger()), 1e-12);
  EXPECT_NEAR(stall_voltage(finger()) / stall_voltage(tx::builtin_finger()), 2.7, 0.05);
}

TEST(TensionLoop, WithoutFeedforwardTheTensionsSagAsPredictedInEitherLaw) {
  for (bool joint : {true, false}) {
    tx::SetupT<3> s = setup();
    tx::without_feedforward(s);
    const Rest r = joint ? hold<tendon::JointSpaceController<3, double>>(finger(), s.joint_config, true)
                         : hold<tendon::TendonSpaceController<3, double>>(finger(), s.tendon_config, false);
    const Vec4 error = r.f_d - r.f;
    // The sag is real (the most loaded tendon by over 1 N) and as predicted to 3%.
    EXPECT_GT(error.maxCoeff(), 1.0) << (joint ? "joint" : "tendon") << " space";
    EXPECT_LT((error - r.predicted).norm(), 0.03 * r.predicted.norm())
        << (joint ? "joint" : "tendon") << " space: error " << error.transpose() << ", predicted "
        << r.predicted.transpose();
  }
}

TEST(TensionLoop, FeedforwardOfTheTrueStallVoltageHoldsTheRequestedTensions) {
  for (bool joint : {true, false}) {
    tx::SetupT<3> s = setup();
    tx::SetupT<3> without = s;
    tx::without_feedforward(without);
    const Rest on = joint ? hold<tendon::JointSpaceController<3, double>>(finger(), s.joint_config, true)
                          : hold<tendon::TendonSpaceController<3, double>>(finger(), s.tendon_config, false);
    const Rest off = joint ? hold<tendon::JointSpaceController<3, double>>(finger(), without.joint_config, true)
                           : hold<tendon::TendonSpaceController<3, double>>(finger(), without.tendon_config, false);
    EXPECT_LT((on.f_d - on.f).cwiseAbs().maxCoeff(), 0.02 * (off.f_d - off.f).cwiseAbs().maxCoeff())
        << (joint ? "joint" : "tendon") << " space: " << (on.f_d - on.f).transpose();
  }
}

TEST(TensionLoop, IntegralActionRemovesWhatAWrongFeedforwardLeaves) {
  tx::SetupT<3> s = setup();
  auto c = s.joint_config;
  c.tension.feedforward = 0.5 * stall_voltage(finger());  // the motor's r off by half
  const Rest p = hold<tendon::JointSpaceController<3, double>>(finger(), c, true);
  EXPECT_GT((p.f_d - p.f).maxCoeff(), 0.5);
  EXPECT_LT((p.f_d - p.f - p.predicted).norm(), 0.03 * p.predicted.norm());
  c.tension.ki = 1.0;  // [V/(N·s)]
  c.tension.integral_limit = 3.0;
  // The integral's slowest mode with the stiffness law is near 1.4 rad/s: 12 s.
  const Rest i = hold<tendon::JointSpaceController<3, double>>(finger(), c, true, 12000);
  EXPECT_LT(last_speed, 1e-4);
  EXPECT_LT((i.f_d - i.f).cwiseAbs().maxCoeff(), 0.02 * (p.f_d - p.f).cwiseAbs().maxCoeff())
      << (i.f_d - i.f).transpose();
}

TEST(TensionLoop, TheIntegralIsBoundedFrozenInAFaultAndTheTickAllocatesNothing) {
  tx::SetupT<3> s = setup();
  auto c = s.joint_config;
  c.tension.feedforward = 0;
  c.tension.ki = 100.0;
  c.tension.integral_limit = 0.25;
  auto controller = *tendon::JointSpaceController<3, double>::create(s.tda, c);
  tendon::ControllerInput<3, double> in;
  tendon::ControllerReference<3, double> ref;
  tendon::ControllerOutput<3, double> out;
  in.tension.setZero();  // every tendon far below its request: the integral runs to its bound
  for (int k = 0; k < 200; ++k) TENDON_EXPECT_NO_ALLOCATION((void)controller.update(in, ref, out));
  tendon::ControllerOutput<3, double> plain;
  auto p = s.joint_config;
  p.tension.feedforward = 0;
  auto reference = *tendon::JointSpaceController<3, double>::create(s.tda, p);
  (void)reference.update(in, ref, plain);
  // u of the law, plus the integral at its bound on every tendon.
  EXPECT_LT((out.u - plain.u - Vec4::Constant(0.25)).cwiseAbs().maxCoeff(), 1e-9) << (out.u - plain.u).transpose();
  // A NaN load cell holds (sensor fault); the integral does not move meanwhile.
  in.tension(0) = std::nan("");
  in.tension(1) = std::nan("");
  for (int k = 0; k < 50; ++k) EXPECT_EQ(controller.update(in, ref, out), tendon::ControlStatus::sensor_fault);
  in.tension.setZero();
  (void)controller.update(in, ref, out);
  EXPECT_LT((out.u - plain.u - Vec4::Constant(0.25)).cwiseAbs().maxCoeff(), 1e-9);
  controller.reset();
  (void)controller.update(in, ref, out);
  // After reset() the integral starts from one step of ki * dt * (f_d - f).
  EXPECT_LT((out.u - plain.u).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(TensionLoop, TheReferencesInternalTensionAddsAlongWUpToFmaxAndRefusesBadValues) {
  tx::SetupT<3> s = setup();
  auto c = s.joint_config;
  c.floor = {};
  auto controller = *tendon::JointSpaceController<3, double>::create(s.tda, c);
  tendon::ControllerInput<3, double> in;
  in.tension = controller.preload_tensions();
  tendon::ControllerReference<3, double> ref;
  ref.q_d << 0.0, 0.3, 0.2;
  tendon::ControllerOutput<3, double> plain, raised;
  ASSERT_EQ(controller.update(in, ref, plain), tendon::ControlStatus::ok);
  controller.reset();
  ref.internal_tension = 12.0;
  ASSERT_EQ(controller.update(in, ref, raised), tendon::ControlStatus::ok);
  // 12 N along w: the joint torques R f_d unchanged, the margin says it.
  EXPECT_LT((raised.f_d - plain.f_d - 12.0 * s.map.w()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(raised.margin - plain.margin, 12.0, 1e-9);
  EXPECT_LT((s.map.R() * (raised.f_d - plain.f_d)).cwiseAbs().maxCoeff(), 1e-9);
  // More than f_max leaves room for: what there is, the top tension at f_max.
  controller.reset();
  ref.internal_tension = 1e3;
  ASSERT_EQ(controller.update(in, ref, raised), tendon::ControlStatus::ok);
  EXPECT_NEAR(raised.f_d.maxCoeff(), s.tda.limits().f_max, 1e-9);
  for (double bad : {-1.0, std::nan(""), 1e9}) {
    ref.internal_tension = bad;
    EXPECT_EQ(controller.update(in, ref, raised), tendon::ControlStatus::reference_fault) << bad;
  }
}

TEST(TensionLoop, BadSettingsAreRefusedByName) {
  tx::SetupT<3> s = setup();
  for (int field = 0; field < 3; ++field) {
    auto c = s.joint_config;
    (field == 0 ? c.tension.feedforward : field == 1 ? c.tension.ki : c.tension.integral_limit) = -1.0;
    tendon::ControllerConfigStatus st = tendon::ControllerConfigStatus::ok;
    EXPECT_FALSE((tendon::JointSpaceController<3, double>::create(s.tda, c, st).has_value())) << field;
    EXPECT_EQ(st, field == 2 ? tendon::ControllerConfigStatus::bad_fault_limits
                             : tendon::ControllerConfigStatus::negative_gain)
        << field;
  }
}

// The user's report: a thumb on the weak motor, ramped in torque mode.
// Without the feedforward one tendon's true tension falls below f_min and
// the top tension stops short of f_max; with the experiments' default it
// stays within both.
TEST(TensionLoop, TheWeakMotorThumbsRampKeepsItsTensionsWithinTheLimits) {
  tx::RampSettings st;
  st.finger = weak_motor(tx::load_finger(std::string(TENDON_SOURCE_DIR) + "/fingers/examples/thumb.json"));
  st.ideal_sensors = true;
  const tx::RampRun with = tx::run_torque_ramp(st);
  st.feedforward = false;
  const tx::RampRun without = tx::run_torque_ramp(st);
  const double f_min = with.report.f_min;
  EXPECT_LT(without.report.true_tension_min, f_min - 0.3);
  EXPECT_GE(with.report.true_tension_min, f_min - 0.05);
  EXPECT_GT(with.report.tension_max, 0.98 * with.report.f_max);
  EXPECT_LT(without.report.tension_max, 0.93 * with.report.f_max);
}

}  // namespace
