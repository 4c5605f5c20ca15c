// The experiments of section 8 on the simulated finger, checked against the
// analytic closed loops (27) and (35), which this file computes on its own
// (a symmetric eigen-decomposition, not the program's analysis code).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/sim/plant.hpp>

#include <tendon/experiments/experiments.hpp>

namespace {

using tendon::experiments::Law;

constexpr double kDeg = M_PI / 180.0;

struct Analytic {
  // q' = -A (q - q_d) with A = M Kt: M = I for (35), (R R^T)^-1 for (27),
  // Kt = K~ = diag(k_pj K_j) / (G(0)^-1 + k_d), diagonal and positive (one
  // k_p per joint in joint space, the one tension gain in tendon space).
  Eigen::Matrix3d M = Eigen::Matrix3d::Identity();
  Eigen::Vector3d kt;
  Eigen::Matrix3d A;
  explicit Analytic(const tendon::experiments::StepReport& report) {
    const tendon::experiments::LoopModel& m = report.model;
    const Eigen::Matrix<double, 3, 4> R = m.R;
    const Eigen::Vector3d K = m.K;
    const Eigen::Vector3d kp = report.law == Law::joint_space ? Eigen::Vector3d(report.gain.kp_joint)
                                                              : Eigen::Vector3d::Constant(report.gain.kp_tendon);
    kt = kp.cwiseProduct(K) / (1.0 / m.dc_gain + m.kd);
    if (report.law == Law::tendon_space) M = (R * R.transpose()).inverse();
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

tendon::experiments::StepRun run(Law law,
                                 tendon::experiments::GainRule rule = tendon::experiments::GainRule::fastest_pole) {
  tendon::experiments::StepSettings s;
  s.law = law;
  s.rule = rule;
  s.ideal_sensors = true;
  return tendon::experiments::run_step(s);
}

const tendon::experiments::StepRun& joint_run() {
  static const tendon::experiments::StepRun r = run(Law::joint_space);
  return r;
}
const tendon::experiments::StepRun& tendon_run() {
  static const tendon::experiments::StepRun r = run(Law::tendon_space);
  return r;
}

double max_deviation(const tendon::experiments::StepRun& r, int joint) {
  const Analytic an(r.report);
  const Eigen::Vector3d target = r.settings.target;
  double worst = 0.0;
  for (const auto& row : r.rows) {
    if (row.t > r.settings.duration / 2) break;
    worst = std::max(worst, std::abs(row.q(joint) - an.response(Eigen::Vector3d::Zero(), target, row.t)(joint)));
  }
  return worst;
}

// The fraction of joint j's step done at t = 1 / pole, against 1 - 1/e
// for a first-order response with that pole.
void expect_time_constant(const tendon::experiments::StepRun& r, int j, double pole) {
  const auto k = static_cast<std::size_t>(1.0 / pole * r.settings.rate_hz);
  const double frac = r.rows[k].q(j) / r.settings.target(j);
  EXPECT_NEAR(frac, 1.0 - std::exp(-1.0), 0.08) << "joint " << j << ", pole " << pole << " rad/s";
}

TEST(JointSpaceStep, EachJointFollowsTheFirstOrderResponseOf35) {
  const auto& r = joint_run();
  // The analysis neglects the motor dynamics, the finger's inertia and the
  // amplifier's current limit; the simulated plant has all three. In the
  // first 0.1 s of the 90 deg step the current limit binds, and the
  // controller scales every motor's command to stay within it
  // (SafetySettings::drive_limit), which delays the start of the step: allow
  // 5% of the 90 deg step (4.5 deg).
  for (int j = 1; j < 3; ++j) EXPECT_LT(max_deviation(r, j), 4.5 * kDeg) << "joint " << j;
  // And the time constant: at t = 1 / K~_jj the step is 1 - 1/e done.
  const Analytic an(r.report);
  for (int j = 1; j < 3; ++j) expect_time_constant(r, j, an.A(j, j));
}

TEST(JointSpaceStep, TheUnsteppedYawJointStaysWithinHalfADegree) {
  // The yaw joint is not stepped. When one motor's command was clamped on
  // its own (by u_max, or by the amplifier's current limit) the command
  // turned and yaw moved 1.86 deg; scaled as a whole, the command keeps its
  // direction in the augmented joint space and (35) stays decoupled.
  const auto& r = joint_run();
  for (std::size_t sg = 0; sg < 2; ++sg) {
    const tendon::experiments::JointStepReport& yaw = r.report.segments[sg].joints[0];
    ASSERT_FALSE(yaw.stepped());
    EXPECT_LT(yaw.max_deviation_deg, 0.5) << "segment " << sg;
  }
}

TEST(JointSpaceGains, TheSameKpOnEveryJointUnderTheFastestPoleRule) {
  // The joint-space k_p of the fastest-pole rule is one number for every
  // joint, so the law is the scalar-gain law of before the per-joint gains.
  const auto s = tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  const Eigen::Vector3d kp = s.joint_config.gains.kp;
  EXPECT_EQ(kp(0), kp(1));
  EXPECT_EQ(kp(0), kp(2));
  // The fastest joint pole of (35), the stiffest joint's, at 4 rad/s.
  EXPECT_NEAR(tendon::experiments::analytic_poles(s.model, tendon::experiments::joint_space_gain(Eigen::VectorXd(kp)))
                  .maxCoeff(),
              4.0, 1e-12);
}

TEST(JointSpaceGains, PerJointKpPutsEveryPoleOf35WhereAsked) {
  const auto s = tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  for (double pole : {1.0, 4.0, 25.0}) {
    const Eigen::VectorXd kp = tendon::experiments::joint_poles_at(s.model, pole);
    // k_pj = pole (G(0)^-1 + k_d) / K_j, so a stiffer joint needs less gain.
    EXPECT_LT(kp(0), kp(1));
    const Eigen::VectorXd poles =
        tendon::experiments::analytic_poles(s.model, tendon::experiments::joint_space_gain(kp));
    // Each pole is kp_j K_j / (G(0)^-1 + k_d): a few roundings off `pole`.
    for (Eigen::Index j = 0; j < poles.size(); ++j) EXPECT_NEAR(poles(j), pole, 1e-12 * pole) << "joint " << j;
    // And (35) stays decoupled: A is diagonal whatever the gains.
    const Eigen::MatrixXd A = tendon::experiments::system_matrix(s.model, tendon::experiments::joint_space_gain(kp));
    EXPECT_EQ((A - Eigen::MatrixXd(A.diagonal().asDiagonal())).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(JointSpaceGains, TheEveryJointPoleRuleGivesTheControllerThoseGains) {
  const auto s =
      tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::every_joint_pole, 4.0, true);
  const Eigen::VectorXd want = tendon::experiments::joint_poles_at(s.model, 4.0);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(s.joint_config.gains.kp(j), want(j)) << "joint " << j;
  // The tendon-space law keeps its scalar k_p, chosen as by the fastest-pole rule.
  const auto f = tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  EXPECT_EQ(s.tendon_config.gains.kp, f.tendon_config.gains.kp);
  EXPECT_DOUBLE_EQ(s.choice.fastest_pole, 4.0);
}

TEST(JointSpaceStep, WithPerJointGainsEachJointFollowsItsOwnPole) {
  // Under the fastest-pole rule proximal and medial (K = 0.2 N*m/rad) are
  // slower than the 4 rad/s of the stiffer yaw joint; with one k_p per
  // joint both step at 4 rad/s.
  const auto r = run(Law::joint_space, tendon::experiments::GainRule::every_joint_pole);
  const Analytic an(r.report);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(an.A(j, j), 4.0, 1e-9) << "joint " << j;
  // The faster loop leaves more to the motor and finger dynamics and the
  // current limit that the analysis neglects: 10% of the 90 deg step
  // (9 deg) instead of 5%, and each joint's settling time within 15% of the
  // analytic one (2% band).
  const auto& a = r.report.segments[0].joints;
  for (int j = 1; j < 3; ++j) {
    EXPECT_LT(max_deviation(r, j), 9.0 * kDeg) << "joint " << j;
    expect_time_constant(r, j, 4.0);
    const tendon::experiments::JointStepReport& m = a[static_cast<std::size_t>(j)];
    EXPECT_NEAR(m.settling_time, m.analytic_settling_time, 0.15 * m.analytic_settling_time) << "joint " << j;
  }
  // Faster than under the fastest-pole rule, where their poles are at 2.67 rad/s.
  const auto& b = joint_run().report.segments[0].joints;
  for (std::size_t j = 1; j < 3; ++j) EXPECT_LT(a[j].settling_time, b[j].settling_time) << "joint " << j;
}

TEST(JointSpaceStep, NoJointMovesTheWrongWay) {
  const auto& r = joint_run();
  for (std::size_t sg = 0; sg < r.report.segments.size(); ++sg)
    for (std::size_t j = 1; j < 3; ++j)
      EXPECT_LT(r.report.segments[sg].joints[j].wrong_way_deg, 0.2) << "segment " << sg << ", joint " << j;
}

// The tension floor (tendon::FloorSettings) makes f_min a promise: the true
// tensions stay within [f_min, f_max] through the step under either law.
TEST(StepTensions, StayWithinTheLimitsUnderEitherLaw) {
  for (const tendon::experiments::StepRun* r : {&joint_run(), &tendon_run()}) {
    const char* law = r == &joint_run() ? "joint space" : "tendon space";
    for (const auto& row : r->rows) {
      ASSERT_GE(row.f.minCoeff(), r->settings.f_min) << law << ", t = " << row.t;
      ASSERT_LE(row.f.maxCoeff(), r->settings.f_max) << law << ", t = " << row.t;
    }
    EXPECT_GT(r->report.planning_f_min, r->settings.f_min) << law;
  }
  // The floor's margin answers the tension loop's predicted error: with the
  // experiments' feedforward of r f_d the load term is gone, without it the
  // margin rises as the finger moves.
  for (Law law : {Law::joint_space, Law::tendon_space}) {
    tendon::experiments::StepSettings s;
    s.law = law;
    s.ideal_sensors = true;
    s.feedforward = false;
    const tendon::experiments::StepRun r = tendon::experiments::run_step(s);
    EXPECT_GT(r.report.segments[0].margin_max, 0.3) << static_cast<int>(law);
    for (const auto& row : r.rows)
      ASSERT_GE(row.f.minCoeff(), r.settings.f_min) << static_cast<int>(law) << ", t = " << row.t;
  }
}

// Without the floor, the TDA's lowest tendon sits at f_min itself and the
// tension loop's tracking error shows below it, by more than a newton in
// tendon space and more than a bit in joint space, with the same motion.
TEST(StepTensions, WithoutTheFloorDipBelowFminWithTheSameMotion) {
  for (Law law : {Law::joint_space, Law::tendon_space}) {
    tendon::experiments::StepSettings s;
    s.law = law;
    s.ideal_sensors = true;
    s.floor = false;
    const tendon::experiments::StepRun r = tendon::experiments::run_step(s);
    const tendon::experiments::StepRun& with = law == Law::joint_space ? joint_run() : tendon_run();
    double lowest = 1e300, motion = 0.0;
    for (std::size_t k = 0; k < r.rows.size(); ++k) {
      lowest = std::min(lowest, r.rows[k].f.minCoeff());
      motion = std::max(motion, (r.rows[k].q - with.rows[k].q).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(lowest, r.settings.f_min - (law == Law::joint_space ? 1.0 : 1.4)) << static_cast<int>(law);
    // Along w the floor changes no joint torque: the motion differs by under
    // a tenth of a degree (the tension loop's transients, in tendon space).
    EXPECT_LT(motion, 0.1 * kDeg) << static_cast<int>(law);
    RecordProperty(law == Law::joint_space ? "joint_space_motion_deg" : "tendon_space_motion_deg",
                   std::to_string(motion / kDeg));
  }
}

// The fast plant (tendon::sim::PlantIntegrator::fast, the default every
// other test runs on) against the reference integrator, Runge-Kutta
// sub-steps of 25 us throughout: the R2 step out and back with ideal
// sensors, tick by tick, under either law.
TEST(FastPlant, MatchesTheReferenceOnTheR2StepOutAndBack) {
  for (Law law : {Law::joint_space, Law::tendon_space}) {
    tendon::experiments::StepSettings s;
    s.law = law;
    s.ideal_sensors = true;
    s.plant.kind = tendon::experiments::PlantKind::reference;
    const tendon::experiments::StepRun ref = tendon::experiments::run_step(s);
    const tendon::experiments::StepRun& fast = law == Law::joint_space ? joint_run() : tendon_run();
    ASSERT_EQ(fast.report.plant, "native");
    ASSERT_EQ(ref.report.plant, "reference");
    ASSERT_EQ(ref.rows.size(), fast.rows.size());
    double dq = 0.0, df = 0.0;
    for (std::size_t k = 0; k < ref.rows.size(); ++k) {
      dq = std::max(dq, (ref.rows[k].q - fast.rows[k].q).cwiseAbs().maxCoeff());
      df = std::max(df, (ref.rows[k].f - fast.rows[k].f).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(dq, 1e-3 * kDeg) << static_cast<int>(law);
    EXPECT_LT(df, 0.01) << static_cast<int>(law);
    char figures[96];
    std::snprintf(figures, sizeof figures, "%.3g deg, %.3g N", dq / kDeg, df);
    RecordProperty(law == Law::joint_space ? "joint_space" : "tendon_space", figures);
  }
}

// The same on the finger whose moment arms change with the pose
// (fingers/examples/pose-dependent.json): the fast integrator's bins and
// their residual against the reference's sub-steps, both laws following
// the measured pose.
TEST(FastPlant, MatchesTheReferenceOnThePoseDependentStepOutAndBack) {
  const tendon::experiments::FingerSpec f =
      tendon::experiments::load_finger(TENDON_SOURCE_DIR "/fingers/examples/pose-dependent.json");
  ASSERT_TRUE(f.pose_dependent());
  for (Law law : {Law::joint_space, Law::tendon_space}) {
    tendon::experiments::StepSettings s;
    s.finger = f;
    s.law = law;
    s.ideal_sensors = true;
    s.duration = 4.0;
    const tendon::experiments::StepRun fast = tendon::experiments::run_step(s);
    s.plant.kind = tendon::experiments::PlantKind::reference;
    const tendon::experiments::StepRun ref = tendon::experiments::run_step(s);
    ASSERT_EQ(fast.report.plant, "native");
    ASSERT_EQ(ref.rows.size(), fast.rows.size());
    double dq = 0.0, df = 0.0, moved = 0.0;
    for (std::size_t k = 0; k < ref.rows.size(); ++k) {
      dq = std::max(dq, (ref.rows[k].q - fast.rows[k].q).cwiseAbs().maxCoeff());
      df = std::max(df, (ref.rows[k].f - fast.rows[k].f).cwiseAbs().maxCoeff());
      moved = std::max(moved, ref.rows[k].q.maxCoeff());
    }
    EXPECT_GT(moved, 30.0 * kDeg) << "the step must carry the joints where the arms differ";
    EXPECT_LT(dq, 1e-3 * kDeg) << static_cast<int>(law);
    EXPECT_LT(df, 0.01) << static_cast<int>(law);
    char figures[96];
    std::snprintf(figures, sizeof figures, "%.3g deg, %.3g N", dq / kDeg, df);
    RecordProperty(law == Law::joint_space ? "joint_space" : "tendon_space", figures);
  }
}

// Section 8.3's torque ramp with sheath friction (mu theta = 0.3 on every
// tendon): the paper's hardware showed tension errors that grow with
// tension, and so does the plant. The tension that reaches the finger falls
// short of the request by more at high tension than at low, within the
// capstan's band f_d (e^(+-mu theta) - 1) plus the loop's own error; without
// friction the error does not grow.
TEST(TorqueRamp, WithSheathFrictionTheTensionErrorGrowsWithTension) {
  auto error_at = [](const tendon::experiments::RampRun& run, double lo, double hi) {
    double sum = 0.0;
    int n = 0;
    for (const auto& r : run.rows)
      for (Eigen::Index k = 0; k < r.f_d.size(); ++k)
        if (r.f_d(k) >= lo && r.f_d(k) <= hi) {
          sum += std::abs(r.f_finger(k) - r.f_d(k));
          ++n;
        }
    return n > 0 ? sum / n : -1.0;
  };
  tendon::experiments::RampSettings st;
  st.ideal_sensors = true;
  st.friction = 0.3;
  const tendon::experiments::RampRun with = tendon::experiments::run_torque_ramp(st);
  st.friction = 0.0;
  const tendon::experiments::RampRun without = tendon::experiments::run_torque_ramp(st);
  const double low = error_at(with, 5.0, 10.0), high = error_at(with, 30.0, 36.0);
  ASSERT_GT(low, 0.0);
  ASSERT_GT(high, 0.0);
  EXPECT_GT(high, 3.0 * low);
  EXPECT_LT(high, 36.0 * (1.0 - std::exp(-0.3)) + 1.0);
  EXPECT_LT(error_at(without, 30.0, 36.0), 0.5 * high);
  RecordProperty("finger_tension_error_N", std::to_string(low) + " at 5-10 N, " + std::to_string(high) + " at 30-36 N");
}

// The step with sheath friction mu theta = 0.3 on every tendon. Read as they
// are, the load cells leave the joints held by the sheath far from the
// response (35); with the readings corrected for it (tendon::SheathSettings,
// the friction known), each stepped joint keeps within twice the deviation
// from (35) of the finger without friction (3.4 and 6.8 deg against 2.4
// and 4.3; 39 and 46 deg read as they are).
TEST(JointSpaceStep, WithTheSheathCorrectedTheJointsFollow35ThroughFriction) {
  tendon::experiments::StepSettings s;
  s.ideal_sensors = true;
  s.friction = 0.3;
  const tendon::experiments::StepRun held = tendon::experiments::run_step(s);
  s.correct_sheath = true;
  const tendon::experiments::StepRun freed = tendon::experiments::run_step(s);
  for (int j = 0; j < 3; ++j) {
    if (joint_run().settings.target(j) == 0.0) continue;
    SCOPED_TRACE(j);
    const double free = max_deviation(joint_run(), j);
    EXPECT_GT(max_deviation(held, j), 3.0 * kDeg);
    EXPECT_LT(max_deviation(freed, j), 2.0 * free);
    EXPECT_LT(max_deviation(freed, j), 0.2 * max_deviation(held, j));
    RecordProperty("joint_" + std::to_string(j) + "_deg", std::to_string(max_deviation(held, j) / kDeg) + " held, " +
                                                              std::to_string(max_deviation(freed, j) / kDeg) +
                                                              " corrected, " + std::to_string(free / kDeg) + " free");
  }
}

TEST(TendonSpaceStep, TheProximalJointFirstMovesTheWrongWayAsIn27) {
  const auto& r = tendon_run();
  const Analytic an(r.report);
  double analytic_wrong = 0.0, simulated_wrong = 0.0;
  for (const auto& row : r.rows) {
    if (row.t > r.settings.duration / 2) break;
    analytic_wrong = std::max(analytic_wrong, -an.response(Eigen::Vector3d::Zero(), r.settings.target, row.t)(1));
    simulated_wrong = std::max(simulated_wrong, -row.q(1));
  }
  EXPECT_GT(analytic_wrong, 3.0 * kDeg);  // (27) predicts a clear transient coupling
  EXPECT_NEAR(simulated_wrong, analytic_wrong, 0.15 * analytic_wrong);
  for (int j = 1; j < 3; ++j) EXPECT_LT(max_deviation(r, j), 4.0 * kDeg) << "joint " << j;
}

TEST(StepComparison, JointSpaceSettlesFasterUnderTheSameGainRule) {
  const auto& a = joint_run().report.segments[0].joints;
  const auto& b = tendon_run().report.segments[0].joints;
  for (std::size_t j = 1; j < 3; ++j) {
    const double tj = a[j].settling_time;
    const double tt = b[j].settling_time;
    ASSERT_GE(tj, 0.0);
    // Not settled in the segment (-1) counts as slower.
    EXPECT_TRUE(tt < 0.0 || tj < tt) << "joint " << j << ": " << tj << " s vs " << tt << " s";
  }
}

TEST(TorqueRamp, SaturatesByScalingWithoutCouplingTheJoints) {
  tendon::experiments::RampSettings s;
  s.ideal_sensors = true;
  const auto r = tendon::experiments::run_torque_ramp(s);
  const auto& rep = r.report;
  // The built-in finger's torque_ramp is section 8.3's.
  EXPECT_EQ(rep.joint, 1);
  EXPECT_DOUBLE_EQ(rep.peak, 3.0 * 0.1129848);
  EXPECT_DOUBLE_EQ(rep.f_min, 4.4);
  EXPECT_DOUBLE_EQ(rep.f_max, 36.0);
  // Saturation begins where the controller's TDA says it must: planning at
  // f_min plus the tension floor's offset, under 5% from where f_min puts it.
  EXPECT_NEAR(rep.saturation_reference_torque, rep.saturation_reference_torque_planned, 0.01);
  EXPECT_LT(rep.saturation_reference_torque_planned, rep.saturation_reference_torque_predicted);
  EXPECT_GT(rep.saturation_reference_torque, 0.95 * rep.saturation_reference_torque_predicted);
  bool saturated = false;
  // The first recorded tick is the finger at rest on the surface with the
  // preload (RampSettings::settle): no torque.
  ASSERT_FALSE(r.rows.empty());
  EXPECT_LT(r.rows.front().tau.cwiseAbs().maxCoeff(), 0.01);
  for (const auto& row : r.rows) {
    // Ideal sensors: the readings are the true tensions, within the limits
    // from the first tick (the tension floor), also where the TDA scales.
    ASSERT_GE(row.f.minCoeff(), rep.f_min) << "t = " << row.t;
    ASSERT_LE(row.f.maxCoeff(), rep.f_max + 0.1) << "t = " << row.t;
    // In the ramp's first second the finger slides along the compliant
    // surface (2e4 N/m) until the medial joint reaches its limit, and the
    // tension loop lags the actuators' motion (up to 0.014 N*m on the
    // medial joint); see the README.
    if (row.t < 1.0) continue;
    saturated = saturated || row.alpha < 1.0;
    // The proximal torque follows the scaled solution; yaw and medial stay near zero.
    EXPECT_NEAR(row.tau(1), row.alpha * row.tau_ref(1), 0.015) << "t = " << row.t;
    EXPECT_LT(std::abs(row.tau(0)), 0.01) << "t = " << row.t;
    EXPECT_LT(std::abs(row.tau(2)), 0.01) << "t = " << row.t;
  }
  EXPECT_TRUE(saturated);
}

// Section 8.3 on R2 as the program runs it (its load-cell noise and
// encoders): the joints not ramped carry at most 5% of the peak torque
// throughout, the first second included, where the finger moves along the
// surface and the tension loop lags the actuators by (G(0)^-1 + k_d) xdot /
// (k_p + r). The torque mode's default k_d = 0 is what keeps it there: with
// the step's k_d = G(0)^-1 the same run exceeds 5%.
TEST(TorqueRamp, TheJointsNotRampedCarryAtMostFivePercentOfThePeak) {
  namespace tx = tendon::experiments;
  tx::RampSettings s;
  const tx::RampRun r = tx::run_torque_ramp(s);
  EXPECT_EQ(r.report.model.kd, 0.0);
  EXPECT_LE(r.report.max_abs_unramped_torque, 0.05 * r.report.peak);
  EXPECT_TRUE(tx::tensions_within_limits(r.report));
  s.kd = 1.0 / r.report.model.dc_gain;
  const tx::RampRun damped = tx::run_torque_ramp(s);
  EXPECT_DOUBLE_EQ(damped.report.model.kd, s.kd);
  EXPECT_GT(damped.report.max_abs_unramped_torque, 0.05 * damped.report.peak);
  // Where the difference is: the first second, while the finger moves.
  auto first_second = [](const tx::RampRun& run) {
    double most = 0.0;
    for (const tx::RampRow& row : run.rows)
      if (row.t < 1.0) most = std::max(most, std::abs(row.tau(2)));
    return most;
  };
  EXPECT_LT(first_second(r), 0.8 * first_second(damped));
}

// The torque ramp's k_d: --kd where given, else the finger file's gains
// (explicit gains' joint k_d, or the design target's kd), else 0.
TEST(TorqueRamp, TakesItsDampingFromTheSettingsTheFileOrZero) {
  namespace tx = tendon::experiments;
  tx::RampSettings s;
  s.duration = 0.2;
  s.settle = 0.0;
  s.finger.gains.given = true;
  s.finger.gains.joint_poles = Eigen::VectorXd::Constant(3, 4.0);
  s.finger.gains.kd = 123.0;
  EXPECT_DOUBLE_EQ(tx::run_torque_ramp(s).report.model.kd, 123.0);
  s.kd = 45.0;
  EXPECT_DOUBLE_EQ(tx::run_torque_ramp(s).report.model.kd, 45.0);
  s.kd = -1.0;
  s.finger.gains.kd = 0.0;
  EXPECT_DOUBLE_EQ(tx::run_torque_ramp(s).report.model.kd, 0.0);
}

}  // namespace

// ---------------------------------------------------------------- a hand

// A hand of three fingers (two, three and four joints) in one loop: every
// finger's run is the run of that finger alone, tick for tick.
TEST(Hand, EachFingerRunsAsItWouldAlone) {
  namespace te = tendon::experiments;
  const std::string dir = std::string(TENDON_SOURCE_DIR) + "/fingers/";
  te::HandSettings hand;
  for (const std::string& f : {dir + "examples/two-joint.json", std::string("r2-index"), dir + "examples/thumb.json"}) {
    te::StepSettings st;
    st.finger = te::load_finger(f);
    st.duration = 0.6;
    hand.fingers.push_back(st);
  }
  hand.fingers[1].law = Law::tendon_space;  // the laws may differ from finger to finger
  const te::HandRun run = te::run_hand(hand);
  ASSERT_EQ(run.fingers.size(), 3u);
  EXPECT_EQ(run.ticks, 600);
  EXPECT_GT(run.tick_max_us, 0.0);
  EXPECT_GE(run.tick_max_us, run.tick_p50_us);
  for (std::size_t i = 0; i < 3; ++i) {
    const te::StepRun alone = te::run_step(hand.fingers[i]);
    const te::StepRun& in_hand = run.fingers[i];
    EXPECT_EQ(run.fault_ticks[i], 0) << i;
    ASSERT_EQ(in_hand.rows.size(), alone.rows.size()) << i;
    for (std::size_t k = 0; k < alone.rows.size(); ++k) {
      ASSERT_EQ(in_hand.rows[k].q, alone.rows[k].q) << "finger " << i << " tick " << k;
      ASSERT_EQ(in_hand.rows[k].f, alone.rows[k].f) << "finger " << i << " tick " << k;
      ASSERT_EQ(in_hand.rows[k].u, alone.rows[k].u) << "finger " << i << " tick " << k;
    }
    EXPECT_EQ(in_hand.report.segments[0].joints.size(), alone.report.segments[0].joints.size());
    EXPECT_EQ(in_hand.report.finger, alone.report.finger);
  }
  // One loop, one rate and one duration.
  hand.fingers[2].duration = 0.5;
  EXPECT_THROW((void)te::run_hand(hand), te::Error);
  EXPECT_THROW((void)te::run_hand(te::HandSettings{}), te::Error);
}
