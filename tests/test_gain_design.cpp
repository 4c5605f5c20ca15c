// design_gains(): the R2 finger against the reference numbers and against
// the experiments' own gain rules (src/experiments/analysis.cpp, an independent
// implementation); random maps N = 1..6 in double and float against poles
// computed here by a dynamic, non-symmetric eigen-solver of the matrices of
// (27) and (33) as the paper writes them; each warning on both sides of its
// threshold; refusal of bad input; no heap allocation; and the designed
// gains on the simulated R2 finger against the first-order response (35).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <tendon/gain_design.hpp>
#include <tendon/presets.hpp>
#include <tendon/sim/actuator.hpp>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>

#include "alloc_probe.hpp"
#include <tendon/experiments/analysis.hpp>
#include <tendon/experiments/experiments.hpp>
#include "random.hpp"
#include "random_maps.hpp"
#include "gain_reference.hpp"

namespace {

using tendon::ActuatorModel;
using tendon::GainDesign;
using tendon::GainDesignStatus;
using tendon::GainTargets;
using tendon::GainWarning;
using tendon_test::max_rel;
using tendon_test::Reference;
using tendon_test::reference;
using tendon_test::rel;

constexpr unsigned bit(GainWarning w) { return static_cast<unsigned>(w); }

// ---------------------------------------------------------------- references

// ---------------------------------------------------------------- R2

// The R2 actuator of the simulated plant, as (23) sees it.
template <class S>
ActuatorModel<S> r2_actuator() {
  const auto m = tendon::sim::actuator_model(tendon::sim::r2_index_actuator(), 7.0e4);
  ActuatorModel<S> a;
  a.dc_gain = S(m.dc_gain);
  a.mechanical_pole = S(m.mechanical_pole);
  a.electrical_pole = S(m.electrical_pole);
  a.tendon_stiffness = S(m.tendon_stiffness);
  return a;
}

template <class S>
Eigen::Matrix<S, 3, 1> r2_stiffness() {
  return Eigen::Matrix<S, 3, 1>(S(0.3), S(0.2), S(0.2));  // Table 1 [N·m/rad]
}

template <class S>
GainDesign<3, S> design_r2(const GainTargets<3, S>& t) {
  const auto map = tendon::presets::r2_index<S>();
  GainDesign<3, S> d;
  EXPECT_EQ(tendon::design_gains(*map, r2_actuator<S>(), r2_stiffness<S>(), t, d), GainDesignStatus::ok);
  return d;
}

Reference reference_r2(const GainTargets<3, double>& t) {
  return reference(*tendon::presets::r2_index<double>(), r2_actuator<double>(), r2_stiffness<double>(), t);
}

// actuator_model() against the coefficients of G(s) = n / (a2 s^2 + a1 s + a0):
// G(0) = n / a0, and the poles' product a0 / a2 and sum a1 / a2 (real pair)
// or their common magnitude sqrt(a0 / a2) (complex pair).
TEST(ActuatorModelOfAMotor, MatchesTheCoefficientsOfItsTransferFunction) {
  tendon::sim::MotorParams m = tendon::sim::r2_index_actuator();
  auto g = tendon::sim::actuator_transfer(m);
  ASSERT_GT(g.a1 * g.a1, 4.0 * g.a2 * g.a0);  // R2's poles are real
  auto a = tendon::sim::actuator_model(m, 7.0e4);
  EXPECT_NEAR(a.dc_gain, g.numerator / g.a0, 1e-12 * a.dc_gain);
  EXPECT_NEAR(a.mechanical_pole * a.electrical_pole, g.a0 / g.a2, 1e-9 * g.a0 / g.a2);
  EXPECT_NEAR(a.mechanical_pole + a.electrical_pole, g.a1 / g.a2, 1e-9 * g.a1 / g.a2);
  EXPECT_LT(a.mechanical_pole, a.electrical_pole);
  EXPECT_EQ(a.tendon_stiffness, 7.0e4);
  m.inductance = 0.1;  // a slow winding: the pair turns complex
  g = tendon::sim::actuator_transfer(m);
  ASSERT_LT(g.a1 * g.a1, 4.0 * g.a2 * g.a0);
  a = tendon::sim::actuator_model(m, 5.0e4);
  const double magnitude = std::sqrt(g.a0 / g.a2);
  EXPECT_NEAR(a.mechanical_pole, magnitude, 1e-9 * magnitude);
  EXPECT_NEAR(a.electrical_pole, magnitude, 1e-9 * magnitude);
  EXPECT_GT(a.mechanical_pole, 0.0);
}

TEST(GainDesignR2, TheActuatorIsTheSimulatedPlantsOwn) {
  const auto a = r2_actuator<double>();
  EXPECT_DOUBLE_EQ(a.dc_gain, 0.0031264422902476797);
  EXPECT_NEAR(a.mechanical_pole, 341.0, 1.0);
  EXPECT_NEAR(a.electrical_pole, 12994.0, 1.0);
}

TEST(GainDesignR2, EveryJointAtFourRadPerSecondGivesThePolesOfTheAnalysis) {
  const auto t = tendon::every_joint_at<3>(4.0);
  const auto d = design_r2(t);
  const Reference r = reference_r2(t);
  const double g0 = r2_actuator<double>().dc_gain;
  // k_d = G(0)^-1, so k_pj = 4 (2 / G(0)) / K_j: 8529.4 for K = 0.3.
  for (int j = 0; j < 3; ++j)
    EXPECT_NEAR(d.joint.kp(j), 4.0 * (2.0 / g0) / r2_stiffness<double>()(j), 1e-12 * d.joint.kp(j));
  EXPECT_NEAR(d.joint.kp(0), 8529.4, 0.05);
  EXPECT_EQ(d.joint.kd, 1.0 / g0);
  EXPECT_EQ(d.tendon.kd, 1.0 / g0);
  EXPECT_LT(max_rel(d.joint_space_poles, Eigen::VectorXd::Constant(3, 4.0)), 1e-12);
  // (27) at k_p = 0.270614674100525 V/N: 0.5017, 2.197, 4.0 rad/s.
  EXPECT_NEAR(d.tendon.kp, 0.270614674100525, 1e-12);
  EXPECT_LT(max_rel(d.tendon_space_poles, r.tendon_poles), 1e-12) << d.tendon_space_poles.transpose();
  EXPECT_NEAR(d.tendon_space_poles(0), 0.5017, 1e-4);
  EXPECT_NEAR(d.tendon_space_poles(1), 2.197, 1e-3);
  EXPECT_NEAR(d.tendon_space_poles(2), 4.0, 1e-12);
  EXPECT_NEAR(d.tension_pole, 29.61, 0.005);
  EXPECT_NEAR(d.tension_pole, r.tension_pole, 1e-12 * r.tension_pole);
  // k_pi defaults to the tendon-space k_p: the internal loop runs at the tension pole.
  EXPECT_EQ(d.joint.kp_internal, d.tendon.kp);
  EXPECT_NEAR(d.internal_pole, d.tension_pole, 1e-12 * d.tension_pole);
  // (33) with one k_pj per joint: 29.61, 53.91, 236.08 rad/s. The slowest is
  // the tension pole again: with every p_j = p the matrix is
  // p k_t R R^T K^-1, whose eigenvalues are those that set k_p.
  EXPECT_LT(max_rel(d.torque_loop_poles, r.torque_poles), 1e-12) << d.torque_loop_poles.transpose();
  EXPECT_LT(r.max_imag, 1e-12);
  EXPECT_NEAR(d.torque_loop_poles(0), 29.612, 1e-3);
  EXPECT_NEAR(d.torque_loop_poles(1), 53.909, 1e-3);
  EXPECT_NEAR(d.torque_loop_poles(2), 236.080, 1e-3);
}

// The poles the checks compare, as GainDesign reports them: the fastest
// force loop and the fastest pole of all, against the poles themselves.
TEST(GainDesignR2, ReportsThePolesItsChecksCompare) {
  const auto d = design_r2(tendon::every_joint_at<3>(4.0));
  const double force = std::max({d.torque_loop_poles.maxCoeff(), d.internal_pole, d.tension_pole});
  EXPECT_EQ(d.fastest_force_pole, force);
  EXPECT_EQ(d.fastest_pole, std::max({force, d.joint_space_poles.maxCoeff(), d.tendon_space_poles.maxCoeff()}));
  EXPECT_NEAR(d.fastest_force_pole, 236.080, 1e-3);  // the medial torque loop, as above
  // The mechanical check fires exactly where the reported pole passes its threshold.
  const auto a = r2_actuator<double>();
  const tendon::GainTargets<3, double> t = tendon::every_joint_at<3>(4.0);
  EXPECT_EQ(has_warning(d.warnings, GainWarning::near_mechanical_pole),
            d.fastest_force_pole > a.mechanical_pole / t.mechanical_margin);
}

TEST(GainDesignR2, PolesAgreeWithTheExperimentsAnalysis) {
  // src/experiments/analysis.cpp is a separate implementation of (27) and (35).
  const auto d = design_r2(tendon::every_joint_at<3>(4.0));
  const auto s =
      tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::every_joint_pole, 4.0, true);
  const Eigen::VectorXd pj =
      tendon::experiments::analytic_poles(s.model, tendon::experiments::joint_space_gain(Eigen::VectorXd(d.joint.kp)));
  const Eigen::VectorXd pt =
      tendon::experiments::analytic_poles(s.model, tendon::experiments::tendon_space_gain(d.tendon.kp));
  EXPECT_LT(max_rel(d.joint_space_poles, pj), 1e-12);
  EXPECT_LT(max_rel(d.tendon_space_poles, pt), 1e-12);
  // And its every-joint-pole rule picks the same gains for both laws.
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(d.joint.kp(j), s.joint_config.gains.kp(j), 1e-12 * d.joint.kp(j)) << j;
  EXPECT_NEAR(d.joint.kp_internal, s.joint_config.gains.kp_internal, 1e-12 * d.joint.kp_internal);
  EXPECT_NEAR(d.tendon.kp, s.tendon_config.gains.kp, 1e-12 * d.tendon.kp);
}

TEST(GainDesignR2, AtFourRadPerSecondOnlyTheFastestTorqueLoopBreaksAnAssumption) {
  // One k_pj per joint puts the proximal-dominated torque-loop mode at
  // 236 rad/s, beyond 341 / 2 = 170.6 rad/s: (23)'s G(s) ~ G(0) no longer
  // holds for that mode (with k_d = G(0)^-1 the pair it forms with the
  // mechanical pole is complex beyond mechanical_pole / 2). Every other
  // check passes: 29.6 >= 3 x 4, 236 x 1 ms = 0.236 <= 0.25.
  const auto d = design_r2(tendon::every_joint_at<3>(4.0));
  EXPECT_EQ(d.warnings, bit(GainWarning::near_mechanical_pole));
  EXPECT_GT(d.torque_loop_poles(2), r2_actuator<double>().mechanical_pole / 2.0);
  EXPECT_LT(d.torque_loop_poles(2) / 1000.0, 0.25);
}

TEST(GainDesignR2, OneGainOnEveryJointPassesEveryCheck) {
  // The experiments' fastest-pole rule: one k_p on every joint, the
  // stiffest joint (K = 0.3) at 4 rad/s, the others at 4 x 0.2 / 0.3.
  GainTargets<3, double> t;
  t.joint_poles = 4.0 * r2_stiffness<double>() / 0.3;
  const auto d = design_r2(t);
  const auto s = tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(d.joint.kp(j), s.joint_config.gains.kp(j), 1e-12 * d.joint.kp(j)) << j;
  // (33) with k_p = 8529.4 on every joint: 19.74, 53.91, 157.39 rad/s.
  EXPECT_LT(max_rel(d.torque_loop_poles, reference_r2(t).torque_poles), 1e-12);
  EXPECT_NEAR(d.torque_loop_poles(0), 19.74, 0.005);
  EXPECT_NEAR(d.torque_loop_poles(1), 53.91, 0.005);
  EXPECT_NEAR(d.torque_loop_poles(2), 157.39, 0.005);
  EXPECT_EQ(d.warnings, 0u);
}

TEST(GainDesignR2, AtTwentyRadPerSecondTheForceLoopsAreNearTheMechanicalPole) {
  const auto d = design_r2(tendon::every_joint_at<3>(20.0));
  // Five times the 4 rad/s design: torque loop 148, 270, 1180 rad/s.
  EXPECT_NEAR(d.torque_loop_poles(2), 5.0 * 236.080, 5e-3);
  EXPECT_NEAR(d.tension_pole, 5.0 * 29.612, 5e-3);
  EXPECT_TRUE(has_warning(d.warnings, GainWarning::near_mechanical_pole));
  // 1180 rad/s is also 1.18 rad per 1 ms tick; the loops stay 7.4 x faster
  // than the position poles and far from the electrical pole (13000 rad/s).
  EXPECT_EQ(d.warnings, bit(GainWarning::near_mechanical_pole) | bit(GainWarning::too_fast_for_sampling));
}

TEST(GainDesignR2, FloatAgreesWithDouble) {
  const auto dd = design_r2(tendon::every_joint_at<3>(4.0));
  const auto df = design_r2(tendon::every_joint_at<3>(4.0f));
  // A few roundings of 6e-8 each, and well conditioned eigenvalue problems.
  const double tol = 1e-5;
  EXPECT_LT(max_rel(df.joint.kp, dd.joint.kp), tol);
  EXPECT_LT(max_rel(df.joint_space_poles, dd.joint_space_poles), tol);
  EXPECT_LT(max_rel(df.tendon_space_poles, dd.tendon_space_poles), tol);
  EXPECT_LT(max_rel(df.torque_loop_poles, dd.torque_loop_poles), tol);
  EXPECT_LT(rel(df.tendon.kp, dd.tendon.kp), tol);
  EXPECT_LT(rel(df.tension_pole, dd.tension_pole), tol);
  EXPECT_LT(rel(df.internal_pole, dd.internal_pole), tol);
  EXPECT_EQ(df.warnings, dd.warnings);
}

TEST(GainDesignR2, KdAndTheInternalPoleAreHonoured) {
  const double g0 = r2_actuator<double>().dc_gain;
  auto t = tendon::every_joint_at<3>(4.0);
  const auto d0 = design_r2(t);
  t.kd = 1.0 / g0;  // the default spelled out
  const auto d1 = design_r2(t);
  EXPECT_TRUE(d0.joint.kp == d1.joint.kp);
  EXPECT_EQ(d0.tendon.kp, d1.tendon.kp);
  t.kd = 3.0 / g0;  // b = 4 / G(0): every gain doubles, every pole stays
  t.internal_pole = 50.0;
  const auto d2 = design_r2(t);
  const Reference r = reference_r2(t);
  EXPECT_EQ(d2.joint.kd, 3.0 / g0);
  EXPECT_EQ(d2.tendon.kd, 3.0 / g0);
  EXPECT_LT(max_rel(d2.joint.kp, Eigen::VectorXd(2.0 * d0.joint.kp)), 1e-12);
  EXPECT_LT(max_rel(d2.joint.kp, r.kp_joint), 1e-12);
  EXPECT_NEAR(d2.tendon.kp, 2.0 * d0.tendon.kp, 1e-12 * d2.tendon.kp);
  EXPECT_LT(max_rel(d2.torque_loop_poles, Eigen::VectorXd(d0.torque_loop_poles)), 1e-12);
  EXPECT_NEAR(d2.joint.kp_internal, 50.0 * (4.0 / g0) / 7.0e4, 1e-12 * d2.joint.kp_internal);
  EXPECT_NEAR(d2.internal_pole, 50.0, 1e-12);
}

// ---------------------------------------------------------------- random maps

// ---------------------------------------------------------------- warnings

// Targets with every check switched off, so that one at a time can be set
// on either side of its threshold (1% away: the poles agree with the
// reference to 1e-12).
GainTargets<3, double> quiet(const Eigen::Vector3d& poles) {
  GainTargets<3, double> t;
  t.joint_poles = poles;
  t.loop_separation = 1e-9;
  t.mechanical_margin = 1e-9;
  t.max_pole_dt = 1e9;
  return t;
}

unsigned warnings_r2(const GainTargets<3, double>& t, ActuatorModel<double> a = r2_actuator<double>(),
                     double kt = 7.0e4) {
  a.tendon_stiffness = kt;
  const auto map = tendon::presets::r2_index<double>();
  GainDesign<3, double> d;
  EXPECT_EQ(tendon::design_gains(*map, a, r2_stiffness<double>(), t, d), GainDesignStatus::ok);
  return d.warnings;
}

TEST(GainWarnings, TorqueLoopNotFasterFiresExactlyBelowTheSeparation) {
  for (const Eigen::Vector3d& poles :
       {Eigen::Vector3d(4, 4, 4), Eigen::Vector3d(4, 0.4, 0.4), Eigen::Vector3d(1, 9, 2)}) {
    auto t = quiet(poles);
    const Reference r = reference_r2(t);
    const double joint_ratio = r.torque_poles.minCoeff() / r.joint_poles.maxCoeff();
    const double tendon_ratio = r.tension_pole / r.tendon_poles.maxCoeff();
    // The tendon law's ratio is never the smaller (diag(p_j / K_j) <= max p K^-1),
    // so the joint law's decides the flag; they are equal when every p_j is.
    EXPECT_LE(joint_ratio, tendon_ratio * (1 + 1e-12)) << poles.transpose();
    t.loop_separation = 0.99 * joint_ratio;
    EXPECT_EQ(warnings_r2(t), 0u) << poles.transpose();
    t.loop_separation = 1.01 * joint_ratio;
    EXPECT_EQ(warnings_r2(t), bit(GainWarning::torque_loop_not_faster)) << poles.transpose();
    t.loop_separation = 1.01 * tendon_ratio;
    EXPECT_EQ(warnings_r2(t), bit(GainWarning::torque_loop_not_faster)) << poles.transpose();
  }
}

TEST(GainWarnings, NearMechanicalPoleFiresExactlyBeyondTheMargin) {
  const double mech = r2_actuator<double>().mechanical_pole;
  // The fastest force loop: a torque-loop mode, then the internal loop.
  for (const double internal : {0.0, 2000.0}) {
    auto t = quiet(Eigen::Vector3d(4, 3, 2));
    t.internal_pole = internal;
    const Reference r = reference_r2(t);
    if (internal > 0) {
      ASSERT_GT(r.internal_pole, r.torque_poles.maxCoeff());
    }
    const double fastest = r.fastest_force();
    t.mechanical_margin = 0.99 * mech / fastest;  // mech / margin = fastest / 0.99
    EXPECT_EQ(warnings_r2(t), 0u) << internal;
    t.mechanical_margin = 1.01 * mech / fastest;
    EXPECT_EQ(warnings_r2(t), bit(GainWarning::near_mechanical_pole)) << internal;
  }
}

TEST(GainWarnings, NearElectricalPoleFiresExactlyBeyondTheMarginAndOnlyWhenGiven) {
  auto t = quiet(Eigen::Vector3d(4, 3, 2));
  t.mechanical_margin = 2;
  const Reference r = reference_r2(t);
  const double fastest = r.fastest_force();
  auto a = r2_actuator<double>();
  a.mechanical_pole = 1e12;  // out of the way
  a.electrical_pole = 2 * fastest * 1.01;
  EXPECT_EQ(warnings_r2(t, a), 0u);
  a.electrical_pole = 2 * fastest * 0.99;
  EXPECT_EQ(warnings_r2(t, a), bit(GainWarning::near_electrical_pole));
  a.electrical_pole = 0;  // unknown: not checked
  EXPECT_EQ(warnings_r2(t, a), 0u);
}

TEST(GainWarnings, TooFastForSamplingFiresExactlyBeyondTheLargestPoleTimesDt) {
  // A force pole is the fastest at k_t = 7e4 N/m; at k_t = 10 N/m every
  // force loop is slower than the joints' own poles, which then decide.
  for (const double kt : {7.0e4, 10.0}) {
    auto t = quiet(Eigen::Vector3d(4, 3, 2));
    t.max_pole_dt = 0.25;
    const Reference r = reference(tendon::presets::r2_index<double>()->R(), r2_stiffness<double>(),
                                  r2_actuator<double>().dc_gain, kt, t.joint_poles, 0.0, 0.0);
    if (kt < 100) {
      ASSERT_LT(r.fastest_force(), r.joint_poles.maxCoeff());
    }
    const double fastest = r.fastest();
    t.sample_rate = 1.01 * fastest / 0.25;
    EXPECT_EQ(warnings_r2(t, r2_actuator<double>(), kt), 0u) << kt;
    t.sample_rate = 0.99 * fastest / 0.25;
    EXPECT_EQ(warnings_r2(t, r2_actuator<double>(), kt), bit(GainWarning::too_fast_for_sampling)) << kt;
  }
}

TEST(GainWarnings, EveryWarningHasItsOwnBitAndName) {
  std::set<std::string> names;
  unsigned all = 0;
  for (const GainWarning w : tendon::kGainWarnings) {
    const unsigned b = bit(w);
    EXPECT_EQ(b & (b - 1), 0u) << to_string(w);  // one bit
    EXPECT_EQ(all & b, 0u) << to_string(w);
    all |= b;
    EXPECT_TRUE(names.insert(to_string(w)).second) << to_string(w);
    EXPECT_TRUE(has_warning(b, w));
    EXPECT_FALSE(has_warning(~b, w));
  }
  EXPECT_EQ(all, 15u);
}

// ---------------------------------------------------------------- bad input

struct Inputs {
  ActuatorModel<double> a = r2_actuator<double>();
  Eigen::Vector3d K = r2_stiffness<double>();
  GainTargets<3, double> t = tendon::every_joint_at<3>(4.0);
};

GainDesign<3, double> sentinel() {
  GainDesign<3, double> d;
  d.joint.kp.setConstant(-7);
  d.joint.kp_internal = -7;
  d.joint.kd = -7;
  d.tendon.kp = -7;
  d.tendon.kd = -7;
  d.joint_space_poles.setConstant(-7);
  d.tendon_space_poles.setConstant(-7);
  d.torque_loop_poles.setConstant(-7);
  d.internal_pole = -7;
  d.tension_pole = -7;
  d.warnings = 0xdeadu;
  return d;
}

bool same(const GainDesign<3, double>& x, const GainDesign<3, double>& y) {
  return x.joint.kp == y.joint.kp && x.joint.kp_internal == y.joint.kp_internal && x.joint.kd == y.joint.kd &&
         x.tendon.kp == y.tendon.kp && x.tendon.kd == y.tendon.kd && x.joint_space_poles == y.joint_space_poles &&
         x.tendon_space_poles == y.tendon_space_poles && x.torque_loop_poles == y.torque_loop_poles &&
         x.internal_pole == y.internal_pole && x.tension_pole == y.tension_pole && x.warnings == y.warnings;
}

TEST(GainDesignBadInput, EachBadInputReturnsItsStatusAndLeavesTheOutputUntouched) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  using Edit = std::function<void(Inputs&)>;
  const std::vector<std::pair<GainDesignStatus, Edit>> cases = {
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.a.dc_gain = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.a.mechanical_pole = inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.a.electrical_pole = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.a.tendon_stiffness = -inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.K(2) = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.joint_poles(1) = inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.internal_pole = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.kd = inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.sample_rate = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.loop_separation = inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.mechanical_margin = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.max_pole_dt = inf; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.max_pole_dt = nan, i.a.dc_gain = -1; }},  // first wins
      {GainDesignStatus::dc_gain_not_positive, [&](Inputs& i) { i.a.dc_gain = 0; }},
      {GainDesignStatus::dc_gain_not_positive, [&](Inputs& i) { i.a.dc_gain = -1e-3, i.K(0) = 0; }},
      {GainDesignStatus::tendon_stiffness_not_positive, [&](Inputs& i) { i.a.tendon_stiffness = 0; }},
      {GainDesignStatus::mechanical_pole_not_positive, [&](Inputs& i) { i.a.mechanical_pole = 0; }},
      {GainDesignStatus::mechanical_pole_not_positive, [&](Inputs& i) { i.a.mechanical_pole = -341; }},
      {GainDesignStatus::electrical_pole_negative, [&](Inputs& i) { i.a.electrical_pole = -1; }},
      {GainDesignStatus::stiffness_not_positive, [&](Inputs& i) { i.K(1) = 0; }},
      {GainDesignStatus::stiffness_not_positive, [&](Inputs& i) { i.K(2) = -0.2; }},
      {GainDesignStatus::pole_not_positive, [&](Inputs& i) { i.t.joint_poles(0) = 0; }},
      {GainDesignStatus::pole_not_positive, [&](Inputs& i) { i.t.joint_poles(2) = -4; }},
      {GainDesignStatus::pole_not_positive, [&](Inputs& i) { i.t = GainTargets<3, double>{}; }},  // defaults
      {GainDesignStatus::internal_pole_negative, [&](Inputs& i) { i.t.internal_pole = -1; }},
      {GainDesignStatus::kd_negative, [&](Inputs& i) { i.t.kd = -1; }},
      {GainDesignStatus::sample_rate_not_positive, [&](Inputs& i) { i.t.sample_rate = 0; }},
      {GainDesignStatus::sample_rate_not_positive, [&](Inputs& i) { i.t.sample_rate = -1000; }},
      {GainDesignStatus::margin_not_positive, [&](Inputs& i) { i.t.loop_separation = 0; }},
      {GainDesignStatus::margin_not_positive, [&](Inputs& i) { i.t.mechanical_margin = -2; }},
      {GainDesignStatus::margin_not_positive, [&](Inputs& i) { i.t.max_pole_dt = 0; }},
      {GainDesignStatus::margin_not_positive, [&](Inputs& i) { i.t.integrator_separation = 0; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.integrator_torque = nan; }},
      {GainDesignStatus::not_finite, [&](Inputs& i) { i.t.integrator_separation = inf; }},
      {GainDesignStatus::integrator_torque_negative, [&](Inputs& i) { i.t.integrator_torque = -0.01; }},
      // Valid inputs whose design overflows double: k_pj = 1e300 b / 1e-300.
      {GainDesignStatus::out_of_range, [&](Inputs& i) { i.t.joint_poles(0) = 1e300, i.K(0) = 1e-300; }},
      {GainDesignStatus::out_of_range, [&](Inputs& i) { i.a.dc_gain = 1e-320; }},  // G(0)^-1 = inf
  };
  const auto map = tendon::presets::r2_index<double>();
  for (std::size_t k = 0; k < cases.size(); ++k) {
    Inputs in;
    cases[k].second(in);
    auto out = sentinel();
    EXPECT_EQ(tendon::design_gains(*map, in.a, in.K, in.t, out), cases[k].first)
        << "case " << k << ": expected " << to_string(cases[k].first);
    EXPECT_TRUE(same(out, sentinel())) << "case " << k << " wrote its output";
  }
  // And the unedited inputs are good.
  Inputs in;
  auto out = sentinel();
  EXPECT_EQ(tendon::design_gains(*map, in.a, in.K, in.t, out), GainDesignStatus::ok);
  EXPECT_FALSE(same(out, sentinel()));
}

TEST(GainDesignBadInput, EveryStatusHasItsOwnName) {
  std::set<std::string> names;
  for (int s = 0; s <= static_cast<int>(GainDesignStatus::out_of_range); ++s)
    EXPECT_TRUE(names.insert(to_string(static_cast<GainDesignStatus>(s))).second) << s;
  EXPECT_EQ(names.count("unknown"), 0u);
}

// ---------------------------------------------------------------- no heap

template <int N, class S>
void expect_no_allocation() {
  auto rng = tendon_test::make_rng(0xa110c + std::uint64_t(N));
  const auto rm = tendon_test::random_map<N, S>(rng);
  const auto map = tendon::TendonMap<N, S>::create(rm.R);
  ASSERT_TRUE(map.has_value());
  ActuatorModel<S> a;
  a.dc_gain = S(3e-3);
  a.mechanical_pole = S(341);
  a.electrical_pole = S(13000);
  a.tendon_stiffness = S(7e4);
  const Eigen::Matrix<S, N, 1> K = Eigen::Matrix<S, N, 1>::Constant(S(0.2));
  const auto t = tendon::every_joint_at<N>(S(4));
  GainDesign<N, S> d;
  GainDesignStatus st = GainDesignStatus::not_finite;
  TENDON_EXPECT_NO_ALLOCATION(st = tendon::design_gains(*map, a, K, t, d));
  EXPECT_EQ(st, GainDesignStatus::ok);
}

TEST(GainDesignAllocation, DesignGainsAllocatesNothing) {
  expect_no_allocation<1, double>();
  expect_no_allocation<3, double>();
  expect_no_allocation<3, float>();
  expect_no_allocation<6, double>();
  expect_no_allocation<6, float>();
}

// ---------------------------------------------------------------- closed loop

TEST(GainDesignClosedLoop, R2AtFourRadPerSecondFollowsTheFirstOrderResponseOf35) {
  // The designed gains on the simulated R2 finger (ideal sensors), a small
  // step on every joint; each joint against q_d (1 - exp(-p_j t)).
  const auto s =
      tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::every_joint_pole, 4.0, true);
  GainDesign<3, double> d;
  ASSERT_EQ(
      tendon::design_gains(s.map, r2_actuator<double>(), r2_stiffness<double>(), tendon::every_joint_at<3>(4.0), d),
      GainDesignStatus::ok);
  auto config = s.joint_config;
  config.gains = d.joint;
  auto controller = tendon::experiments::JointController::create(s.tda, config);
  ASSERT_TRUE(controller.has_value());
  tendon::sim::Plant<3> plant(s.plant);
  tendon::experiments::preload(plant, s);
  const Eigen::Vector3d q0 = plant.state().q;
  const Eigen::Vector3d target = Eigen::Vector3d(2.0, 5.0, 5.0) * (M_PI / 180.0);
  tendon::sim::LoopConfig lc;
  lc.rate_hz = 1000.0;
  lc.duration = 1.5;  // six time constants
  double worst = 0.0;
  Eigen::Vector3d at_tau = Eigen::Vector3d::Zero();  // q at t = 1 / p_j
  auto reference_of_tick = [&](std::int64_t, double) {
    tendon::experiments::JointController::Reference ref;
    ref.mode = tendon::ControlMode::stiffness;
    ref.q_d = target;
    return ref;
  };
  auto log_tick = [&](std::int64_t k, double t, const tendon::sim::Plant<3>& p,
                      const tendon::experiments::JointController::Input&,
                      const tendon::experiments::JointController::Output&, tendon::ControlStatus status) {
    EXPECT_EQ(status, tendon::ControlStatus::ok) << "tick " << k;
    const double tt = t + 1.0 / lc.rate_hz;  // the state after the tick's period
    for (int j = 0; j < 3; ++j) {
      const double want = target(j) + (q0(j) - target(j)) * std::exp(-d.joint_space_poles(j) * tt);
      worst = std::max(worst, std::abs(p.state().q(j) - want) / target.cwiseAbs().maxCoeff());
      if (k + 1 == std::int64_t(std::lround(lc.rate_hz / d.joint_space_poles(j)))) at_tau(j) = p.state().q(j);
    }
  };
  tendon::sim::run_simulated(plant, *controller, lc, reference_of_tick, log_tick);
  // The analysis neglects the motor dynamics and the finger's inertia; the
  // plant has both. test_closed_loop allows 8% of the step for this design
  // on the 90 deg step; the step here is small, the same bound holds.
  EXPECT_LT(worst, 0.08);
  for (int j = 0; j < 3; ++j)
    EXPECT_NEAR((at_tau(j) - q0(j)) / (target(j) - q0(j)), 1.0 - std::exp(-1.0), 0.06) << "joint " << j;
  RecordProperty("worst_deviation_of_step", std::to_string(worst));
}

}  // namespace

namespace {

// The stiffness integrator: k_i = min_j p_j K_j / separation, the limit the
// torque asked for, the response poles those of (35); each joint's stated
// rate the slower root of s^2 + p_j s + p_j k_i / K_j, here from the
// eigenvalues of its companion matrix (a dynamic, non-symmetric solver).
// No torque asked: no integrator.
TEST(GainDesign, IntegratorPolesAreTheSlowerRootsOfEachJointsLoop) {
  const auto map = tendon::presets::r2_index<double>();
  const ActuatorModel<double> a = r2_actuator<double>();
  const Eigen::Vector3d K(0.3, 0.2, 0.2);
  for (double separation : {4.0, 8.0, 2.0}) {
    GainTargets<3, double> t;
    t.joint_poles << 6.0, 4.0, 3.0;
    t.integrator_torque = 0.03;
    t.integrator_separation = separation;
    GainDesign<3, double> d;
    ASSERT_EQ(tendon::design_gains(*map, a, K, t, d), GainDesignStatus::ok);
    double ki = 1e300;
    for (int j = 0; j < 3; ++j) ki = std::min(ki, t.joint_poles(j) * K(j) / separation);
    EXPECT_NEAR(d.stiffness.ki, ki, 1e-12 * ki);
    EXPECT_EQ(d.stiffness.integrator_limit, 0.03);
    EXPECT_LT((d.stiffness.response_pole - d.joint_space_poles).norm(), 1e-12);
    EXPECT_LT((d.stiffness.k - K).norm(), 1e-15);
    for (int j = 0; j < 3; ++j) {
      const double p = d.joint_space_poles(j);
      Eigen::Matrix2d companion;
      companion << 0.0, 1.0, -p * ki / K(j), -p;
      const Eigen::Vector2cd roots = Eigen::EigenSolver<Eigen::Matrix2d>(companion).eigenvalues();
      const double slower = std::min(-roots(0).real(), -roots(1).real());
      EXPECT_NEAR(d.integrator_poles(j), slower, 1e-9 * p) << "joint " << j << ", separation " << separation;
      EXPECT_LE(ki / K(j), p / separation * (1 + 1e-12));
    }
  }
  GainTargets<3, double> none;
  none.joint_poles.setConstant(4.0);
  GainDesign<3, double> d;
  ASSERT_EQ(tendon::design_gains(*map, a, K, none, d), GainDesignStatus::ok);
  EXPECT_EQ(d.stiffness.ki, 0.0);
  EXPECT_EQ(d.stiffness.integrator_limit, 0.0);
  EXPECT_EQ(d.stiffness.response_pole.maxCoeff(), 0.0);
  EXPECT_EQ(d.integrator_poles.maxCoeff(), 0.0);
}

}  // namespace
