// The control laws tick by tick: (30) and (20)(21) against the formulas
// evaluated independently with dynamic-size matrices, the re-expression
// (36) of the tendon-space law, saturation, the integrator, refusal of bad
// gains, the fault hold, and no allocation.
#include <cmath>
#include <limits>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "random.hpp"

template class tendon::JointSpaceController<3, double>;
template class tendon::JointSpaceController<3, float>;
template class tendon::TendonSpaceController<3, double>;
template class tendon::TendonSpaceController<3, float>;

namespace {

using tendon::ControlMode;
using tendon::ControlStatus;
using Gains = tendon::ControllerGains<3, double>;
using Input = tendon::ControllerInput<3, double>;
using Reference = tendon::ControllerReference<3, double>;
using Output = tendon::ControllerOutput<3, double>;
using Tda = tendon::TensionDistribution<3, double>;

Tda r2_tda(double f_min = 8.9, double f_max = 178.0) {
  return *Tda::create(*tendon::presets::r2_index<double>(), {f_min, f_max});
}

Gains test_gains() {
  Gains g;
  g.kp = 30.0;
  g.kp_internal = 0.05;
  g.kd = 20.0;
  g.stiffness = Eigen::Vector3d(0.3, 0.2, 0.2);
  g.u_max = 1e6;  // no clamping unless a test asks for it
  return g;
}

// Independent evaluation of (30) and (21) with dynamic matrices built from
// the raw radii, not from TendonMap.
struct Reference30 {
  Eigen::MatrixXd P;
  explicit Reference30(const Eigen::MatrixXd& R) {
    Eigen::FullPivLU<Eigen::MatrixXd> lu(R);
    Eigen::VectorXd w = lu.kernel().col(0);
    w.normalize();
    if (w.sum() < 0) w = -w;
    P.resize(R.rows() + 1, R.cols());
    P << R, w.transpose();
  }
};

TEST(JointSpaceLaw, MatchesEquation30) {
  const Tda tda = r2_tda();
  const Gains g = test_gains();
  auto ctl = *tendon::JointSpaceController<3>::create(tda, g);
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  auto rng = tendon_test::make_rng(7001);
  std::uniform_real_distribution<double> uf(5.0, 150.0), uv(-0.05, 0.05), uq(-1.0, 1.0);
  for (int c = 0; c < tendon_test::random_cases(); ++c) {
    Input in;
    for (int i = 0; i < 4; ++i) in.tension(i) = uf(rng), in.actuator_velocity(i) = uv(rng);
    for (int i = 0; i < 3; ++i) in.joint_angle(i) = uq(rng);
    Reference r;
    r.mode = ControlMode::stiffness;
    for (int i = 0; i < 3; ++i) r.q_d(i) = uq(rng);
    Output out;
    (void)ctl.update(in, r, out);
    // (22), then the TDA (checked elsewhere), then (30).
    const Eigen::VectorXd tau_d = -(g.stiffness.array() * (in.joint_angle - r.q_d).array()).matrix();
    ASSERT_LT((out.tau_d - tau_d).norm(), 1e-15);
    Eigen::VectorXd tau_bar_d(4);
    tau_bar_d << out.tda.alpha * tau_d, out.tda.t;
    Eigen::VectorXd kp_diag(4);
    kp_diag << g.kp, g.kp, g.kp, g.kp_internal;
    const Eigen::VectorXd u = -ref30.P.transpose() * kp_diag.asDiagonal() * (ref30.P * Eigen::VectorXd(in.tension) - tau_bar_d) -
                              g.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + u.cwiseAbs().maxCoeff())) << "case " << c;
  }
}

TEST(TendonSpaceLaw, MatchesEquations20And21AndTheReexpression36) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  g.kp = 0.02;
  auto ctl = *tendon::TendonSpaceController<3>::create(tda, g);
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  const Eigen::MatrixXd P_inv = ref30.P.inverse();
  auto rng = tendon_test::make_rng(7002);
  std::uniform_real_distribution<double> uf(5.0, 150.0), uv(-0.05, 0.05), ut(-0.3, 0.3);
  for (int c = 0; c < tendon_test::random_cases(); ++c) {
    Input in;
    for (int i = 0; i < 4; ++i) in.tension(i) = uf(rng), in.actuator_velocity(i) = uv(rng);
    Reference r;
    r.mode = ControlMode::torque;
    for (int i = 0; i < 3; ++i) r.tau_d(i) = ut(rng);
    Output out;
    (void)ctl.update(in, r, out);
    // (20): f_d = P^-1 (alpha tau_d; t_d)
    Eigen::VectorXd tau_bar_d(4);
    tau_bar_d << out.tda.alpha * r.tau_d, out.tda.t;
    const Eigen::VectorXd f_d = P_inv * tau_bar_d;
    ASSERT_LT((out.f_d - f_d).cwiseAbs().maxCoeff(), 1e-9);
    // (21)
    const Eigen::VectorXd u21 = -g.kp * (Eigen::VectorXd(in.tension) - f_d) - g.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u21).cwiseAbs().maxCoeff(), 1e-9);
    // (36): u = -P^-1 k_p (tau_bar - tau_bar_d) - k_d xdot
    const Eigen::VectorXd u36 = -P_inv * g.kp * (ref30.P * Eigen::VectorXd(in.tension) - tau_bar_d) -
                                g.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u36).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Controllers, CommandsSaturateAtTheRatedVoltage) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  g.u_max = 0.5;
  auto js = *tendon::JointSpaceController<3>::create(tda, g);
  auto ts = *tendon::TendonSpaceController<3>::create(tda, g);
  Input in;
  in.tension << 150, 5, 150, 5;
  Reference r;
  r.mode = ControlMode::stiffness;
  r.q_d << 0.5, -1.0, 1.5;
  Output a, b;
  (void)js.update(in, r, a);
  (void)ts.update(in, r, b);
  EXPECT_LE(a.u.cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LE(b.u.cwiseAbs().maxCoeff(), 0.5);
  EXPECT_GT(a.saturated, 0);
  EXPECT_GT(b.saturated, 0);
  EXPECT_DOUBLE_EQ(a.u.cwiseAbs().maxCoeff(), 0.5);
  EXPECT_DOUBLE_EQ(b.u.cwiseAbs().maxCoeff(), 0.5);
}

TEST(Controllers, TorqueModeUsesTheReferenceTorque) {
  const Tda tda = r2_tda();
  auto js = *tendon::JointSpaceController<3>::create(tda, test_gains());
  Input in;
  in.joint_angle << 0.3, 0.3, 0.3;  // ignored in torque mode
  Reference r;
  r.mode = ControlMode::torque;
  r.tau_d << 0.01, 0.1, -0.05;
  Output out;
  EXPECT_EQ(js.update(in, r, out), ControlStatus::ok);
  EXPECT_EQ(out.tau_d, r.tau_d);
  EXPECT_NEAR(out.tda.alpha, 1.0, 0.0);
}

TEST(Controllers, ScaledTorqueIsReported) {
  const Tda tda = r2_tda(4.4, 36.0);
  auto js = *tendon::JointSpaceController<3>::create(tda, test_gains());
  Input in;
  Reference r;
  r.mode = ControlMode::torque;
  r.tau_d << 0.0, 2.0, 0.0;  // far beyond what 36 N allows
  Output out;
  EXPECT_EQ(js.update(in, r, out), ControlStatus::scaled);
  EXPECT_LT(out.tda.alpha, 1.0);
  EXPECT_LE(out.f_d.maxCoeff(), 36.0 + 1e-9);
}

// A capped paper iterate leaves the limits; both laws ask for it clamped
// into them instead, and drive towards that: (21) with the clamped f_d,
// and (30) with P f_d in place of (alpha tau_d; t_d).
TEST(Controllers, CappedPaperIterateIsClampedIntoTheLimits) {
  const auto map = *tendon::presets::r2_index<double>();
  const Tda tda = *Tda::create(map, {8.9, 178.0}, tendon::Algorithm::paper, 1);
  const Gains g = test_gains();
  auto js = *tendon::JointSpaceController<3>::create(tda, g);
  auto ts = *tendon::TendonSpaceController<3>::create(tda, g);
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  Input in;
  in.tension << 40, 60, 80, 100;
  in.actuator_velocity << 0.01, -0.02, 0.03, -0.04;
  Reference r;
  r.mode = ControlMode::torque;
  r.tau_d << 1.0, 1.0, 1.0;  // far beyond 178 N: line 2's iterate is outside the box
  const auto raw = tda.solve(r.tau_d);
  ASSERT_EQ(raw.status, tendon::SolveStatus::capped);
  ASSERT_GT(raw.f.maxCoeff(), 178.0);
  const Eigen::Vector4d clamped = raw.f.cwiseMax(8.9).cwiseMin(178.0);
  const Eigen::Vector4d xdot = in.actuator_velocity;
  Output a, b;
  EXPECT_EQ(js.update(in, r, a), ControlStatus::capped);
  EXPECT_EQ(ts.update(in, r, b), ControlStatus::capped);
  for (const Output* o : {&a, &b}) {
    EXPECT_EQ(o->f_d, clamped);
    EXPECT_EQ(o->tda.f, raw.f);  // the TDA's own answer is reported as computed
  }
  const Eigen::Vector4d u21 = -g.kp * (Eigen::Vector4d(in.tension) - clamped) - g.kd * xdot;
  EXPECT_LT((b.u - u21).cwiseAbs().maxCoeff(), 1e-9);
  Eigen::VectorXd e = ref30.P * (Eigen::VectorXd(in.tension) - Eigen::VectorXd(clamped));
  e.head(3) *= g.kp;
  e(3) *= g.kp_internal;
  const Eigen::VectorXd u30 = -ref30.P.transpose() * e - g.kd * Eigen::VectorXd(xdot);
  EXPECT_LT((a.u - u30).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Controllers, BadGainsAreRefused) {
  const Tda tda = r2_tda();
  tendon::ControllerConfigStatus st = tendon::ControllerConfigStatus::ok;
  Gains g = test_gains();
  g.kd = -1;
  EXPECT_FALSE(tendon::JointSpaceController<3>::create(tda, g, &st).has_value());
  EXPECT_EQ(st, tendon::ControllerConfigStatus::negative_gain);
  g = test_gains();
  g.kp = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(tendon::TendonSpaceController<3>::create(tda, g, &st).has_value());
  EXPECT_EQ(st, tendon::ControllerConfigStatus::not_finite);
  g = test_gains();
  g.u_max = 0;
  EXPECT_FALSE(tendon::JointSpaceController<3>::create(tda, g, &st).has_value());
  EXPECT_EQ(st, tendon::ControllerConfigStatus::bad_voltage_limit);
  g = test_gains();
  g.dt = 0;
  EXPECT_FALSE(tendon::JointSpaceController<3>::create(tda, g, &st).has_value());
  EXPECT_EQ(st, tendon::ControllerConfigStatus::bad_period);
}

// The sane readings and stiffness reference the fault tests start from.
Input sane_input() {
  Input in;
  in.tension << 20, 30, 25, 25;
  return in;
}
Reference sane_reference() {
  Reference r;
  r.q_d << 0.0, 0.5, 0.5;
  return r;
}

TEST(Controllers, FaultHoldDecaysAndRecovers) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  g.fault_decay_time = 0.01;
  auto js = *tendon::JointSpaceController<3>::create(tda, g);
  const Input good = sane_input();
  const Reference r = sane_reference();
  Output out;
  (void)js.update(good, r, out);
  const Eigen::Vector4d u_good = out.u;
  ASSERT_GT(u_good.norm(), 0.0);
  // Two bad load cells: the tension loop cannot run, the command decays.
  Input bad = good;
  bad.tension(2) = std::numeric_limits<double>::quiet_NaN();
  bad.tension(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
  EXPECT_TRUE(out.u.allFinite());
  EXPECT_NEAR((out.u - std::exp(-0.1) * u_good).norm(), 0.0, 1e-12);  // dt/tau = 0.001/0.01
  for (int k = 0; k < 200; ++k) (void)js.update(bad, r, out);
  EXPECT_LT(out.u.norm(), 1e-6 * u_good.norm());
  // Out-of-range readings are faults too.
  bad = good;
  bad.actuator_velocity(0) = 1e9;
  EXPECT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
  // A bad reference holds as well.
  Reference rbad = r;
  rbad.q_d(1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(js.update(good, rbad, out), ControlStatus::reference_fault);
  EXPECT_TRUE(out.u.allFinite());
  // Sane again: the law resumes.
  EXPECT_EQ(js.update(good, r, out), ControlStatus::ok);
  EXPECT_LT((out.u - u_good).norm(), 1e-12);
}

TEST(Controllers, ActuatorLockHoldsWhereTheTensionLoopCannotRun) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  g.lock_gain = 3e4;  // [V/m]
  auto js = *tendon::JointSpaceController<3>::create(tda, g);
  const Input good = sane_input();
  const Reference r = sane_reference();
  Output out;
  (void)js.update(good, r, out);
  const Eigen::Vector4d u_good = out.u;
  ASSERT_GT(u_good.norm(), 0.0);
  // Two lost load cells, the actuators moving: u = u0 - lock_gain dx - kd xdot,
  // dx integrated from the velocity readings since the lock began.
  Input bad = good;
  bad.tension(0) = std::numeric_limits<double>::quiet_NaN();
  bad.tension(3) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector4d v(1e-4, -2e-4, 3e-4, 0.0);  // [m/s]
  bad.actuator_velocity = v;
  Eigen::Vector4d dx = Eigen::Vector4d::Zero();
  for (int k = 1; k <= 50; ++k) {
    ASSERT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
    dx += g.dt * v;
    const Eigen::Vector4d want = (u_good - g.lock_gain * dx - g.kd * v).cwiseMax(-g.u_max).cwiseMin(g.u_max);
    ASSERT_LT((out.u - want).norm(), 1e-9) << "tick " << k;
  }
  // A bad velocity reading as well: no position to hold, the command decays.
  Input worse = bad;
  worse.actuator_velocity(1) = std::numeric_limits<double>::infinity();
  const Eigen::Vector4d before = out.u;
  EXPECT_EQ(js.update(worse, r, out), ControlStatus::sensor_fault);
  EXPECT_LT((out.u - std::exp(-g.dt / g.fault_decay_time) * before).norm(), 1e-12);
  // Sane again: the law resumes as if nothing happened; a new lock starts afresh.
  EXPECT_EQ(js.update(good, r, out), ControlStatus::ok);
  EXPECT_LT((out.u - u_good).norm(), 1e-12);
  bad.actuator_velocity.setZero();
  EXPECT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
  EXPECT_LT((out.u - u_good).norm(), 1e-12);
}

TEST(Controllers, SlackGuardAddsPullOnlyBelowFmin) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  auto plain_js = *tendon::JointSpaceController<3>::create(tda, g);
  auto plain_ts = *tendon::TendonSpaceController<3>::create(tda, g);
  g.slack_guard_gain = 2.0;  // [V/N]
  auto guarded_js = *tendon::JointSpaceController<3>::create(tda, g);
  auto guarded_ts = *tendon::TendonSpaceController<3>::create(tda, g);
  const double f_min = tda.limits().f_min;
  Reference r;
  r.q_d << 0.0, 0.5, 0.5;
  Input in;
  in.tension << 20, f_min - 3.0, 25, f_min + 1.0;  // tendon 1 below f_min
  Output a, b;
  Eigen::Vector4d extra = Eigen::Vector4d::Zero();
  extra(1) = 2.0 * 3.0;
  (void)plain_js.update(in, r, a);
  (void)guarded_js.update(in, r, b);
  EXPECT_LT((b.u - a.u - extra).norm(), 1e-12);
  (void)plain_ts.update(in, r, a);
  (void)guarded_ts.update(in, r, b);
  EXPECT_LT((b.u - a.u - extra).norm(), 1e-12);
  // Every tension at or above f_min: the law as written.
  in.tension(1) = f_min;
  (void)plain_js.update(in, r, a);
  (void)guarded_js.update(in, r, b);
  EXPECT_EQ(a.u, b.u);
}

TEST(Controllers, IntegratorIsOffByDefaultAndBounded) {
  const Tda tda = r2_tda();
  Gains g = test_gains();
  auto plain = *tendon::JointSpaceController<3>::create(tda, g);
  g.ki = 5.0;
  g.integrator_limit = 0.02;
  auto integ = *tendon::JointSpaceController<3>::create(tda, g);
  Input in;
  in.tension << 20, 30, 25, 25;
  Reference r;
  r.q_d << 0.0, 0.1, 0.0;  // a constant error of 0.1 rad on joint 1
  Output a, b;
  for (int k = 0; k < 1000; ++k) {
    (void)plain.update(in, r, a);
    (void)integ.update(in, r, b);
  }
  EXPECT_NEAR(a.tau_d(1), 0.2 * 0.1, 1e-15);  // (22) alone
  // After 1 s: ki * 1 s * 0.1 rad = 0.5 N·m, bounded at 0.02 N·m.
  EXPECT_NEAR(b.tau_d(1) - a.tau_d(1), 0.02, 1e-12);
  EXPECT_NEAR(b.tau_d(0), a.tau_d(0), 1e-15);
  // reset() clears it: the first tick is (22) alone, the second carries
  // one period's integral.
  integ.reset();
  (void)integ.update(in, r, b);
  EXPECT_NEAR(b.tau_d(1) - a.tau_d(1), 0.0, 1e-15);
  (void)integ.update(in, r, b);
  EXPECT_NEAR(b.tau_d(1) - a.tau_d(1), 5.0 * 0.001 * 0.1, 1e-12);
}

TEST(Controllers, TickDoesNotAllocate) {
  const Tda tda = r2_tda();
  auto js = *tendon::JointSpaceController<3>::create(tda, test_gains());
  auto ts = *tendon::TendonSpaceController<3>::create(tda, test_gains());
  const auto tdaf = *tendon::TensionDistribution<3, float>::create(*tendon::presets::r2_index<float>(), {8.9f, 178.f});
  tendon::ControllerGains<3, float> gf;
  gf.kp = 30.f;
  gf.kp_internal = 0.05f;
  gf.kd = 20.f;
  gf.stiffness << 0.3f, 0.2f, 0.2f;
  gf.u_max = 24.f;
  auto jf = *tendon::JointSpaceController<3, float>::create(tdaf, gf);
  Input in;
  in.tension << 20, 30, 25, 25;
  Reference r;
  r.q_d << 0.1, 0.5, 0.9;
  Output out;
  tendon::ControllerInput<3, float> inf;
  tendon::ControllerReference<3, float> rf;
  tendon::ControllerOutput<3, float> outf;
  TENDON_EXPECT_NO_ALLOCATION({
    for (int k = 0; k < 100; ++k) {
      (void)js.update(in, r, out);
      (void)ts.update(in, r, out);
      (void)jf.update(inf, rf, outf);
    }
  });
  EXPECT_TRUE(out.u.allFinite());
}

TEST(ControlStatus, EveryValueHasAName) {
  for (auto s : {ControlStatus::ok, ControlStatus::scaled, ControlStatus::capped, ControlStatus::sensor_fault,
                 ControlStatus::reference_fault})
    EXPECT_STRNE(tendon::to_string(s), "unknown");
}

}  // namespace
