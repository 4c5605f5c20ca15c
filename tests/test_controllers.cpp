// The control laws tick by tick: (30) and (20)(21) against the formulas
// evaluated independently with dynamic-size matrices, per-joint torque
// gains, the re-expression (36) of the tendon-space law, saturation, the
// integrator, refusal of bad configurations, the status of a tick against
// what its outputs imply, the fault hold, and no allocation. Bad input:
// test_controllers_bad_input.cpp (the same binary).
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/tendon.hpp>

#include "alloc_probe.hpp"
#include "instances.hpp"
#include "random.hpp"
#include "tda_solve.hpp"

// Every member of both laws, in both scalars, compiles in
// support/instances.cpp (JointSpaceController and TendonSpaceController
// are aliases of Controller<Law>).

namespace {

using tendon::Algorithm;
using tendon::ControllerConfigStatus;
using tendon::ControlMode;
using tendon::ControlStatus;
using tendon::SolveStatus;
using Js = tendon::JointSpaceController<3, double>;
using Ts = tendon::TendonSpaceController<3, double>;
using JsConfig = Js::Config;
using TsConfig = Ts::Config;
using Input = tendon::ControllerInput<3, double>;
using Reference = tendon::ControllerReference<3, double>;
using Output = tendon::ControllerOutput<3, double>;
using Tda = tendon::TensionDistribution<3, double>;

Tda r2_tda(double f_min = 8.9, double f_max = 178.0) {
  return *Tda::create(*tendon::presets::r2_index<double>(), {f_min, f_max});
}

// The shared blocks of the test configurations: K of Table 1 and a rated
// voltage so high that no command is clamped unless a test asks for it.
template <class Config>
Config with_test_blocks(Config c) {
  c.stiffness.k = Eigen::Vector3d(0.3, 0.2, 0.2);
  c.safety.u_max = 1e6;
  return c;
}

// k_p = 30 on every joint, k_pi = 0.05, k_d = 20 (joint space).
JsConfig js_config() {
  JsConfig c;
  c.gains.kp.setConstant(30.0);
  c.gains.kp_internal = 0.05;
  c.gains.kd = 20.0;
  return with_test_blocks(c);
}

// k_p = 30, k_d = 20 (tendon space).
TsConfig ts_config() {
  TsConfig c;
  c.gains.kp = 30.0;
  c.gains.kd = 20.0;
  return with_test_blocks(c);
}

// The tension floor on (FloorSettings): G(0), the stall voltage, the offset.
template <class Config>
Config with_floor(Config c, double g0, double r, double offset) {
  c.floor.motor_dc_gain = g0;
  c.floor.stall_voltage = r;
  c.floor.offset = offset;
  return c;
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
  const JsConfig g = js_config();
  auto ctl = *Js::create(tda, g);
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
    const Eigen::VectorXd tau_d = -(g.stiffness.k.array() * (in.joint_angle - r.q_d).array()).matrix();
    ASSERT_LT((out.tau_d - tau_d).norm(), 1e-15);
    Eigen::VectorXd tau_bar_d(4);
    tau_bar_d << out.tda.alpha * tau_d, out.tda.t;
    Eigen::VectorXd kp_diag(4);
    kp_diag << g.gains.kp, g.gains.kp_internal;
    const Eigen::VectorXd u =
        -ref30.P.transpose() * kp_diag.asDiagonal() * (ref30.P * Eigen::VectorXd(in.tension) - tau_bar_d) -
        g.gains.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + u.cwiseAbs().maxCoeff())) << "case " << c;
  }
}

TEST(TendonSpaceLaw, MatchesEquations20And21AndTheReexpression36) {
  const Tda tda = r2_tda();
  TsConfig g = ts_config();
  g.gains.kp = 0.02;
  auto ctl = *Ts::create(tda, g);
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
    const Eigen::VectorXd u21 =
        -g.gains.kp * (Eigen::VectorXd(in.tension) - f_d) - g.gains.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u21).cwiseAbs().maxCoeff(), 1e-9);
    // (36): u = -P^-1 k_p (tau_bar - tau_bar_d) - k_d xdot
    const Eigen::VectorXd u36 = -P_inv * g.gains.kp * (ref30.P * Eigen::VectorXd(in.tension) - tau_bar_d) -
                                g.gains.kd * Eigen::VectorXd(in.actuator_velocity);
    ASSERT_LT((out.u - u36).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(Controllers, CommandsSaturateAtTheRatedVoltage) {
  const Tda tda = r2_tda();
  JsConfig gj = js_config();
  TsConfig gt = ts_config();
  gj.safety.u_max = 0.5;
  gt.safety.u_max = 0.5;
  auto js = *Js::create(tda, gj);
  auto ts = *Ts::create(tda, gt);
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

// The command beyond u_max, limited: scaled as a whole (the default; its
// direction kept) or clamped motor by motor, against the same tick run
// with no voltage limit in reach.
template <class C, class Config>
void expect_saturation_modes(const Tda& tda, Config cfg) {
  Input in;
  in.tension << 150, 5, 150, 5;
  Reference r;
  r.mode = ControlMode::stiffness;
  r.q_d << 0.5, -1.0, 1.5;
  Output free_run, scaled, clamped;
  cfg.safety.u_max = 1e9;
  (void)C::create(tda, cfg)->update(in, r, free_run);
  const Eigen::Vector4d u0 = free_run.u;
  ASSERT_EQ(free_run.saturated, 0);
  const double u_max = 0.25 * u0.cwiseAbs().maxCoeff();
  ASSERT_GT(u0.cwiseAbs().minCoeff(), 0.0);
  cfg.safety.u_max = u_max;
  EXPECT_EQ(cfg.safety.saturation, tendon::Saturation::scale);  // the default
  (void)C::create(tda, cfg)->update(in, r, scaled);
  cfg.safety.saturation = tendon::Saturation::clamp;
  (void)C::create(tda, cfg)->update(in, r, clamped);
  const Eigen::Vector4d want_scaled = u0 * (u_max / u0.cwiseAbs().maxCoeff());
  const Eigen::Vector4d want_clamped = u0.cwiseMax(-u_max).cwiseMin(u_max);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(scaled.u(i), want_scaled(i), 1e-12 * u_max) << i;
    EXPECT_DOUBLE_EQ(clamped.u(i), want_clamped(i)) << i;
  }
  const int beyond = static_cast<int>((u0.cwiseAbs().array() > u_max).count());
  EXPECT_EQ(scaled.saturated, beyond);
  EXPECT_EQ(clamped.saturated, beyond);
  EXPECT_LE(scaled.u.cwiseAbs().maxCoeff(), u_max);
  // Clamping turns the command's direction; scaling does not.
  EXPECT_GT((clamped.u.normalized() - u0.normalized()).norm(), 1e-3);
  EXPECT_LT((scaled.u.normalized() - u0.normalized()).norm(), 1e-12);
}

TEST(Controllers, SaturationScalesTheWholeCommandOrClampsEachMotor) {
  const Tda tda = r2_tda();
  expect_saturation_modes<Js>(tda, js_config());
  expect_saturation_modes<Ts>(tda, ts_config());
}

// SafetySettings::drive_limit: the command is scaled by the largest c <= 1
// that keeps every motor's drive voltage |c u_i - e_i| (e = back_emf *
// xdot) within the limit, recomputed here from the unlimited command. A
// motor back-driven so fast that no c >= 0 can meet the limit is left to
// the amplifier and does not zero the others' commands.
template <class C>
void expect_drive_limit(const Tda& tda, typename C::Config cfg) {
  Input in;
  in.tension << 150, 5, 150, 5;
  typename C::Reference r;
  r.mode = ControlMode::stiffness;
  r.q_d << 0.5, -1.0, 1.5;
  cfg.safety.u_max = 1e9;
  cfg.safety.back_emf = 1.0e4;  // [V*s/m], so that the velocities below are readings the controller accepts
  for (int backdriven = -1; backdriven < 4; ++backdriven) {
    in.actuator_velocity.setZero();
    Output free_run;
    cfg.safety.drive_limit = 0.0;  // off
    (void)C::create(tda, cfg)->update(in, r, free_run);
    const double limit = 0.25 * free_run.u.cwiseAbs().maxCoeff();
    if (backdriven >= 0) {
      // Against its command, three times the limit of back-EMF.
      const double sign = free_run.u(backdriven) > 0 ? 1.0 : -1.0;
      in.actuator_velocity(backdriven) = -sign * 3.0 * limit / cfg.safety.back_emf;
      (void)C::create(tda, cfg)->update(in, r, free_run);  // k_d xdot changes the law's command
    }
    const Eigen::Vector4d u0 = free_run.u.template cast<double>();
    const Eigen::Vector4d e = cfg.safety.back_emf * in.actuator_velocity.template cast<double>();
    double c = 1.0;
    int limited = 0;
    for (int i = 0; i < 4; ++i) {
      if (std::abs(u0(i) - e(i)) <= limit || u0(i) * (u0(i) - e(i)) <= 0) continue;  // within, or braking
      ++limited;
      const double room = (limit + (u0(i) > 0 ? e(i) : -e(i))) / std::abs(u0(i));
      if (room > 0) c = std::min(c, room);
    }
    ASSERT_LT(c, 1.0) << "backdriven " << backdriven << " u0 " << u0.transpose() << " e " << e.transpose() << " limit "
                      << limit;
    Output out;
    cfg.safety.drive_limit = limit;
    (void)C::create(tda, cfg)->update(in, r, out);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(out.u(i), c * u0(i), 1e-12 * limit) << "backdriven " << backdriven;
    EXPECT_EQ(out.saturated, limited) << "backdriven " << backdriven;
    if (backdriven >= 0) {
      EXPECT_GT(out.u.cwiseAbs().maxCoeff(), 0.1 * limit) << "backdriven " << backdriven;
    }
  }
}

TEST(Controllers, DriveLimitScalesTheCommandAndLeavesABackDrivenMotorToTheAmplifier) {
  const Tda tda = r2_tda();
  expect_drive_limit<Js>(tda, js_config());
  expect_drive_limit<Ts>(tda, ts_config());
}

TEST(Controllers, TorqueModeUsesTheReferenceTorque) {
  const Tda tda = r2_tda();
  auto js = *Js::create(tda, js_config());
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
  auto js = *Js::create(tda, js_config());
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
  const Tda tda = *Tda::create(map, {8.9, 178.0}, {Algorithm::paper, 1});
  const JsConfig gj = js_config();
  const TsConfig gt = ts_config();
  auto js = *Js::create(tda, gj);
  auto ts = *Ts::create(tda, gt);
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  Input in;
  in.tension << 40, 60, 80, 100;
  in.actuator_velocity << 0.01, -0.02, 0.03, -0.04;
  Reference r;
  r.mode = ControlMode::torque;
  r.tau_d << 1.0, 1.0, 1.0;  // far beyond 178 N: line 2's iterate is outside the box
  const auto [raw_status, raw] = tendon_test::solve(tda, r.tau_d);
  ASSERT_EQ(raw_status, SolveStatus::capped);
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
  const Eigen::Vector4d u21 = -gt.gains.kp * (Eigen::Vector4d(in.tension) - clamped) - gt.gains.kd * xdot;
  EXPECT_LT((b.u - u21).cwiseAbs().maxCoeff(), 1e-9);
  Eigen::VectorXd e = ref30.P * (Eigen::VectorXd(in.tension) - Eigen::VectorXd(clamped));
  e.head(3) = e.head(3).cwiseProduct(Eigen::VectorXd(gj.gains.kp));
  e(3) *= gj.gains.kp_internal;
  const Eigen::VectorXd u30 = -ref30.P.transpose() * e - gj.gains.kd * Eigen::VectorXd(xdot);
  EXPECT_LT((a.u - u30).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Controllers, BadGainsAreRefused) {
  const Tda tda = r2_tda();
  ControllerConfigStatus st = ControllerConfigStatus::ok;
  JsConfig g = js_config();
  g.gains.kd = -1;
  EXPECT_FALSE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::negative_gain);
  TsConfig gt = ts_config();
  gt.gains.kp = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(Ts::create(tda, gt, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::not_finite);
  g = js_config();
  g.safety.u_max = 0;
  EXPECT_FALSE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::bad_voltage_limit);
  g = js_config();
  g.dt = 0;
  EXPECT_FALSE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::bad_period);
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
  JsConfig g = js_config();
  g.safety.fault_decay_time = 0.01;
  auto js = *Js::create(tda, g);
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
  JsConfig g = js_config();
  g.safety.lock_gain = 3e4;  // [V/m]
  auto js = *Js::create(tda, g);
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
    const Eigen::Vector4d want =
        (u_good - g.safety.lock_gain * dx - g.gains.kd * v).cwiseMax(-g.safety.u_max).cwiseMin(g.safety.u_max);
    ASSERT_LT((out.u - want).norm(), 1e-9) << "tick " << k;
  }
  // A bad velocity reading as well: no position to hold, the command decays.
  Input worse = bad;
  worse.actuator_velocity(1) = std::numeric_limits<double>::infinity();
  const Eigen::Vector4d before = out.u;
  EXPECT_EQ(js.update(worse, r, out), ControlStatus::sensor_fault);
  EXPECT_LT((out.u - std::exp(-g.dt / g.safety.fault_decay_time) * before).norm(), 1e-12);
  // Sane again: the law resumes as if nothing happened; a new lock starts afresh.
  EXPECT_EQ(js.update(good, r, out), ControlStatus::ok);
  EXPECT_LT((out.u - u_good).norm(), 1e-12);
  bad.actuator_velocity.setZero();
  EXPECT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
  EXPECT_LT((out.u - u_good).norm(), 1e-12);
}

// A late loop passes the measured interval: the integrator advances by
// k_i h (q_d - q), the fault hold decays by exp(-h / T), the lock
// integrates h xdot. No interval (0), or a bad one, is the configured dt.
TEST(Controllers, MeasuredIntervalDrivesTheIntegratorTheHoldAndTheLock) {
  const Tda tda = r2_tda();
  JsConfig g = js_config();
  g.stiffness.ki = 2.0;
  g.stiffness.integrator_limit = 10.0;
  g.safety.fault_decay_time = 0.01;
  const Reference r = sane_reference();
  Output out;
  // Integrator: one tick 3 ms late equals three on time.
  {
    auto late = *Js::create(tda, g);
    auto on_time = *Js::create(tda, g);
    Input in = sane_input();
    in.interval = 0.003;
    (void)late.update(in, r, out);
    in.interval = 0.0;
    (void)late.update(in, r, out);
    const Eigen::Vector3d late_tau = out.tau_d;
    for (int k = 0; k < 4; ++k) (void)on_time.update(in, r, out);
    EXPECT_LT((late_tau - out.tau_d).norm(), 1e-12);
    // The integral after 3 ms: k_i 0.003 (q_d - 0), on top of K q_d.
    const Eigen::Vector3d want = Eigen::Vector3d(0.3, 0.2, 0.2).cwiseProduct(r.q_d) + 2.0 * 0.003 * r.q_d;
    EXPECT_LT((late_tau - want).norm(), 1e-12);
  }
  // Fault hold: two lost load cells, 5 ms between ticks.
  {
    auto js = *Js::create(tda, g);
    (void)js.update(sane_input(), r, out);
    const Eigen::Vector4d u0 = out.u;
    Input bad = sane_input();
    bad.tension(1) = std::numeric_limits<double>::quiet_NaN();
    bad.tension(2) = std::numeric_limits<double>::quiet_NaN();
    bad.interval = 0.005;
    ASSERT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
    EXPECT_LT((out.u - std::exp(-0.5) * u0).norm(), 1e-12);
    for (double interval : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
      const Eigen::Vector4d before = out.u;
      bad.interval = interval;
      ASSERT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
      EXPECT_LT((out.u - std::exp(-0.1) * before).norm(), 1e-12) << "interval " << interval;
    }
  }
  // A gap beyond 1000 periods, +inf included, counts as 1000 (1 s): the
  // integrator advances by k_i 1 s (q_d - q), no more.
  for (double gap : {1e300, std::numeric_limits<double>::infinity()}) {
    auto js = *Js::create(tda, g);
    Input in = sane_input();
    in.interval = gap;
    (void)js.update(in, r, out);
    in.interval = 0.0;
    (void)js.update(in, r, out);
    const Eigen::Vector3d want = Eigen::Vector3d(0.3, 0.2, 0.2).cwiseProduct(r.q_d) + 2.0 * 1.0 * r.q_d;
    EXPECT_LT((Eigen::Vector3d(out.tau_d) - want).norm(), 1e-12) << "gap " << gap;
  }
  // Actuator lock: dx grows by h xdot.
  {
    JsConfig lg = g;
    lg.safety.lock_gain = 3e4;
    auto js = *Js::create(tda, lg);
    (void)js.update(sane_input(), r, out);
    const Eigen::Vector4d u0 = out.u;
    Input bad = sane_input();
    bad.tension(0) = std::numeric_limits<double>::quiet_NaN();
    bad.tension(3) = std::numeric_limits<double>::quiet_NaN();
    const Eigen::Vector4d v(1e-4, -2e-4, 3e-4, 0.0);
    bad.actuator_velocity = v;
    bad.interval = 0.004;
    ASSERT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
    const Eigen::Vector4d want = u0 - 3e4 * 0.004 * v - lg.gains.kd * v;
    EXPECT_LT((out.u - want).norm(), 1e-9);
  }
}

TEST(Controllers, SlackGuardAddsPullOnlyBelowFmin) {
  const Tda tda = r2_tda();
  JsConfig gj = js_config();
  TsConfig gt = ts_config();
  auto plain_js = *Js::create(tda, gj);
  auto plain_ts = *Ts::create(tda, gt);
  gj.safety.slack_guard_gain = 2.0;  // [V/N]
  gt.safety.slack_guard_gain = 2.0;
  auto guarded_js = *Js::create(tda, gj);
  auto guarded_ts = *Ts::create(tda, gt);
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
  JsConfig g = js_config();
  auto plain = *Js::create(tda, g);
  g.stiffness.ki = 5.0;
  g.stiffness.integrator_limit = 0.02;
  auto integ = *Js::create(tda, g);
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
  auto js = *Js::create(tda, with_floor(js_config(), 3.1e-3, 6.3e-3, 0.6));
  auto ts = *Ts::create(tda, with_floor(ts_config(), 3.1e-3, 6.3e-3, 0.6));
  const auto tdaf = *tendon::TensionDistribution<3, float>::create(*tendon::presets::r2_index<float>(), {8.9f, 178.f});
  tendon::JointSpaceController3f::Config gf;
  gf.gains.kp.setConstant(30.f);
  gf.gains.kp_internal = 0.05f;
  gf.gains.kd = 20.f;
  gf.stiffness.k << 0.3f, 0.2f, 0.2f;
  gf.safety.u_max = 24.f;
  gf.floor.motor_dc_gain = 3.1e-3f;
  gf.floor.stall_voltage = 6.3e-3f;
  auto jf = *tendon::JointSpaceController3f::create(tdaf, gf);
  Input in;
  in.tension << 20, 30, 25, 25;
  in.actuator_velocity << 0.01, -0.02, 0.01, 0.0;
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

// ---------------------------------------------------------------- per-joint torque gains

// (30) with K_p = diag(a, b, c, k_pi): -P^T K_p (P f - tau_bar_d) - k_d xdot,
// evaluated with plain dynamic-size Eigen from the raw radii.
Eigen::VectorXd equation_30(const Reference30& ref30, const Eigen::Vector3d& kp, double kp_internal, double kd,
                            const Input& in, const Output& out, const Eigen::Vector3d& tau_d) {
  Eigen::VectorXd tau_bar_d(4);
  tau_bar_d << out.tda.alpha * tau_d, out.tda.t;
  Eigen::VectorXd kp_diag(4);
  kp_diag << kp(0), kp(1), kp(2), kp_internal;
  return -ref30.P.transpose() * kp_diag.asDiagonal() * (ref30.P * Eigen::VectorXd(in.tension) - tau_bar_d) -
         kd * Eigen::VectorXd(in.actuator_velocity);
}

TEST(JointSpaceLaw, PerJointTorqueGainsMatchEquation30) {
  const Tda tda = r2_tda();
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  auto rng = tendon_test::make_rng(7003);
  std::uniform_real_distribution<double> ug(1.0, 100.0), upi(0.01, 1.0), uf(5.0, 150.0), uv(-0.05, 0.05), uq(-1.0, 1.0),
      ut(-0.3, 0.3);
  for (int c = 0; c < tendon_test::random_cases(); ++c) {
    JsConfig g = js_config();
    g.gains.kp = Eigen::Vector3d(ug(rng), ug(rng), ug(rng));
    g.gains.kp_internal = upi(rng);
    auto ctl = *Js::create(tda, g);
    Input in;
    for (int i = 0; i < 4; ++i) in.tension(i) = uf(rng), in.actuator_velocity(i) = uv(rng);
    for (int i = 0; i < 3; ++i) in.joint_angle(i) = uq(rng);
    Reference r;
    r.mode = c % 2 == 0 ? ControlMode::stiffness : ControlMode::torque;
    for (int i = 0; i < 3; ++i) r.q_d(i) = uq(rng), r.tau_d(i) = ut(rng);
    Output out;
    (void)ctl.update(in, r, out);
    const Eigen::Vector3d tau_d =
        r.mode == ControlMode::torque ? r.tau_d : Eigen::Vector3d(-g.stiffness.k.cwiseProduct(in.joint_angle - r.q_d));
    ASSERT_LT((out.tau_d - tau_d).norm(), 1e-15) << "case " << c;
    const Eigen::VectorXd u = equation_30(ref30, g.gains.kp, g.gains.kp_internal, g.gains.kd, in, out, tau_d);
    ASSERT_LT((out.u - u).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + u.cwiseAbs().maxCoeff()))
        << "case " << c << ", k_p = " << g.gains.kp.transpose();
  }
}

TEST(JointSpaceLaw, EachTorqueGainActsOnItsOwnJoint) {
  // Raising k_pj alone adds -P^T diag(0.., dk_j, ..0) (P f - tau_bar_d):
  // the torque error of joint j, and only it, is fed back harder.
  const Tda tda = r2_tda();
  const Reference30 ref30(tendon::presets::r2_index_radii<double>());
  Input in;
  in.tension << 40, 60, 80, 100;
  in.actuator_velocity << 0.01, -0.02, 0.03, -0.04;
  in.joint_angle << 0.1, 0.4, 0.7;
  Reference r;
  r.q_d << 0.0, 0.5, 0.5;
  const JsConfig base = js_config();
  Output a;
  (void)Js::create(tda, base)->update(in, r, a);
  Eigen::VectorXd e(4);
  e << a.tda.alpha * a.tau_d, a.tda.t;
  e = ref30.P * Eigen::VectorXd(in.tension) - e;
  for (int j = 0; j < 3; ++j) {
    JsConfig g = base;
    g.gains.kp(j) *= 3.0;
    Output b;
    (void)Js::create(tda, g)->update(in, r, b);
    EXPECT_EQ(b.tau_d, a.tau_d);
    EXPECT_EQ(b.tda.alpha, a.tda.alpha);
    const Eigen::VectorXd du = -ref30.P.row(j).transpose() * (2.0 * base.gains.kp(j) * e(j));
    EXPECT_LT((Eigen::VectorXd(b.u - a.u) - du).cwiseAbs().maxCoeff(), 1e-9) << "joint " << j;
  }
}

TEST(JointSpaceLaw, EqualTorqueGainsReproduceTheScalarLawBitForBit) {
  // kp.setConstant(k) is the scalar law (30) with K_p = diag(k I, k_pi),
  // computed exactly as it was before gains per joint: e = P f - tau_bar_d,
  // its joint block times k, its last element times k_pi, u = -P^T e - k_d xdot.
  const Tda tda = r2_tda();
  const auto& map = tda.map();
  auto rng = tendon_test::make_rng(7004);
  std::uniform_real_distribution<double> uk(1.0, 100.0), uf(5.0, 150.0), uv(-0.05, 0.05), uq(-1.0, 1.0);
  for (int c = 0; c < tendon_test::random_cases(); ++c) {
    const double k = uk(rng);
    JsConfig g = js_config();
    g.gains.kp.setConstant(k);
    auto ctl = *Js::create(tda, g);
    Input in;
    for (int i = 0; i < 4; ++i) in.tension(i) = uf(rng), in.actuator_velocity(i) = uv(rng);
    for (int i = 0; i < 3; ++i) in.joint_angle(i) = uq(rng);
    Reference r;
    for (int i = 0; i < 3; ++i) r.q_d(i) = uq(rng);
    Output out;
    const ControlStatus st = ctl.update(in, r, out);
    ASSERT_TRUE(st == ControlStatus::ok || st == ControlStatus::scaled) << tendon::to_string(st);
    Eigen::Vector4d e = map.augmented_torques(in.tension);
    e.head<3>() -= out.tda.alpha * out.tau_d;
    e(3) -= out.tda.t;
    e.head<3>() *= k;
    e(3) *= g.gains.kp_internal;
    const Eigen::Vector4d u = -(map.P().transpose() * e) - g.gains.kd * in.actuator_velocity;
    ASSERT_EQ(out.u, u) << "case " << c << ", k_p = " << k;
  }
}

// ---------------------------------------------------------------- loop gains that would turn a loop off

TEST(ControllerConfig, ZeroOrNegativeTorqueGainIsRefusedInEitherLaw) {
  const Tda tda = r2_tda();
  ControllerConfigStatus st = ControllerConfigStatus::ok;
  for (double kp : {0.0, -0.0, -1e-300, -30.0, -std::numeric_limits<double>::infinity()}) {
    const ControllerConfigStatus want =
        std::isfinite(kp) ? ControllerConfigStatus::kp_not_positive : ControllerConfigStatus::not_finite;
    // Joint space: all joints, and each joint alone.
    JsConfig g = js_config();
    g.gains.kp.setConstant(kp);
    EXPECT_FALSE(Js::create(tda, g, st).has_value()) << kp;
    EXPECT_EQ(st, want) << kp;
    for (int j = 0; j < 3; ++j) {
      g = js_config();
      g.gains.kp(j) = kp;
      EXPECT_FALSE(Js::create(tda, g, st).has_value()) << kp << " on joint " << j;
      EXPECT_EQ(st, want) << kp << " on joint " << j;
    }
    // Tendon space.
    TsConfig t = ts_config();
    t.gains.kp = kp;
    EXPECT_FALSE(Ts::create(tda, t, st).has_value()) << kp;
    EXPECT_EQ(st, want) << kp;
  }
  // The smallest positive gain is a gain.
  JsConfig g = js_config();
  g.gains.kp(1) = std::numeric_limits<double>::denorm_min();
  EXPECT_TRUE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::ok);
  TsConfig t = ts_config();
  t.gains.kp = std::numeric_limits<double>::denorm_min();
  EXPECT_TRUE(Ts::create(tda, t, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::ok);
}

TEST(ControllerConfig, ZeroOrNegativeInternalTensionGainIsRefusedInJointSpace) {
  const Tda tda = r2_tda();
  ControllerConfigStatus st = ControllerConfigStatus::ok;
  for (double kpi : {0.0, -0.0, -1e-300, -0.05}) {
    JsConfig g = js_config();
    g.gains.kp_internal = kpi;
    EXPECT_FALSE(Js::create(tda, g, st).has_value()) << kpi;
    EXPECT_EQ(st, ControllerConfigStatus::kp_internal_not_positive) << kpi;
    EXPECT_EQ(Js::check(g), ControllerConfigStatus::kp_internal_not_positive) << kpi;
  }
  // A bad torque gain is named first.
  JsConfig g = js_config();
  g.gains.kp(0) = 0.0;
  g.gains.kp_internal = 0.0;
  EXPECT_EQ(Js::check(g), ControllerConfigStatus::kp_not_positive);
}

TEST(ControllerConfig, DefaultsAloneAreRefusedNoDefaultTurnsALoopOff) {
  const Tda tda = r2_tda();
  ControllerConfigStatus st = ControllerConfigStatus::ok;
  // Nothing but defaults: every loop gain is zero.
  EXPECT_FALSE(Js::create(tda, JsConfig{}, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::kp_not_positive);
  EXPECT_FALSE(Ts::create(tda, TsConfig{}, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::kp_not_positive);
  // Torque gains alone: k_pi is still the default zero.
  JsConfig g;
  g.gains.kp.setConstant(30.0);
  EXPECT_FALSE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::kp_internal_not_positive);
  // The law's gains alone: the rated voltage is still the default zero,
  // which would clamp every command to 0 V.
  g.gains.kp_internal = 0.05;
  EXPECT_FALSE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::bad_voltage_limit);
  TsConfig t;
  t.gains.kp = 30.0;
  EXPECT_FALSE(Ts::create(tda, t, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::bad_voltage_limit);
  // With a rated voltage both are accepted: the remaining defaults (k_d,
  // K, k_i, the lock and the slack guard at zero) are optional parts, off.
  g.safety.u_max = 24.0;
  t.safety.u_max = 24.0;
  EXPECT_TRUE(Js::create(tda, g, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::ok);
  EXPECT_TRUE(Ts::create(tda, t, st).has_value());
  EXPECT_EQ(st, ControllerConfigStatus::ok);
  EXPECT_EQ(Js::create(tda, g)->config().gains.kd, 0.0);
  EXPECT_EQ(Js::create(tda, g)->config().dt, 0.001);
}

// ---------------------------------------------------------------- the status of a tick

// The status is reported in one place, update()'s return value (and the
// TDA's, solve()'s); the outputs hold data only.
template <class T, class = void>
struct HasStatusMember : std::false_type {};
template <class T>
struct HasStatusMember<T, std::void_t<decltype(std::declval<T&>().status)>> : std::true_type {};
static_assert(!HasStatusMember<Output>::value, "the status is update()'s return value only");
static_assert(!HasStatusMember<tendon::ControllerOutput<3, float>>::value,
              "the status is update()'s return value only");
static_assert(!HasStatusMember<tendon::TdaResult<3, double>>::value, "the status is solve()'s return value only");

// What a tick's status must be given the TDA's own status for its tau_d.
ControlStatus expected_status(SolveStatus s) {
  switch (s) {
    case SolveStatus::ok: return ControlStatus::ok;
    case SolveStatus::scaled: return ControlStatus::scaled;
    case SolveStatus::capped: return ControlStatus::capped;
    case SolveStatus::invalid_input: break;
  }
  return ControlStatus::reference_fault;
}

template <class C>
void status_agrees_with_the_tda_and_the_outputs(typename C::Config config, std::uint64_t salt) {
  auto rng = tendon_test::make_rng(salt);
  std::uniform_real_distribution<double> u01(0.0, 1.0), uf(5.0, 150.0), uv(-0.05, 0.05), uq(-1.0, 1.0);
  int seen[3] = {0, 0, 0};
  for (Algorithm alg : {Algorithm::exact, Algorithm::paper, Algorithm::simplex}) {
    for (int cap : {1, 2, 3}) {
      if (alg != Algorithm::paper && cap != 3) continue;
      const Tda tda = *Tda::create(*tendon::presets::r2_index<double>(), {8.9, 178.0}, {alg, cap});
      C ctl = *C::create(tda, config);
      for (int c = 0; c < tendon_test::random_cases() / 4; ++c) {
        Input in;
        for (int i = 0; i < 4; ++i) in.tension(i) = uf(rng), in.actuator_velocity(i) = uv(rng);
        for (int i = 0; i < 3; ++i) in.joint_angle(i) = uq(rng);
        Reference r;
        r.mode = c % 2 == 0 ? ControlMode::stiffness : ControlMode::torque;
        // Torques from well inside the finger's reach to ten times beyond it.
        for (int i = 0; i < 3; ++i)
          r.q_d(i) = uq(rng), r.tau_d(i) = (u01(rng) - 0.5) * std::pow(10.0, 2.0 * u01(rng) - 1.0);
        Output out;
        const ControlStatus st = ctl.update(in, r, out);
        const std::string what = std::string(tendon::to_string(alg)) + " cap " + std::to_string(cap) + " case " +
                                 std::to_string(c) + ": " + tendon::to_string(st);
        // The TDA, asked on its own for this tick's tau_d, says the same and
        // gives the same solution.
        const auto [solve_status, solved] = tendon_test::solve(tda, out.tau_d);
        EXPECT_EQ(st, expected_status(solve_status)) << what;
        EXPECT_EQ(out.tda.f, solved.f) << what;
        EXPECT_EQ(out.tda.alpha, solved.alpha) << what;
        EXPECT_EQ(out.tda.t, solved.t) << what;
        EXPECT_EQ(out.tda.iterations, solved.iterations) << what;
        // ...and what the outputs imply: scaled exactly when alpha < 1, ok
        // exactly when the torque is met in full; f_d in the limits.
        if (st != ControlStatus::capped) {
          EXPECT_EQ(st == ControlStatus::scaled, out.tda.alpha < 1.0) << what;
        }
        EXPECT_EQ(st == ControlStatus::ok, out.tda.alpha == 1.0 && st != ControlStatus::capped) << what;
        if (st == ControlStatus::capped) {
          EXPECT_EQ(alg, Algorithm::paper) << what;
        }
        EXPECT_GE(out.f_d.minCoeff(), 8.9) << what;
        EXPECT_LE(out.f_d.maxCoeff(), 178.0) << what;
        if (st == ControlStatus::ok || st == ControlStatus::scaled || st == ControlStatus::capped)
          ++seen[static_cast<int>(st)];
        if (::testing::Test::HasFailure()) return;
      }
    }
  }
  // The draw reaches each of them.
  for (int k = 0; k < 3; ++k) EXPECT_GT(seen[k], 0) << tendon::to_string(static_cast<ControlStatus>(k));
}

TEST(ControllerStatus, AgreesWithTheTdaAndTheOutputsInJointSpace) {
  status_agrees_with_the_tda_and_the_outputs<Js>(js_config(), 7005);
}

TEST(ControllerStatus, AgreesWithTheTdaAndTheOutputsInTendonSpace) {
  status_agrees_with_the_tda_and_the_outputs<Ts>(ts_config(), 7006);
}

// ---------------------------------------------------------------- tension floor

// The floor's margin, found without the controller: the predicted error
// e = (G(0)^-1 + k_d) M (xdot - w (w . xdot)) + r M f, with M the inverse of
// the law's tension feedback (inverted here as a dense matrix), and the
// least m >= 0 with f + m w - e >= f_min by bisection.
struct FloorReference {
  Eigen::MatrixXd M;
  Eigen::VectorXd w;
  double margin(const Eigen::VectorXd& f, const Eigen::VectorXd& xdot, double g0, double kd, double r,
                double f_min) const {
    const Eigen::VectorXd moving = xdot - w * w.dot(xdot);
    const Eigen::VectorXd e = (1.0 / g0 + kd) * M * moving + r * M * f;
    auto holds = [&](double m) { return ((f + m * w - e).array() >= f_min - 1e-12).all(); };
    if (holds(0.0)) return 0.0;
    double lo = 0.0, hi = 1.0;
    while (!holds(hi)) hi *= 2.0;
    for (int k = 0; k < 200; ++k) {
      const double mid = 0.5 * (lo + hi);
      (holds(mid) ? hi : lo) = mid;
    }
    return hi;
  }
};

// Every law: with the floor on, f_d = the TDA's f + margin w, the margin the
// least that keeps every predicted tension at or above the planning floor
// (f_min + offset), the joint torques unchanged.
template <class C>
void expect_floor(const typename C::Config& base, const Eigen::MatrixXd& feedback, std::uint64_t salt) {
  const double g0 = 3.1e-3, r = 6.3e-3, offset = 0.6;
  const Tda tda = r2_tda();
  const auto cfg = with_floor(base, g0, r, offset);
  auto with = *C::create(tda, cfg);
  auto without = *C::create(tda, base);
  EXPECT_DOUBLE_EQ(with.tda().limits().f_min, 8.9 + offset);
  EXPECT_DOUBLE_EQ(without.tda().limits().f_min, 8.9);
  FloorReference ref;
  ref.M = feedback.inverse();
  ref.w = Eigen::VectorXd(tda.map().w());
  std::mt19937_64 rng(salt);
  std::uniform_real_distribution<double> angle(-0.5, 1.5), speed(-0.05, 0.05), tension(5.0, 60.0);
  int raised = 0;
  for (int k = 0; k < 500; ++k) {
    Input in;
    for (int i = 0; i < 4; ++i) in.tension(i) = tension(rng);
    for (int i = 0; i < 4; ++i) in.actuator_velocity(i) = speed(rng);
    Reference rr;
    for (int j = 0; j < 3; ++j) rr.q_d(j) = angle(rng);
    Output out;
    (void)with.update(in, rr, out);
    const Eigen::VectorXd f = out.tda.f;  // the planning TDA's, before the margin
    const double expected =
        ref.margin(f, Eigen::VectorXd(in.actuator_velocity), g0, cfg.gains.kd, r, with.tda().limits().f_min);
    const double room = ((178.0 - f.array()) / ref.w.array()).minCoeff();
    ASSERT_NEAR(out.margin, std::min(expected, room), 1e-9 * (1.0 + expected)) << "k = " << k;
    ASSERT_LE((Eigen::VectorXd(out.f_d) - (f + out.margin * ref.w)).cwiseAbs().maxCoeff(), 1e-9) << "k = " << k;
    ASSERT_LE(out.f_d.maxCoeff(), 178.0);
    ASSERT_LE((tda.map().R() * (out.f_d - out.tda.f)).cwiseAbs().maxCoeff(), 1e-9) << "joint torques changed";
    raised += out.margin > 0 ? 1 : 0;
  }
  EXPECT_GT(raised, 100);  // the draws exercise the margin
  // A finger at rest: the margin is the load term's alone, and the lowest
  // predicted tension sits exactly on the planning floor.
  Input rest;
  rest.tension << 12, 12, 12, 12;
  Output out;
  (void)with.update(rest, Reference{}, out);
  const Eigen::VectorXd predicted = Eigen::VectorXd(out.f_d) - r * ref.M * Eigen::VectorXd(out.tda.f);
  EXPECT_GT(out.margin, 0.0);
  EXPECT_NEAR(predicted.minCoeff(), 8.9 + offset, 1e-9);
}

TEST(TensionFloor, RaisesAlongWJustEnoughForThePredictedErrorInJointSpace) {
  const JsConfig c = js_config();
  const Tda tda = r2_tda();
  const auto& map = tda.map();
  Eigen::Vector4d kp;
  kp << c.gains.kp, c.gains.kp_internal;
  const Eigen::MatrixXd P = map.P();
  expect_floor<Js>(c, P.transpose() * kp.asDiagonal() * P, 11);
}

TEST(TensionFloor, RaisesAlongWJustEnoughForThePredictedErrorInTendonSpace) {
  const TsConfig c = ts_config();
  expect_floor<Ts>(c, c.gains.kp * Eigen::MatrixXd::Identity(4, 4), 12);
}

// Near f_max the margin yields: f_d never leaves the limits.
TEST(TensionFloor, YieldsAtFmax) {
  const Tda tda = r2_tda(8.9, 40.0);
  auto c = *Js::create(tda, with_floor(js_config(), 3.1e-3, 6.3e-3, 0.0));
  Input in;
  in.tension << 20, 30, 25, 25;
  in.actuator_velocity << 0.05, -0.05, 0.05, -0.05;
  Reference r;
  r.q_d << 0.0, 3.0, 3.0;  // far: the TDA scales, its tensions span [f_min, f_max]
  Output out;
  EXPECT_EQ(c.update(in, r, out), ControlStatus::scaled);
  EXPECT_NEAR(out.margin, 0.0, 1e-12);  // no room along w, to rounding
  EXPECT_LE(out.f_d.maxCoeff(), 40.0);
  EXPECT_GE(out.f_d.minCoeff(), 8.9);
}

// The floor is off by default and with G(0) = 0, offset or not; an offset
// that leaves limits the TDA refuses is refused; bad values are refused.
TEST(TensionFloor, OffByDefaultAndRefusesBadSettings) {
  const Tda tda = r2_tda(8.9, 20.0);
  auto off = *Js::create(tda, with_floor(js_config(), 0.0, 6.3e-3, 0.6));
  EXPECT_DOUBLE_EQ(off.tda().limits().f_min, 8.9);
  Input in;
  in.tension << 12, 12, 12, 12;
  in.actuator_velocity << 0.05, -0.05, 0.05, -0.05;
  Output out;
  (void)off.update(in, Reference{}, out);
  EXPECT_EQ(out.margin, 0.0);
  EXPECT_EQ(out.f_d, out.tda.f);
  // R2's w ratio is about 1.45: f_max = 20 N allows f_min up to about 13.8 N.
  ControllerConfigStatus s = ControllerConfigStatus::ok;
  EXPECT_FALSE(Js::create(tda, with_floor(js_config(), 3.1e-3, 0.0, 6.0), s).has_value());
  EXPECT_EQ(s, ControllerConfigStatus::floor_offset_refused);
  EXPECT_TRUE(Js::create(tda, with_floor(js_config(), 3.1e-3, 0.0, 1.0), s).has_value());
  EXPECT_EQ(s, ControllerConfigStatus::ok);
  EXPECT_EQ(Js::check(with_floor(js_config(), -1.0, 0.0, 0.0)), ControllerConfigStatus::negative_gain);
  EXPECT_EQ(Js::check(with_floor(js_config(), 1.0, -1.0, 0.0)), ControllerConfigStatus::negative_gain);
  EXPECT_EQ(Js::check(with_floor(js_config(), 1.0, 0.0, -0.1)), ControllerConfigStatus::negative_gain);
  EXPECT_EQ(Js::check(with_floor(js_config(), std::nan(""), 0.0, 0.0)), ControllerConfigStatus::not_finite);
  EXPECT_STREQ(tendon::to_string(ControllerConfigStatus::floor_offset_refused), "floor_offset_refused");
}

TEST(ControlStatus, EveryValueHasAName) {
  for (auto s : {ControlStatus::ok, ControlStatus::scaled, ControlStatus::capped, ControlStatus::sensor_fault,
                 ControlStatus::reference_fault})
    EXPECT_STRNE(tendon::to_string(s), "unknown");
}

}  // namespace

// With a response pole the integrator acts on q_m - q, q_m the first-order
// response to q_d at that pole started at the measured pose: held at q = 0
// under a constant q_d, the integral after t is k_i (t - (1 - e^{-p t}) / p) q_d
// (its continuous form, to the backward Euler step's O(p dt)); a joint
// without a pole integrates q_d - q, k_i t q_d. A fault restarts q_m from
// the pose; reset() clears it.
TEST(Controllers, ResponsePoleIntegratorFollowsTheDesignedResponse) {
  const Tda tda = r2_tda();
  JsConfig g = js_config();
  g.stiffness.ki = 0.2;
  g.stiffness.integrator_limit = 100.0;
  g.stiffness.response_pole << 5.0, 2.0, 0.0;
  auto js = *Js::create(tda, g);
  const Input in = sane_input();  // q = 0
  Reference r = sane_reference();
  r.q_d(0) = 0.3;
  Output out;
  constexpr int kTicks = 1500;
  TENDON_EXPECT_NO_ALLOCATION({
    for (int k = 0; k < kTicks; ++k) ASSERT_EQ(js.update(in, r, out), ControlStatus::ok);
  });
  // tau_d of the last tick holds the integral of the kTicks - 1 before it.
  const double t = (kTicks - 1) * g.dt;
  const Eigen::Vector3d integral = Eigen::Vector3d(out.tau_d) - g.stiffness.k.cwiseProduct(r.q_d);
  for (int j = 0; j < 3; ++j) {
    const double p = g.stiffness.response_pole(j);
    const double want =
        p > 0 ? g.stiffness.ki * (t - (1.0 - std::exp(-p * t)) / p) * r.q_d(j) : g.stiffness.ki * t * r.q_d(j);
    EXPECT_NEAR(integral(j), want, 0.01 * std::abs(want)) << "joint " << j;
  }
  // A sensor fault freezes the integral and restarts q_m at the pose: the
  // first ticks after it integrate almost nothing on the joints with a pole.
  Input bad = in;
  bad.tension(2) = std::numeric_limits<double>::quiet_NaN();
  bad.tension(3) = std::numeric_limits<double>::quiet_NaN();
  ASSERT_EQ(js.update(bad, r, out), ControlStatus::sensor_fault);
  (void)js.update(in, r, out);
  const Eigen::Vector3d before = Eigen::Vector3d(out.tau_d);
  (void)js.update(in, r, out);
  (void)js.update(in, r, out);
  const Eigen::Vector3d grew = Eigen::Vector3d(out.tau_d) - before;
  // Joint 1 (p = 2): q_m moved by about 2 p dt q_d from 0; joint 2 (no pole) by k_i 2 dt q_d.
  EXPECT_LT(std::abs(grew(1)), g.stiffness.ki * 2 * g.dt * 0.01 * r.q_d(1));
  EXPECT_NEAR(grew(2), g.stiffness.ki * 2 * g.dt * r.q_d(2), 1e-12);
  js.reset();
  (void)js.update(in, r, out);
  EXPECT_LT((Eigen::Vector3d(out.tau_d) - g.stiffness.k.cwiseProduct(r.q_d)).norm(), 1e-15);
}
