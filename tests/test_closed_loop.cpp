// The experiments of section 8 on the simulated finger, checked against the
// analytic closed loops (27) and (35), which this file computes on its own
// (a symmetric eigen-decomposition, not the program's analysis code).
#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/sim/plant.hpp>

#include "experiments.hpp"

namespace {

using tendon_cli::Law;

constexpr double kDeg = M_PI / 180.0;

struct Analytic {
  // q' = -A (q - q_d) with A = M Kt: M = I for (35), (R R^T)^-1 for (27),
  // Kt = K~ = k_p K / (G(0)^-1 + k_d), diagonal and positive.
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  Eigen::Vector3d kt;
  Eigen::Matrix3d A;
  Analytic(const nlohmann::json& report, Law law) {
    const auto& m = report["model"];
    Eigen::Matrix<double, 3, 4> R;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 4; ++j) R(i, j) = m["R"][static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    Eigen::Vector3d K;
    for (int i = 0; i < 3; ++i) K(i) = m["K"][static_cast<std::size_t>(i)];
    kt = m["kp"].get<double>() / (1.0 / m["motor_dc_gain"].get<double>() + m["kd"].get<double>()) * K;
    if (law == Law::tendon_space) M = (R * R.transpose()).inverse();
    A = M * kt.asDiagonal();
  }
  // exp(-A t) = Kt^-1/2 exp(-S t) Kt^1/2 with S = Kt^1/2 M Kt^1/2 symmetric.
  Eigen::Vector3d response(const Eigen::Vector3d& q0, const Eigen::Vector3d& qd, double t) const {
    const Eigen::Vector3d h = kt.cwiseSqrt();
    const Eigen::Matrix3d S = h.asDiagonal() * M * h.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    const Eigen::Matrix3d E =
        es.eigenvectors() * (-es.eigenvalues() * t).array().exp().matrix().asDiagonal() * es.eigenvectors().transpose();
    return qd + h.cwiseInverse().asDiagonal() * E * h.asDiagonal() * (q0 - qd);
  }
};

tendon_cli::StepRun run(Law law) {
  tendon_cli::StepSettings s;
  s.law = law;
  s.ideal_sensors = true;
  return tendon_cli::run_step(s);
}

const tendon_cli::StepRun& joint_run() {
  static const tendon_cli::StepRun r = run(Law::joint_space);
  return r;
}
const tendon_cli::StepRun& tendon_run() {
  static const tendon_cli::StepRun r = run(Law::tendon_space);
  return r;
}

double max_deviation(const tendon_cli::StepRun& r, Law law, int joint) {
  const Analytic an(r.report, law);
  const Eigen::Vector3d target = r.settings.target;
  double worst = 0.0;
  for (const auto& row : r.rows) {
    if (row.t > r.settings.duration / 2) break;
    worst = std::max(worst, std::abs(row.q(joint) - an.response(Eigen::Vector3d::Zero(), target, row.t)(joint)));
  }
  return worst;
}

TEST(JointSpaceStep, EachJointFollowsTheFirstOrderResponseOf35) {
  const auto& r = joint_run();
  // The analysis neglects the motor dynamics and the finger's inertia; the
  // simulated plant has both, so allow 4% of the 90 deg step (3.6 deg).
  for (int j = 1; j < 3; ++j) EXPECT_LT(max_deviation(r, Law::joint_space, j), 3.6 * kDeg) << "joint " << j;
  // And the time constant: at t = 1 / K~_jj the step is 1 - 1/e done.
  const Analytic an(r.report, Law::joint_space);
  for (int j = 1; j < 3; ++j) {
    const double tau = 1.0 / an.A(j, j);
    const auto k = static_cast<std::size_t>(tau * r.settings.rate_hz);
    const double frac = r.rows[k].q(j) / r.settings.target(j);
    EXPECT_NEAR(frac, 1.0 - std::exp(-1.0), 0.06) << "joint " << j;
  }
}

TEST(JointSpaceStep, NoJointMovesTheWrongWay) {
  const auto& r = joint_run();
  for (const auto& seg : r.report["segments"])
    for (std::size_t j = 1; j < 3; ++j) EXPECT_LT(seg["joints"][j]["wrong_way_deg"].get<double>(), 0.2) << seg;
}

TEST(JointSpaceStep, TensionsStayWithinTheLimits) {
  const auto& r = joint_run();
  // The TDA puts the lowest tension exactly at f_min, so transient tracking
  // error dips under it; it must stay taut and well above half of f_min.
  for (const auto& row : r.rows) {
    ASSERT_GE(row.f.minCoeff(), 0.75 * r.settings.f_min) << "t = " << row.t;
    ASSERT_LE(row.f.maxCoeff(), r.settings.f_max) << "t = " << row.t;
  }
}

TEST(TendonSpaceStep, TheProximalJointFirstMovesTheWrongWayAsIn27) {
  const auto& r = tendon_run();
  const Analytic an(r.report, Law::tendon_space);
  double analytic_wrong = 0.0, simulated_wrong = 0.0;
  for (const auto& row : r.rows) {
    if (row.t > r.settings.duration / 2) break;
    analytic_wrong = std::max(analytic_wrong, -an.response(Eigen::Vector3d::Zero(), r.settings.target, row.t)(1));
    simulated_wrong = std::max(simulated_wrong, -row.q(1));
  }
  EXPECT_GT(analytic_wrong, 3.0 * kDeg);  // (27) predicts a clear transient coupling
  EXPECT_NEAR(simulated_wrong, analytic_wrong, 0.15 * analytic_wrong);
  for (int j = 1; j < 3; ++j) EXPECT_LT(max_deviation(r, Law::tendon_space, j), 4.0 * kDeg) << "joint " << j;
}

TEST(StepComparison, JointSpaceSettlesFasterUnderTheSameGainRule) {
  const auto& a = joint_run().report["segments"][0]["joints"];
  const auto& b = tendon_run().report["segments"][0]["joints"];
  for (std::size_t j = 1; j < 3; ++j) {
    const double tj = a[j]["settling_time"].get<double>();
    const double tt = b[j]["settling_time"].get<double>();
    ASSERT_GE(tj, 0.0);
    // Not settled in the segment (-1) counts as slower.
    EXPECT_TRUE(tt < 0.0 || tj < tt) << "joint " << j << ": " << tj << " s vs " << tt << " s";
  }
}

TEST(TorqueRamp, SaturatesByScalingWithoutCouplingTheJoints) {
  tendon_cli::RampSettings s;
  s.ideal_sensors = true;
  const auto r = tendon_cli::run_torque_ramp(s);
  const auto& rep = r.report;
  // Saturation begins where the TDA alone says it must.
  EXPECT_NEAR(rep["saturation_reference_torque"].get<double>(),
              rep["saturation_reference_torque_predicted"].get<double>(), 0.01);
  bool saturated = false;
  for (const auto& row : r.rows) {
    if (row.t < 1.0) continue;  // the finger settles onto the surface first
    saturated = saturated || row.alpha < 1.0;
    EXPECT_GE(row.f.minCoeff(), s.f_min - 1.0) << "t = " << row.t;
    EXPECT_LE(row.f.maxCoeff(), s.f_max + 1.0) << "t = " << row.t;
    // The proximal torque follows the scaled solution; yaw and medial stay near zero.
    EXPECT_NEAR(row.tau(1), row.alpha * row.tau_ref(1), 0.015) << "t = " << row.t;
    EXPECT_LT(std::abs(row.tau(0)), 0.01) << "t = " << row.t;
    EXPECT_LT(std::abs(row.tau(2)), 0.01) << "t = " << row.t;
  }
  EXPECT_TRUE(saturated);
}

}  // namespace
