// The stiffness law's designed integrator (tendon::design_gains,
// experiments' with_integrator) on the simulated R2 finger. Held at rest
// with load cells off by their tolerances, the law (22) leaves each joint
// at the offset q_ss = -d_j / K_j its torque error d_j gives; with the
// integrator that offset decays as (34) with (22) and the integral
// predict: q(t) / q_ss = p_j h(t), h the impulse response of
// 1 / (s^2 + p_j s + p_j k_i / K_j), computed here on its own. On a step
// with the exact model the integrator leaves the designed response (35) alone.
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>

#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/latency.hpp>

namespace {

namespace tx = tendon::experiments;
using Controller = tendon::JointSpaceController<3, double>;

// q(t) / q_ss for the loop s^2 + p s + p z, from rest: p h(t).
double predicted_fraction(double p, double z, double t) {
  const double disc = p * p - 4.0 * p * z;
  if (std::abs(disc) < 1e-9 * p * p) return p * t * std::exp(-p * t / 2.0);
  if (disc > 0) {
    const double r1 = (p - std::sqrt(disc)) / 2.0, r2 = (p + std::sqrt(disc)) / 2.0;
    return p * (std::exp(-r1 * t) - std::exp(-r2 * t)) / (r2 - r1);
  }
  const double a = p / 2.0, w = std::sqrt(-disc) / 2.0;
  return p * std::exp(-a * t) * std::sin(w * t) / w;
}

// The joints' angles [rad], one row per tick, of the finger of `s` held at
// q_d from the controller's preload for `ticks` ticks; with `late`, every
// tick wakes late by the built-in latency histogram's draws and the
// watchdog at 50 ms, as in a campaign (the velocity readings of short
// intervals then saturate a command now and then).
Eigen::MatrixXd run(const tx::SetupT<3>& s, const Eigen::Vector3d& q_d, int ticks, bool late = false) {
  tendon::sim::Plant<3> plant(s.plant);
  auto c = Controller::create(s.tda, s.joint_config);
  EXPECT_TRUE(c.has_value());
  tx::preload(plant, s, *c);
  Controller::Input in;
  Controller::Reference ref;
  Controller::Output out;
  ref.q_d = q_d;
  const tx::LatencyHistogram& hist = tx::builtin_latency();
  tendon::sim::LateTicks<tendon::sim::Plant<3>, Controller> clock(1000.0, [&](std::int64_t deadline) {
    return hist.draw(tx::uniform_of(7, static_cast<std::uint64_t>(deadline)));
  });
  clock.set_watchdog(50000000);
  tendon::ControlStatus status = tendon::ControlStatus::ok;
  Eigen::MatrixXd q(ticks, 3);
  for (int k = 0; k < ticks; ++k) {
    if (late) {
      (void)clock.advance(plant, *c, in, ref, out, (k + 1) * clock.period_ns(), status);
    } else {
      (void)tendon::sim::tick(plant, *c, in, ref, out, 1e-3);
    }
    q.row(k) = plant.state().q.transpose();
  }
  return q;
}

// The finger held at q_d = 0 from rest for `seconds`, its load cells off by
// the file's tolerances (offsets and gains signed to add up on the
// proximal joint), ideal otherwise.
Eigen::MatrixXd hold(bool integrator, double seconds, bool late) {
  const tx::FingerSpec f = tx::builtin_finger();
  tx::SetupT<3> s = tx::make_setup<3>(f, f.f_min, f.f_max, tx::GainRule::fastest_pole, 4.0, true);
  if (integrator) tx::with_integrator(s);
  for (int i = 0; i < 4; ++i) {
    const double sign = s.map.R()(1, i) > 0 ? 1.0 : -1.0;
    s.plant.sensors.tension.bias(i) = sign * f.tolerances.load_cell_offset;
    s.plant.sensors.tension.gain(i) = 1.0 + sign * f.tolerances.load_cell_gain;
  }
  return run(s, Eigen::Vector3d::Zero(), static_cast<int>(seconds * 1000.0), late);
}

TEST(StiffnessIntegrator, RemovesTheOffsetOfLoadCellErrorsAtTheRateItStates) {
  const tx::FingerSpec f = tx::builtin_finger();
  const tx::SetupT<3> s = tx::make_setup<3>(f, f.f_min, f.f_max, tx::GainRule::fastest_pole, 4.0, true);
  ASSERT_GT(s.integrator.ki, 0.0);
  for (bool late : {false, true}) {
    SCOPED_TRACE(late ? "late ticks" : "on time");
    const Eigen::MatrixXd without = hold(false, 6.0, late), with = hold(true, 6.0, late);
    const Eigen::RowVector3d q_ss = without.bottomRows(500).colwise().mean();
    // The proximal joint's offset: what the integrator is for.
    ASSERT_GT(std::abs(q_ss(1)), 0.5 * M_PI / 180.0) << "the load-cell errors should leave an offset";
    for (int j = 0; j < 3; ++j) {
      if (std::abs(q_ss(j)) < 0.1 * M_PI / 180.0) continue;
      const double p = s.integrator.response_pole(j), z = s.integrator.ki / s.integrator.k(j);
      // From 1 s on (the plant's own transient over), within 15% of the offset.
      for (double t : {1.0, 2.0, 3.0, 4.0, 5.0}) {
        const double got = with(static_cast<int>(t * 1000.0) - 1, j) / q_ss(j);
        EXPECT_NEAR(got, predicted_fraction(p, z, t), 0.15) << "joint " << j << " at " << t << " s";
      }
      // And at the end (6 s) within 5% of the offset of what is predicted to remain.
      EXPECT_LT(std::abs(with(with.rows() - 1, j) / q_ss(j)), std::abs(predicted_fraction(p, z, 6.0)) + 0.05)
          << "joint " << j;
    }
    // The proximal and medial joints (the least p_j K_j: a double pole at
    // p_j / 2 = 1.33 rad/s) keep under 2% of their offset.
    for (int j = 1; j < 3; ++j) {
      if (std::abs(q_ss(j)) < 0.1 * M_PI / 180.0) continue;
      EXPECT_LT(std::abs(with(with.rows() - 1, j)), 0.02 * std::abs(q_ss(j))) << "joint " << j;
    }
  }
}

// The R2 step of section 8.2 (ideal sensors, the exact model): with the
// integrator the response stays the one without it, within 1% of the step,
// and overshoots it by under 0.75% of the largest step (the plant lags the
// first-order response a little as the move starts, and the integrator
// sees that); integrating q_d - q instead (the same k_i and limit)
// departs by several times as much.
TEST(StiffnessIntegrator, LeavesTheDesignedStepResponseAlone) {
  const tx::FingerSpec f = tx::builtin_finger();
  auto variant = [&](int v) {  // 0: no integrator, 1: designed, 2: on q_d - q
    tx::SetupT<3> s = tx::make_setup<3>(f, f.f_min, f.f_max, tx::GainRule::fastest_pole, 4.0, true);
    if (v > 0) tx::with_integrator(s);
    if (v == 2) s.joint_config.stiffness.response_pole.setZero();
    return run(s, f.step_deg * (M_PI / 180.0), 3000);
  };
  const Eigen::MatrixXd plain = variant(0), designed = variant(1), naive = variant(2);
  const Eigen::RowVector3d step = (f.step_deg * (M_PI / 180.0)).transpose();
  const double largest = step.cwiseAbs().maxCoeff();
  const double designed_gap = (designed - plain).cwiseAbs().maxCoeff();
  const double naive_gap = (naive - plain).cwiseAbs().maxCoeff();
  EXPECT_LT(designed_gap, 0.01 * largest);
  EXPECT_GT(naive_gap, 3.0 * designed_gap) << "designed " << designed_gap << " rad, on q_d - q " << naive_gap;
  for (int j = 0; j < 3; ++j) {
    if (step(j) == 0.0) continue;
    EXPECT_LT(designed.col(j).maxCoeff(), plain.col(j).maxCoeff() + 0.0075 * largest) << "joint " << j;
  }
}

}  // namespace
