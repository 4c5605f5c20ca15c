// Finger files: the shipped R2 file is the simulated R2 finger the
// experiments ran on before finger files existed (sim::r2_index_plant_config
// and the experiments' limits, stiffness and step), and a file's missing
// keys take the documented defaults.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <tendon/sim/plant_config.hpp>

#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/finger_file.hpp>

namespace {

using tendon::experiments::FingerSpec;

void expect_rel(double got, double want, double tol, const std::string& what) {
  EXPECT_LE(std::abs(got - want), tol * std::abs(want)) << what << ": " << got << " against " << want;
}

template <class A, class B>
void expect_vec(const A& got, const B& want, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (Eigen::Index i = 0; i < got.size(); ++i) expect_rel(got(i), want(i), tol, what + "[" + std::to_string(i) + "]");
}

void expect_same_plant(const tendon::sim::PlantConfig<3>& got, const tendon::sim::PlantConfig<3>& want) {
  EXPECT_EQ(got.R, want.R);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& a = got.motors[i];
    const auto& b = want.motors[i];
    const std::string m = "motor " + std::to_string(i) + " ";
    expect_rel(a.resistance, b.resistance, 0, m + "resistance");
    expect_rel(a.inductance, b.inductance, 0, m + "inductance");
    expect_rel(a.torque_constant, b.torque_constant, 0, m + "torque_constant");
    expect_rel(a.back_emf_constant, b.back_emf_constant, 0, m + "back_emf_constant");
    expect_rel(a.rotor_inertia, b.rotor_inertia, 0, m + "rotor_inertia");
    expect_rel(a.gear_inertia, b.gear_inertia, 0, m + "gear_inertia");
    expect_rel(a.viscous_friction, b.viscous_friction, 0, m + "viscous_friction");
    expect_rel(a.gear_ratio, b.gear_ratio, 0, m + "gear_ratio");
    expect_rel(a.screw_lead, b.screw_lead, 0, m + "screw_lead");
    expect_rel(a.rated_voltage, b.rated_voltage, 0, m + "rated_voltage");
    expect_rel(a.current_limit, b.current_limit, 1e-15, m + "current_limit");
  }
  expect_vec(got.tendon_stiffness, want.tendon_stiffness, 0, "tendon_stiffness");
  expect_vec(got.tendon_damping, want.tendon_damping, 0, "tendon_damping");
  expect_vec(got.joint_inertia, want.joint_inertia, 0, "joint_inertia");
  expect_vec(got.joint_damping, want.joint_damping, 0, "joint_damping");
  expect_vec(got.q_min, want.q_min, 1e-15, "q_min");
  expect_vec(got.q_max, want.q_max, 1e-15, "q_max");
  expect_vec(got.limit_stiffness, want.limit_stiffness, 0, "limit_stiffness");
  expect_vec(got.limit_damping, want.limit_damping, 0, "limit_damping");
  EXPECT_EQ(got.surface.enabled, want.surface.enabled);
  expect_vec(got.surface.normal, want.surface.normal, 0, "surface.normal");
  EXPECT_EQ(got.surface.offset, want.surface.offset);
  EXPECT_EQ(got.surface.stiffness, want.surface.stiffness);
  EXPECT_EQ(got.surface.damping, want.surface.damping);
  const auto& s = got.sensors;
  const auto& t = want.sensors;
  expect_vec(s.tension.noise_stddev, t.tension.noise_stddev, 0, "tension noise");
  expect_vec(s.tension.bias, t.tension.bias, 0, "tension bias");
  expect_vec(s.tension.resolution, t.tension.resolution, 0, "tension resolution");
  EXPECT_EQ(s.tension_full_scale, t.tension_full_scale);
  expect_vec(s.actuator_position.resolution, t.actuator_position.resolution, 1e-15, "encoder resolution");
  expect_vec(s.actuator_position.noise_stddev, t.actuator_position.noise_stddev, 0, "encoder noise");
  expect_vec(s.actuator_velocity.noise_stddev, t.actuator_velocity.noise_stddev, 0, "velocity noise");
  expect_vec(s.joint_angle.noise_stddev, t.joint_angle.noise_stddev, 0, "joint noise");
  expect_vec(s.joint_angle.resolution, t.joint_angle.resolution, 1e-15, "joint resolution");
  EXPECT_EQ(s.velocity_from_position, t.velocity_from_position);
  EXPECT_EQ(got.seed, want.seed);
  EXPECT_EQ(got.max_substep, want.max_substep);
}

// load_setup: one call from the file to what a C++ loop needs, checked
// against the file read by hand and the gain design run by hand.
TEST(FingerFile, LoadSetupGivesThePlantMapLimitsAndDesignedGainsInOneCall) {
  const std::string path = std::string(TENDON_SOURCE_DIR) + "/fingers/examples/two-joint.json";
  const auto s = tendon::experiments::load_setup<2>(path);
  const FingerSpec f = tendon::experiments::load_finger(path);
  EXPECT_TRUE(s.map.R().isApprox(Eigen::Matrix<double, 2, 3>(f.R)));
  EXPECT_EQ(s.tda.limits().f_min, f.f_min);
  EXPECT_EQ(s.tda.limits().f_max, f.f_max);
  EXPECT_TRUE(s.plant.tendon_stiffness.isApprox(Eigen::Vector3d(f.tendon_stiffness)));
  EXPECT_TRUE(s.joint_config.stiffness.k.isApprox(Eigen::Vector2d(f.stiffness)));
  // The file's targets (every joint at 5 rad/s), designed as tune designs them.
  const tendon::experiments::DesignResult d =
      tendon::experiments::design_gains(tendon::experiments::design_input(f, 1000.0));
  ASSERT_EQ(d.status, "ok");
  EXPECT_TRUE(s.joint_config.gains.kp.isApprox(Eigen::Vector2d(d.joint_kp)));
  EXPECT_DOUBLE_EQ(s.tendon_config.gains.kp, d.tendon_kp);
  EXPECT_GT(s.joint_config.floor.motor_dc_gain, 0.0);  // the floor is on
  EXPECT_EQ(s.tendon_config.floor.offset, s.joint_config.floor.offset);
  // Both configurations are ones create() takes.
  EXPECT_TRUE(tendon::JointSpaceController<2>::create(s.tda, s.joint_config));
  EXPECT_TRUE(tendon::TendonSpaceController<2>::create(s.tda, s.tendon_config));
  try {
    (void)tendon::experiments::load_setup<3>(path);
    ADD_FAILURE() << "a 2-joint finger was loaded as a 3-joint one";
  } catch (const tendon::experiments::Error& e) {
    EXPECT_NE(std::string(e.what()).find("the finger has 2 joints"), std::string::npos) << e.what();
  }
}

TEST(FingerFile, BuiltInIsTheSimulatedR2Finger) {
  const FingerSpec& f = tendon::experiments::builtin_finger();
  ASSERT_EQ(f.n(), 3);
  EXPECT_EQ(f.name, "r2-index");
  EXPECT_TRUE(f.defaulted.empty());
  EXPECT_TRUE(f.warnings.empty()) << f.warnings.front();
  expect_same_plant(tendon::experiments::plant_config<3>(f, false), tendon::sim::r2_index_plant_config());
  // The paper's limits (section 5.2), step (sections 8.1-8.2) and Table 1's stiffness.
  EXPECT_EQ(f.f_min, 8.9);
  EXPECT_EQ(f.f_max, 178.0);
  expect_vec(f.step_deg, Eigen::Vector3d(0.0, 45.0, 90.0), 0, "step target");
  expect_vec(f.stiffness, Eigen::Vector3d(0.3, 0.2, 0.2), 0, "stiffness");
  EXPECT_FALSE(f.gains.given);
}

TEST(FingerFile, ShippedFileIsTheBuiltInOne) {
  std::ifstream in(TENDON_SOURCE_DIR "/fingers/r2-index.json");
  ASSERT_TRUE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const FingerSpec f = tendon::experiments::parse_finger(ss.str(), "r2-index.json", nullptr);
  // Every key is given but gains, which the built-in finger has not either.
  EXPECT_EQ(f.defaulted, std::vector<std::string>{"gains"});
  expect_same_plant(tendon::experiments::plant_config<3>(f, false),
                    tendon::experiments::plant_config<3>(tendon::experiments::builtin_finger(), false));
}

TEST(FingerFile, MissingKeysTakeR2sProximalJointAndFirstTendon) {
  const std::string text = R"({
    // two joints, radii in metres
    "R": [[0.008, -0.008, 0.0], [0.0, 0.006, -0.006]], "f_min": 5, "f_max": 100, "stiffness": [0.2, 0.12],
    "actuators": {"rated_voltage": 12},
    "finger": {"inertia": [2e-4, 1e-4]}
  })";
  const FingerSpec f = tendon::experiments::parse_finger(text, "two.json", nullptr);
  const FingerSpec& r2 = tendon::experiments::builtin_finger();
  ASSERT_EQ(f.n(), 2);
  EXPECT_EQ(f.name, "two");
  ASSERT_EQ(f.actuators.size(), 3u);
  for (const auto& m : f.actuators) {
    EXPECT_EQ(m.rated_voltage, 12.0);
    EXPECT_EQ(m.resistance, r2.actuators[0].resistance);
    EXPECT_EQ(m.current_limit, r2.actuators[0].current_limit);
  }
  EXPECT_EQ(f.inertia(0), 2e-4);
  EXPECT_EQ(f.damping(0), r2.damping(1));
  EXPECT_EQ(f.damping(1), r2.damping(1));
  EXPECT_EQ(f.q_max_deg(0), r2.q_max_deg(1));
  EXPECT_EQ(f.step_deg(1), r2.step_deg(1));
  EXPECT_EQ(f.surface_normal(0), r2.surface_normal(1));
  EXPECT_EQ(f.tendon_stiffness.size(), 3);
  EXPECT_EQ(f.tendon_stiffness(2), r2.tendon_stiffness(0));
  const auto has = [&](const std::string& k) {
    return std::find(f.defaulted.begin(), f.defaulted.end(), k) != f.defaulted.end();
  };
  EXPECT_TRUE(has("actuators.resistance"));
  EXPECT_FALSE(has("actuators.rated_voltage"));
  EXPECT_TRUE(has("finger.damping"));
  EXPECT_FALSE(has("finger.inertia"));
  EXPECT_TRUE(has("tendons"));
  EXPECT_TRUE(has("sensors"));  // a block left out is named once
  EXPECT_FALSE(has("sensors.joint_noise"));
  EXPECT_TRUE(has("gains"));
  EXPECT_TRUE(f.warnings.empty());
}

TEST(FingerFile, ErrorsNameTheFileAndTheKeyPath) {
  const std::string base = R"("R": [[0.008, -0.008, 0.0], [0.0, 0.006, -0.006]], "f_min": 5, "f_max": 100)";
  try {
    tendon::experiments::parse_finger(
        "{" + base + R"(, "stiffness": [0.2, 0.12], "actuators": [{}, {}, {"inductance": "x"}]})", "f.json", nullptr);
    FAIL() << "accepted a string inductance";
  } catch (const tendon::experiments::Error& e) {
    EXPECT_STREQ(e.what(), "f.json: actuators[2].inductance: expected a number, got a string");
  }
}

TEST(FingerFile, TemplatesParseWithoutDefaultsOrWarnings) {
  for (int n = 1; n <= tendon::experiments::kMaxJoints; ++n) {
    const FingerSpec f = tendon::experiments::parse_finger(tendon::experiments::finger_template(n), "t.json", nullptr);
    EXPECT_EQ(f.n(), n);
    EXPECT_TRUE(f.warnings.empty()) << n << ": " << f.warnings.front();
    EXPECT_TRUE(f.gains.given);
  }
}

FingerSpec example(const std::string& name) {
  const std::string path = TENDON_SOURCE_DIR "/fingers/examples/" + name + ".json";
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::stringstream ss;
  ss << in.rdbuf();
  return tendon::experiments::parse_finger(ss.str(), path, nullptr);
}

// The joint-space step on fingers of our own design (not R2) follows (35)
// with the poles their files ask for: joint j goes as q_j = target_j (1 -
// exp(-p_j t)), decoupled. The reference is the file's targets, not the
// program's design.
TEST(FingerClosedLoop, JointSpaceStepFollowsTheFilesPoles) {
  for (const char* name : {"two-joint", "thumb"}) {
    tendon::experiments::StepSettings s;
    s.finger = example(name);
    s.law = tendon::experiments::Law::joint_space;
    s.ideal_sensors = true;
    const tendon::experiments::StepRun r = tendon::experiments::run_step(s);
    const int n = s.finger.n();
    const double half = r.settings.duration / 2.0;
    for (int j = 0; j < n; ++j) {
      const double target = r.settings.target(j);
      const double p = s.finger.gains.joint_poles(j);
      double sum = 0.0;
      int count = 0;
      for (const tendon::experiments::StepRow& row : r.rows) {
        if (row.t >= half) break;
        const double e = row.q(j) - target * (1.0 - std::exp(-p * row.t));
        sum += e * e;
        ++count;
      }
      const double rms = std::sqrt(sum / count) / std::abs(target);
      EXPECT_LT(rms, 0.05) << name << " joint " << j << ": rms error " << rms << " of the step";
      RecordProperty(std::string(name) + "_rms_" + std::to_string(j), std::to_string(rms));
    }
    for (const tendon::experiments::StepRow& row : r.rows) {
      ASSERT_LE(row.f.maxCoeff(), r.settings.f_max) << name << " t = " << row.t;
      ASSERT_GE(row.f.minCoeff(), r.settings.f_min) << name << " t = " << row.t;  // the tension floor
    }
  }
}

// The tension floor on the same fingers under the tendon-space law: the
// true tensions stay within [f_min, f_max] through the step, and without
// the floor they dip below f_min.
TEST(FingerClosedLoop, TendonSpaceStepKeepsTheFloor) {
  for (const char* name : {"two-joint", "thumb"}) {
    tendon::experiments::StepSettings s;
    s.finger = example(name);
    s.law = tendon::experiments::Law::tendon_space;
    s.ideal_sensors = true;
    for (bool floor : {true, false}) {
      s.floor = floor;
      const tendon::experiments::StepRun r = tendon::experiments::run_step(s);
      double lowest = 1e300;
      for (const tendon::experiments::StepRow& row : r.rows) {
        ASSERT_LE(row.f.maxCoeff(), r.settings.f_max) << name << " t = " << row.t;
        lowest = std::min(lowest, row.f.minCoeff());
      }
      if (floor) {
        EXPECT_GE(lowest, r.settings.f_min) << name;
      } else {
        EXPECT_LT(lowest, r.settings.f_min) << name;
      }
    }
  }
}

// The torque ramp of section 8.3 on the same fingers, on their files'
// surfaces: the ramped joint's torque follows the scaled solution alpha *
// reference, saturation begins where the TDA alone says, the other joints
// carry no torque to speak of, and the tensions stay within the limits.
TEST(FingerClosedLoop, TorqueRampScalesOnTheFilesFingers) {
  for (const char* name : {"two-joint", "thumb"}) {
    tendon::experiments::RampSettings s;
    s.finger = example(name);
    s.ideal_sensors = true;
    const tendon::experiments::RampRun r = tendon::experiments::run_torque_ramp(s);
    const tendon::experiments::RampReport& rep = r.report;
    // Neither file has a torque_ramp: the joint with the largest surface
    // normal is ramped (two-joint: proximal, thumb: cmc-flexion).
    EXPECT_EQ(rep.joint, std::string(name) == "thumb" ? 1 : 0) << name;
    EXPECT_DOUBLE_EQ(rep.f_min, s.finger.f_min) << name;
    ASSERT_GT(rep.saturation_reference_torque_predicted, 0.0) << name;
    // The default peak is 4/3 of the onset.
    EXPECT_NEAR(rep.peak, rep.saturation_reference_torque_predicted * 4.0 / 3.0, 1e-3 * rep.peak) << name;
    // Saturation begins where the controller's TDA (at f_min plus the tension
    // floor's offset) says, under 5% from where f_min itself puts it.
    EXPECT_NEAR(rep.saturation_reference_torque, rep.saturation_reference_torque_planned, 0.04 * rep.peak) << name;
    EXPECT_GT(rep.saturation_reference_torque, 0.95 * rep.saturation_reference_torque_predicted) << name;
    double unramped = 0.0;  // the largest torque of a joint not ramped after the first second
    for (const tendon::experiments::RampRow& row : r.rows) {
      // Ideal sensors: the readings are the true tensions (the tension floor).
      ASSERT_GE(row.f.minCoeff(), rep.f_min) << name << " t = " << row.t;
      ASSERT_LE(row.f.maxCoeff(), rep.f_max + 1.0) << name << " t = " << row.t;
      if (row.t < 1.0) continue;  // pressing into the surface, as on R2
      ASSERT_NEAR(row.tau(rep.joint), row.alpha * row.tau_ref(rep.joint), 0.05 * rep.peak) << name << " t = " << row.t;
      for (int j = 0; j < s.finger.n(); ++j)
        if (j != rep.joint) unramped = std::max(unramped, std::abs(row.tau(j)));
    }
    EXPECT_LT(unramped, 0.05 * rep.peak) << name;
    RecordProperty(std::string(name) + "_unramped", std::to_string(unramped / rep.peak));
  }
}

// The torque ramp on a finger whose moment arms change with the pose: the
// controller follows the measured pose, and the torques it makes are R(q) f
// at the pose reached, which the constant arms at q = 0 would miss.
TEST(FingerClosedLoop, TorqueRampFollowsThePose) {
  tendon::experiments::RampSettings s;
  s.finger = example("pose-dependent");
  s.ideal_sensors = true;
  const tendon::experiments::RampRun r = tendon::experiments::run_torque_ramp(s);
  const tendon::experiments::RampReport& rep = r.report;
  ASSERT_GT(rep.saturation_reference_torque_planned, 0.0);
  // Saturation begins where the TDA at the pose reached says.
  EXPECT_NEAR(rep.saturation_reference_torque, rep.saturation_reference_torque_planned, 0.04 * rep.peak);
  double unramped = 0.0, off_at_zero = 0.0;
  for (const tendon::experiments::RampRow& row : r.rows) {
    ASSERT_GE(row.f.minCoeff(), rep.f_min - 1e-9) << "t = " << row.t;
    ASSERT_LE(row.f.maxCoeff(), rep.f_max + 1.0) << "t = " << row.t;
    if (row.t < 1.0) continue;
    // tau is R(q) f at the pose the tick read (row.q is a period later:
    // the arms change by at most 1e-6 N·m of torque over it); R(0) f would
    // be off by far more.
    EXPECT_NEAR(row.tau(rep.joint), row.alpha * row.tau_ref(rep.joint), 0.05 * rep.peak) << "t = " << row.t;
    EXPECT_LE((row.tau - s.finger.R_at(row.q) * row.f).cwiseAbs().maxCoeff(), 1e-6);
    off_at_zero = std::max(off_at_zero, (s.finger.R * row.f - row.tau).cwiseAbs().maxCoeff());
    for (int j = 0; j < s.finger.n(); ++j)
      if (j != rep.joint) unramped = std::max(unramped, std::abs(row.tau(j)));
  }
  EXPECT_LT(unramped, 0.05 * rep.peak);
  // The pose matters: R(0) f would show forty times the coupling.
  EXPECT_GT(off_at_zero, 10.0 * unramped);
}

}  // namespace
