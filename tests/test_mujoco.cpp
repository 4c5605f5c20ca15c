// MuJoCo as a second plant (tendon::mujoco): the pull-only tendon's tension
// as MuJoCo's own dynamics show it, and the closed loop on MuJoCo against
// the native plant (the twin, the serial chain, a user's model by --mjcf).
// Built only when MuJoCo is found.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tendon/mujoco/plant.hpp>
#include <tendon/sim/plant.hpp>

#include "alloc_probe.hpp"
#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/finger_file.hpp>
#include <tendon/experiments/plants.hpp>

namespace {

using tendon::experiments::Law;
using tendon::experiments::PlantKind;
using tendon::experiments::StepRun;
using tendon::experiments::StepSettings;

constexpr double kDeg = M_PI / 180.0;

const std::string kSource = TENDON_SOURCE_DIR;

// Largest differences of two runs of the same step, tick by tick.
struct Diff {
  double q_deg = 0, f = 0;
};
Diff diff(const StepRun& a, const StepRun& b) {
  EXPECT_EQ(a.rows.size(), b.rows.size());
  Diff d;
  for (std::size_t k = 0; k < std::min(a.rows.size(), b.rows.size()); ++k) {
    d.q_deg = std::max(d.q_deg, (a.rows[k].q - b.rows[k].q).cwiseAbs().maxCoeff() / kDeg);
    d.f = std::max(d.f, (a.rows[k].f - b.rows[k].f).cwiseAbs().maxCoeff());
    if (!std::isfinite(a.rows[k].q.sum() + b.rows[k].q.sum() + a.rows[k].f.sum() + b.rows[k].f.sum())) {
      d.q_deg = d.f = HUGE_VAL;
      break;
    }
  }
  return d;
}

StepSettings settings(Law law, PlantKind kind,
                      const tendon::experiments::FingerSpec& finger = tendon::experiments::builtin_finger()) {
  StepSettings s;
  s.law = law;
  s.finger = finger;
  s.ideal_sensors = true;
  s.plant.kind = kind;
  tendon::experiments::resolve_step_settings(s, "test");
  return s;
}

const tendon::experiments::FingerSpec& two_joint() {
  static const tendon::experiments::FingerSpec f =
      tendon::experiments::load_finger(kSource + "/fingers/examples/two-joint.json");
  return f;
}

// ---------------------------------------------------------------- the tendon in MuJoCo

// A twin of R2 at a state with every tendon either stretched or slack and
// moving, and what MuJoCo's own dynamics say each tendon pulls: on a motor
// slider, mass * acceleration = actuator force - damping * velocity -
// tension, so the tension is read from qacc, MuJoCo's result, not from the
// callback's arithmetic.
TEST(MujocoTendon, TautTensionIsTheNativeLawAndSlackIsExactlyZero) {
  tendon::sim::PlantConfig<3> c = tendon::sim::r2_index_plant_config();
  c.tendon_damping << 50.0, 80.0, 20.0, 50.0;
  auto engine = tendon::mujoco::generated_engine<3>(c, tendon::mujoco::twin_mjcf<3>(c), "twin", {});
  const mjModel* m = engine->model();
  mjData* d = engine->data();
  for (int t = 0; t < 4; ++t) {
    EXPECT_EQ(m->tendon_stiffness[t], 0.0) << "MuJoCo's two-sided spring must be off";
    EXPECT_EQ(m->tendon_damping[t], 0.0);
  }
  // Stretches (x - R^T q) of +1 mm, +0.2 mm, -0.5 mm (slack) and -0.05 mm
  // (slack, lengthening fast: a damper would pull here).
  tendon::sim::PlantEngine<3>::Motion s;
  s.q << 0.1, 0.3, -0.05;
  s.qdot << 0.2, -0.4, 0.8;
  const Eigen::Vector4d rq = c.R.transpose() * s.q, rqd = c.R.transpose() * s.qdot;
  const Eigen::Vector4d stretch(1e-3, 2e-4, -5e-4, -5e-5);
  s.x = rq + stretch;
  s.xdot = rqd + Eigen::Vector4d(0.01, -0.002, 0.03, 0.5);
  engine->set(s);  // mj_forward: qacc at this state, ctrl = 0
  const auto& b = engine->binding();
  for (int i = 0; i < 4; ++i) {
    const int dof = b.motor_dof[static_cast<std::size_t>(i)];
    const int a = b.actuator[static_cast<std::size_t>(i)];
    const double mass = tendon::sim::reflected_mass(c.motors[static_cast<std::size_t>(i)]);
    const double v = d->qvel[dof];
    const double pulled = d->actuator_force[a] - m->dof_damping[dof] * v - mass * d->qacc[dof];
    // The stretch and its rate from MuJoCo's own tendon length and velocity.
    const double len = d->ten_length[i], rate = d->ten_velocity[i];
    ASSERT_NEAR(len, stretch(i), 1e-12);
    if (stretch(i) > 0.0) {
      const double law = c.tendon_stiffness(i) * len + c.tendon_damping(i) * rate;
      ASSERT_GT(law, 1.0);
      EXPECT_NEAR(pulled, law, 1e-4 * law) << "tendon " << i;
    } else {
      // Nothing of the tendon reaches the slider's passive force: MuJoCo's
      // joint damping alone, bit for bit.
      EXPECT_EQ(d->qfrc_passive[dof], -m->dof_damping[dof] * v) << "tendon " << i;
      EXPECT_NEAR(pulled, 0.0, 1e-9 * mass * std::abs(d->qacc[dof]) + 1e-9) << "tendon " << i;
    }
  }
}

// The callback acts only on the models its engines registered: another
// model, even one built from the same MJCF text, keeps MuJoCo's physics.
TEST(MujocoTendon, OtherModelsAreLeftAlone) {
  tendon::sim::PlantConfig<3> c = tendon::sim::r2_index_plant_config();
  auto engine = tendon::mujoco::generated_engine<3>(c, tendon::mujoco::twin_mjcf<3>(c), "twin", {});
  mjModel* other = tendon::mujoco::detail::load_xml_text(tendon::mujoco::twin_mjcf<3>(c), "other");
  mjData* d = mj_makeData(other);
  const int slider = other->jnt_dofadr[mj_name2id(other, mjOBJ_JOINT, "m0")];
  d->qpos[other->jnt_qposadr[mj_name2id(other, mjOBJ_JOINT, "m0")]] = 1e-3;  // stretched
  mj_forward(other, d);
  EXPECT_EQ(d->qfrc_passive[slider], 0.0);
  mj_deleteData(d);
  mj_deleteModel(other);
}

// ---------------------------------------------------------------- closed loop: twin

TEST(MujocoTwin, AgreesWithTheNativePlantOnTheR2Step) {
  for (Law law : {Law::joint_space, Law::tendon_space}) {
    const StepRun native = tendon::experiments::run_step(settings(law, PlantKind::native));
    const StepRun twin = tendon::experiments::run_step(settings(law, PlantKind::mujoco));
    EXPECT_EQ(twin.report.plant, "mujoco");
    const Diff d = diff(native, twin);
    std::printf("[ twin/%s ] %.2e deg, %.2e N\n", tendon::experiments::law_name(law), d.q_deg, d.f);
    EXPECT_LE(d.q_deg, 0.01);
    EXPECT_LE(d.f, 0.05);
    // The step moved: a difference this small means something.
    EXPECT_GT(twin.rows[3999].q(2), 80.0 * kDeg);
  }
}

// compare_plants (the compare-plants command): the three plants in order,
// each difference the one measured here from separate runs of each plant.
TEST(MujocoPlant, ComparePlantsRunsEachPlantAndMeasuresItsDifference) {
  StepSettings s = settings(Law::joint_space, PlantKind::native);
  s.duration = 2.0;
  std::vector<PlantKind> announced;
  const tendon::experiments::PlantComparison c =
      tendon::experiments::compare_plants(s, [&](PlantKind k) { announced.push_back(k); });
  const std::vector<PlantKind> order = {PlantKind::native, PlantKind::mujoco, PlantKind::mujoco_serial};
  EXPECT_EQ(announced, order);
  ASSERT_EQ(c.plants.size(), 3u);
  const StepRun native = tendon::experiments::run_step(s);
  for (std::size_t p = 0; p < 3; ++p) {
    StepSettings own = s;
    own.plant.kind = order[p];
    const Diff d = diff(native, tendon::experiments::run_step(own));
    EXPECT_EQ(c.plants[p].run.report.plant, tendon::experiments::plant_kind_name(order[p]));
    EXPECT_DOUBLE_EQ(c.plants[p].max_angle_diff_deg, d.q_deg) << p;
    EXPECT_DOUBLE_EQ(c.plants[p].max_tension_diff_N, d.f) << p;
  }
  EXPECT_EQ(c.plants[0].max_angle_diff_deg, 0.0);
  // The serial chain's inertia couples the joints; the twin's does not.
  EXPECT_GT(c.plants[2].max_angle_diff_deg, c.plants[1].max_angle_diff_deg);
}

// MuJoCo's motors have no inductance; with the native plant's 100 times
// smaller the two agree ten times closer.
TEST(MujocoTwin, AgreesCloserWithTheInductanceMadeSmall) {
  for (const tendon::experiments::FingerSpec* finger : {&tendon::experiments::builtin_finger(), &two_joint()}) {
    StepSettings n = settings(Law::joint_space, PlantKind::native, *finger);
    for (auto& a : n.finger.actuators) a.inductance /= 100.0;
    StepSettings m = n;
    m.plant.kind = PlantKind::mujoco;
    const Diff d = diff(tendon::experiments::run_step(n), tendon::experiments::run_step(m));
    std::printf("[ twin, L/100, %s ] %.2e deg, %.2e N\n", finger->name.c_str(), d.q_deg, d.f);
    EXPECT_LE(d.q_deg, 1e-3);
    EXPECT_LE(d.f, 0.01);
  }
}

// A target 50 deg past the last joint's upper limit: the limit's spring and
// damper (the native law, applied in the callback) engage on both plants.
// On R2 the medial joint reaches its limit slowly; the two-joint finger's
// distal joint hits it at 250 deg/s, where the motors' current lagging the
// voltage by L / R in the native plant moves the impact by some 50 us
// (0.025 deg, 0.18 N); with the native inductance 100 times smaller the
// two agree as closely as on R2.
TEST(MujocoTwin, AgreesWithAJointLimitEngaged) {
  for (const tendon::experiments::FingerSpec* finger : {&tendon::experiments::builtin_finger(), &two_joint()}) {
    StepSettings n = settings(Law::joint_space, PlantKind::native, *finger);
    const Eigen::Index last = n.target.size() - 1;
    n.target(last) = (finger->q_max_deg(last) + 50.0) * kDeg;
    if (finger != &tendon::experiments::builtin_finger())
      for (auto& a : n.finger.actuators) a.inductance /= 100.0;
    StepSettings m = n;
    m.plant.kind = PlantKind::mujoco;
    m.plant.timestep = 0.25e-3;
    const StepRun rn = tendon::experiments::run_step(n), rm = tendon::experiments::run_step(m);
    const double q_max = finger->q_max_deg(last) * kDeg;
    double deepest = 0.0;
    for (const auto& r : rm.rows) deepest = std::max(deepest, r.q(last) - q_max);
    EXPECT_GT(deepest, 0.0) << "the limit was never engaged";
    const Diff d = diff(rn, rm);
    std::printf("[ twin, limit, %s ] %.2e deg, %.2e N (%.4f deg into the limit)\n", finger->name.c_str(), d.q_deg, d.f,
                deepest / kDeg);
    EXPECT_LE(d.q_deg, 0.01);
    EXPECT_LE(d.f, 0.1);
    // At MuJoCo's default 1 ms the engine takes 0.1 ms steps near the limit
    // on its own (Options::contact_timestep): the same agreement.
    m.plant.timestep = 1e-3;
    const Diff d1 = diff(rn, tendon::experiments::run_step(m));
    std::printf("[ twin, limit, 1 ms, %s ] %.2e deg, %.2e N\n", finger->name.c_str(), d1.q_deg, d1.f);
    EXPECT_LE(d1.q_deg, 0.01);
    EXPECT_LE(d1.f, 0.1);
  }
}

TEST(MujocoTwin, AgreesOnTheTwoJointFinger) {
  const StepRun native = tendon::experiments::run_step(settings(Law::joint_space, PlantKind::native, two_joint()));
  const StepRun twin = tendon::experiments::run_step(settings(Law::joint_space, PlantKind::mujoco, two_joint()));
  const Diff d = diff(native, twin);
  std::printf("[ twin, two-joint ] %.2e deg, %.2e N\n", d.q_deg, d.f);
  EXPECT_LE(d.q_deg, 0.01);
  EXPECT_LE(d.f, 0.05);
}

TEST(MujocoTwin, RerunsAndCopiesAreBitIdentical) {
  const StepSettings s = settings(Law::joint_space, PlantKind::mujoco_serial);
  const StepRun a = tendon::experiments::run_step(s), b = tendon::experiments::run_step(s);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    ASSERT_EQ(a.rows[k].q, b.rows[k].q) << "tick " << k;
    ASSERT_EQ(a.rows[k].f, b.rows[k].f) << "tick " << k;
  }
  // A copied plant (its MuJoCo model and data cloned) goes on as the
  // original does.
  tendon::sim::PlantConfig<3> c = tendon::sim::r2_index_plant_config();
  c.engine = tendon::mujoco::twin_factory<3>();
  tendon::sim::Plant<3> p(c);
  const Eigen::Vector4d u(3.0, -1.0, 2.0, 0.5);
  for (int k = 0; k < 50; ++k) p.step(u, 1e-3);
  tendon::sim::Plant<3> q = p;
  for (int k = 0; k < 50; ++k) {
    p.step(u, 1e-3);
    q.step(u, 1e-3);
  }
  EXPECT_EQ(p.state().q, q.state().q);
  EXPECT_EQ(p.state().tension, q.state().tension);
  EXPECT_GT(p.state().tension.maxCoeff(), 1.0);
}

// ---------------------------------------------------------------- closed loop: serial chain

void expect_serial_like_native(const tendon::experiments::FingerSpec& finger) {
  const StepRun native = tendon::experiments::run_step(settings(Law::joint_space, PlantKind::native, finger));
  const StepRun serial = tendon::experiments::run_step(settings(Law::joint_space, PlantKind::mujoco_serial, finger));
  EXPECT_EQ(serial.report.plant, "mujoco-serial");
  for (std::size_t g = 0; g < 2; ++g)
    for (std::size_t j = 0; j < native.report.segments[g].joints.size(); ++j) {
      const auto& n = native.report.segments[g].joints[j];
      const auto& s = serial.report.segments[g].joints[j];
      std::printf("[ serial %s/%zu/%zu ] settling %.4f s (native %.4f s), wrong way %.3f deg\n", finger.name.c_str(), g,
                  j, s.settling_time, n.settling_time, s.wrong_way_deg);
      EXPECT_LE(s.wrong_way_deg, 0.5);
      if (n.start_deg == n.target_deg) continue;  // a joint that does not move has no settling to compare
      ASSERT_GT(n.settling_time, 0.0);
      ASSERT_GT(s.settling_time, 0.0);
      EXPECT_NEAR(s.settling_time, n.settling_time, 0.05 * n.settling_time);
    }
  const Eigen::VectorXd end = serial.rows.back().q;
  EXPECT_LE(end.cwiseAbs().maxCoeff() / kDeg, 0.01);
  // The chain is a different plant: its trace is not the twin's.
  EXPECT_GT(diff(native, serial).q_deg, 1e-3);
}

TEST(MujocoSerial, SettlesAsTheNativePlantOnR2) { expect_serial_like_native(tendon::experiments::builtin_finger()); }
TEST(MujocoSerial, SettlesAsTheNativePlantOnTheTwoJointFinger) { expect_serial_like_native(two_joint()); }

// The fault scenarios and the torque ramp run on MuJoCo unchanged.
TEST(MujocoPlant, TorqueRampRunsOnTheTwin) {
  tendon::experiments::RampSettings n;
  n.ideal_sensors = true;
  n.duration = 4.0;
  n.settle = 0.5;
  tendon::experiments::RampSettings m = n;
  m.plant.kind = PlantKind::mujoco;
  // MuJoCo's default step of 1 ms: on the surface the engine steps 0.1 ms
  // (Options::contact_timestep).
  const tendon::experiments::RampRun rn = tendon::experiments::run_torque_ramp(n),
                                     rm = tendon::experiments::run_torque_ramp(m);
  EXPECT_EQ(rm.report.plant, "mujoco");
  ASSERT_EQ(rn.rows.size(), rm.rows.size());
  double dtau = 0.0;
  for (std::size_t k = 0; k < rn.rows.size(); ++k)
    dtau = std::max(dtau, (rn.rows[k].tau - rm.rows[k].tau).cwiseAbs().maxCoeff());
  std::printf("[ ramp ] %.2e N*m\n", dtau);
  EXPECT_LE(dtau, 0.01 * rn.report.peak);
  EXPECT_GT(rm.report.saturation_reference_torque, 0.0);
}

// ---------------------------------------------------------------- a user's model

tendon::experiments::MjcfBinding user_binding() {
  tendon::experiments::MjcfBinding b;
  b.file = kSource + "/examples/mujoco/two-joint-finger.xml";
  b.joints = {"mcp", "pip"};
  b.motors = {"drive_flex", "drive_mid", "drive_ext"};
  b.tendons = {"flexor", "middle", "extensor"};
  return b;
}

TEST(MujocoUserModel, ItsMapAndActuatorsAreRead) {
  const tendon::experiments::FingerSpec f = tendon::experiments::finger_from_mjcf(user_binding(), nullptr);
  // The map of the hand-written file is fingers/examples/two-joint.json's.
  EXPECT_TRUE(f.R.isApprox(two_joint().R, 1e-12)) << f.R;
  EXPECT_DOUBLE_EQ(f.tendon_stiffness(0), 5.0e4);
  EXPECT_DOUBLE_EQ(f.tendon_damping(2), 30.0);
  // G(0): the actuator's 20 N/V over the slider's 200 N*s/m and the
  // back-EMF's 5000.
  EXPECT_NEAR(tendon::sim::dc_gain(f.actuators[1]), 20.0 / 5200.0, 1e-15);
  EXPECT_NEAR(tendon::sim::reflected_mass(f.actuators[1]), 20.0, 1e-9);
  EXPECT_DOUBLE_EQ(f.actuators[0].rated_voltage, 12.0);
  EXPECT_NEAR(tendon::sim::max_tension(f.actuators[0]), 150.0, 1e-9);
  EXPECT_NEAR(f.q_max_deg(1), 100.0, 1e-9);
  EXPECT_LE(f.f_max, 0.8 * 150.0 + 1e-9);
}

TEST(MujocoUserModel, TheControllersRunOnIt) {
  StepSettings s;
  s.finger = tendon::experiments::finger_from_mjcf(user_binding(), &two_joint());
  s.plant.kind = PlantKind::mjcf;
  s.plant.mjcf = user_binding();
  s.ideal_sensors = true;
  tendon::experiments::resolve_step_settings(s, "test");
  const StepRun r = tendon::experiments::run_step(s);
  EXPECT_EQ(r.report.plant, "mjcf:" + user_binding().file);
  // Under gravity, which the law does not compensate, the finger still
  // follows the step within a few degrees and every tendon stays taut.
  const Eigen::VectorXd mid = r.rows[r.rows.size() / 2 - 1].q;
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(mid(j), s.target(j), 3.0 * kDeg) << "joint " << j;
  double f_low = 1e9;
  for (const auto& row : r.rows) f_low = std::min(f_low, row.f.minCoeff());
  EXPECT_GT(f_low, 0.0);
}

// What cannot be bound is refused in one line naming the file and the
// element.
std::string refusal(const std::string& xml, tendon::experiments::MjcfBinding b) {
  b.file = ::testing::TempDir() + "bad_model.xml";
  std::ofstream(b.file) << xml;
  try {
    (void)tendon::experiments::finger_from_mjcf(b, nullptr);
  } catch (const tendon::experiments::Error& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    EXPECT_EQ(w.rfind(b.file + ": ", 0), 0u) << w;
    return w;
  }
  ADD_FAILURE() << "bound";
  return "";
}

std::string user_xml() {
  std::ifstream in(user_binding().file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

TEST(MujocoUserModel, WhatCannotBeBoundIsRefused) {
  tendon::experiments::MjcfBinding b = user_binding();
  b.tendons[1] = "middel";
  EXPECT_NE(refusal(user_xml(), b).find("tendon 'middel': no such element"), std::string::npos);
  EXPECT_NE(refusal(replaced(user_xml(), "<joint joint=\"pip\" coef=\"-0.004\"/>",
                             "<joint joint=\"pip\" coef=\"-0.004\"/><joint joint=\"drive_ext\" coef=\"0.5\"/>"),
                    user_binding())
                .find("tendon 'middle': has a coefficient on motor slider 'drive_ext'"),
            std::string::npos);
  // A coefficient on a joint that is not named.
  b = user_binding();
  b.joints = {"mcp"};
  b.motors = {"drive_flex", "drive_mid"};
  b.tendons = {"flexor", "middle"};
  EXPECT_NE(refusal(user_xml(), b).find("has a coefficient on joint 'pip', which is not one of the named"),
            std::string::npos);
  // A spatial tendon.
  const std::string spatial =
      replaced(replaced(user_xml(), "<body name=\"motor_flex\" pos=\"-0.2 0 0\">",
                        "<site name=\"s0\" pos=\"0 0 0\"/><site name=\"s1\" pos=\"0 0 0.1\"/><body name=\"motor_flex\" "
                        "pos=\"-0.2 0 0\">"),
               "</tendon>",
               "<spatial name=\"cable\" stiffness=\"1000\"><site site=\"s0\"/><site site=\"s1\"/></spatial></tendon>");
  b = user_binding();
  b.tendons[2] = "cable";
  // Between two sites in the world: its length does not follow the slider.
  EXPECT_NE(refusal(spatial, b).find("tendon 'cable': its length changes by 0 m per metre of its motor slider"),
            std::string::npos);
  // A map the library refuses: every tendon flexes the distal joint, so no
  // tension distribution keeps them all pulling with zero torque.
  EXPECT_NE(
      refusal(replaced(user_xml(), "<joint joint=\"pip\" coef=\"0.006\"/>", "<joint joint=\"pip\" coef=\"-0.006\"/>"),
              user_binding())
          .find("the map or the limits they give are refused"),
      std::string::npos);
  // No actuator on a slider; no ctrlrange.
  EXPECT_NE(refusal(replaced(user_xml(), "joint=\"drive_mid\" gainprm", "joint=\"drive_ext\" gainprm"), user_binding())
                .find("motor slider 'drive_mid': no actuator drives it"),
            std::string::npos);
  EXPECT_NE(refusal(replaced(user_xml(), "ctrllimited=\"true\" ctrlrange=\"-12 12\"", ""), user_binding())
                .find("has no ctrlrange"),
            std::string::npos);
  // Not a model at all.
  EXPECT_NE(refusal("<mujoco><worldbody>", user_binding()).find("MuJoCo cannot load it"), std::string::npos);
}

// ---------------------------------------------------------------- spatial tendons

tendon::experiments::MjcfBinding spatial_binding() {
  tendon::experiments::MjcfBinding b = user_binding();
  b.file = kSource + "/examples/mujoco/spatial-finger.xml";
  return b;
}

// The model's tendon lengths at pose q (the sliders at 0), computed by
// MuJoCo's forward kinematics alone: the moment arms below are their
// central differences, not ten_J.
struct Lengths {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  Lengths() {
    char error[500] = "";
    m = mj_loadXML(spatial_binding().file.c_str(), nullptr, error, sizeof error);
    EXPECT_NE(m, nullptr) << error;
    d = mj_makeData(m);
  }
  ~Lengths() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }
  Lengths(const Lengths&) = delete;
  Lengths& operator=(const Lengths&) = delete;
  Eigen::Vector3d at(const Eigen::Vector2d& q) {
    mj_resetData(m, d);
    const char* joints[2] = {"mcp", "pip"};
    for (int j = 0; j < 2; ++j) d->qpos[m->jnt_qposadr[mj_name2id(m, mjOBJ_JOINT, joints[j])]] = q(j);
    mj_fwdPosition(m, d);
    Eigen::Vector3d l;
    const char* tendons[3] = {"flexor", "middle", "extensor"};
    for (int i = 0; i < 3; ++i) l(i) = d->ten_length[mj_name2id(m, mjOBJ_TENDON, tendons[i])];
    return l;
  }
  // -dL_i/dq_j by central differences.
  Eigen::Matrix<double, 2, 3> arms(const Eigen::Vector2d& q) {
    Eigen::Matrix<double, 2, 3> r;
    const double h = 1e-6;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d a = q, b = q;
      a(j) += h;
      b(j) -= h;
      r.row(j) = -(at(a) - at(b)).transpose() / (2 * h);
    }
    return r;
  }
};

// A segment that runs straight from a guide at (ax, az) on one link to one
// at (bx, bz) on the next, in the frame of the joint between them (turned
// by q about y): its moment arm is the axis' distance from the segment.
double segment_arm(double ax, double az, double bx, double bz, double q) {
  const double x = bx * std::cos(q) + bz * std::sin(q), z = -bx * std::sin(q) + bz * std::cos(q);
  return std::abs(ax * z - az * x) / std::hypot(x - ax, z - az);
}
// The model's three such segments: the flexor over the mcp and the pip,
// the middle tendon over the pip.
double flexor_mcp_arm(double q) { return segment_arm(-0.012, -0.008, 0.012, -0.008, q); }
double flexor_pip_arm(double q) { return segment_arm(-0.005, -0.0015, 0.005, -0.0015, q); }
double middle_pip_arm(double q) { return segment_arm(-0.010, -0.004, 0.010, -0.004, q); }

TEST(MujocoSpatial, TheBindingsArmsAreTheGeometrysAndTheFitHoldsThem) {
  const tendon::experiments::MjcfBinding b = spatial_binding();
  Lengths lengths;
  double fit_error = 0.0;
  for (double q0 : {-10.0, 0.0, 30.0, 60.0, 95.0})
    for (double q1 : {-5.0, 0.0, 45.0, 100.0}) {
      const Eigen::Vector2d q(q0 * kDeg, q1 * kDeg);
      const tendon::experiments::MjcfArms a = tendon::experiments::mjcf_arms(b, Eigen::VectorXd(q));
      ASSERT_TRUE(a.spatial);
      const Eigen::Matrix<double, 2, 3> fd = lengths.arms(q);
      // ten_J against the lengths' differences.
      EXPECT_LE((a.mujoco - fd).cwiseAbs().maxCoeff(), 1e-7) << "at " << q0 << ", " << q1 << "\n" << a.mujoco;
      // The geometry: the cylinders' radii where a tendon wraps, the
      // straight guide-to-guide segment's distance from the axis.
      EXPECT_NEAR(a.mujoco(0, 2), -0.006, 1e-9);
      EXPECT_NEAR(a.mujoco(1, 2), -0.006, 1e-9);
      EXPECT_NEAR(a.mujoco(0, 1), -0.006, 1e-9);
      EXPECT_NEAR(a.mujoco(0, 0), flexor_mcp_arm(q(0)), 1e-9);
      EXPECT_NEAR(a.mujoco(1, 0), flexor_pip_arm(q(1)), 1e-9);
      EXPECT_NEAR(a.mujoco(1, 1), middle_pip_arm(q(1)), 1e-9);
      // The fit: within its stated error, which is within 0.1% of the
      // largest arm.
      fit_error = std::max(fit_error, (a.fitted - a.mujoco).cwiseAbs().maxCoeff());
      EXPECT_LE((a.fitted - a.mujoco).cwiseAbs().maxCoeff(), a.fit_error + 1e-12);
      EXPECT_LE(a.fit_error, 1e-3 * 0.0145);
      EXPECT_LE(a.dependence, a.fit_error + 1e-12);  // each arm depends on its own joint alone
    }
  EXPECT_GT(fit_error, 0.0);
  // The arms change with the pose: the flexor's on the mcp doubles.
  EXPECT_GT(flexor_mcp_arm(95 * kDeg), 1.9 * flexor_mcp_arm(-10 * kDeg));
  const tendon::experiments::FingerSpec f = tendon::experiments::finger_from_mjcf(b, nullptr);
  ASSERT_TRUE(f.pose_dependent());
  EXPECT_NEAR(f.R_at(Eigen::Vector2d(60 * kDeg, 45 * kDeg))(0, 0), flexor_mcp_arm(60 * kDeg), 1e-3 * 0.0145);
}

// A spatial model that the finger file's polynomials cannot hold is
// refused in one line naming the tendon, the joints and the pose.
TEST(MujocoSpatial, WhatTheFitCannotHoldIsRefused) {
  std::ifstream in(spatial_binding().file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string xml = ss.str();
  const std::string guide = "<site name=\"flex_p2\" pos=\"0.040 0 -0.0015\"/>";
  // The flexor's guide before the pip on the palm instead of the proximal
  // link: its segments then turn with both joints.
  const std::string moved = replaced(replaced(xml, guide, ""), "<body name=\"proximal\">",
                                     "<site name=\"flex_p2\" pos=\"0.040 0 -0.0015\"/><body name=\"proximal\">");
  const std::string w = refusal(moved, spatial_binding());
  EXPECT_NE(w.find("tendon 'flexor': its moment arm on joint '"), std::string::npos) << w;
  EXPECT_NE(w.find("depends on another joint"), std::string::npos) << w;
  // No range to fit over.
  EXPECT_NE(refusal(replaced(xml, "range=\"-5 100\" limited=\"true\"", ""), spatial_binding())
                .find("joint 'pip': has no range"),
            std::string::npos);
  // A spring length other than the length at the reference pose.
  EXPECT_NE(refusal(replaced(xml, "<spatial name=\"middle\" stiffness",
                             "<spatial name=\"middle\" springlength=\"0.3\" stiffness"),
                    spatial_binding())
                .find("tendon 'middle': its spring length is 0.3 m"),
            std::string::npos);
}

// The controllers on the spatial model against the native plant on the
// fitted polynomials: the same step within 5% in settling, both at rest at
// the target; they differ in the chain's inertia, which changes with the
// pose in MuJoCo and not in the native plant.
TEST(MujocoSpatial, TheNativePlantOnTheFitStepsAsMuJoCo) {
  StepSettings s;
  s.finger = tendon::experiments::finger_from_mjcf(spatial_binding(), nullptr);
  s.ideal_sensors = true;
  s.plant.kind = PlantKind::native;
  tendon::experiments::resolve_step_settings(s, "test");
  StepSettings m = s;
  m.plant.kind = PlantKind::mjcf;
  m.plant.mjcf = spatial_binding();
  const StepRun native = tendon::experiments::run_step(s);
  const StepRun mujoco = tendon::experiments::run_step(m);
  for (std::size_t g = 0; g < 2; ++g)
    for (std::size_t j = 0; j < 2; ++j) {
      const auto& n = native.report.segments[g].joints[j];
      const auto& u = mujoco.report.segments[g].joints[j];
      std::printf("[ spatial %zu/%zu ] settling %.4f s (native %.4f s), wrong way %.3f deg (native %.3f)\n", g, j,
                  u.settling_time, n.settling_time, u.wrong_way_deg, n.wrong_way_deg);
      ASSERT_GT(n.settling_time, 0.0);
      ASSERT_GT(u.settling_time, 0.0);
      EXPECT_NEAR(u.settling_time, n.settling_time, 0.05 * n.settling_time);
      EXPECT_LE(u.wrong_way_deg, 0.5);
    }
  const Diff d = diff(native, mujoco);
  std::printf("[ spatial ] largest difference over the run: %.4f deg, %.4f N\n", d.q_deg, d.f);
  const std::size_t mid = native.rows.size() / 2 - 1;
  EXPECT_LE((native.rows[mid].q - mujoco.rows[mid].q).cwiseAbs().maxCoeff() / kDeg, 0.05);
  EXPECT_LE((native.rows[mid].f - mujoco.rows[mid].f).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LE(mujoco.rows.back().q.cwiseAbs().maxCoeff() / kDeg, 0.05);
}

}  // namespace

namespace {

// ---------------------------------------------------------------- the plant around the engine

// A brake holds a MuJoCo slider where the plant says, as it holds the native
// actuator: through a step, and where set_actuator_position puts it.
TEST(MujocoPlant, BrakesHoldAsTheNativePlantsDo) {
  tendon::sim::PlantConfig<3> c = tendon::sim::r2_index_plant_config();
  c.sensors = tendon::sim::ideal_sensors<3>();
  tendon::sim::PlantConfig<3> cm = c;
  cm.engine = tendon::mujoco::twin_factory<3>();
  tendon::sim::Plant<3> native(c), twin(cm);
  const Eigen::Vector4d u(6.0, -2.0, 4.0, 1.0);
  for (auto* p : {&native, &twin}) {
    p->set_actuator_position(Eigen::Vector4d::Constant(2e-4));
    for (int k = 0; k < 20; ++k) p->step(u, 1e-3);
  }
  tendon::sim::Plant<3>::HoldMask mask{true, false, true, false};
  for (auto* p : {&native, &twin}) p->set_hold(mask);
  const Eigen::Vector4d held = twin.state().x;
  for (int k = 0; k < 30; ++k) {
    native.step(u, 1e-3);
    twin.step(u, 1e-3);
  }
  EXPECT_EQ(twin.state().x(0), held(0));
  EXPECT_EQ(twin.state().x(2), held(2));
  EXPECT_EQ(twin.state().xdot(0), 0.0);
  EXPECT_NE(twin.state().x(1), held(1)) << "a free actuator moves";
  // Moved while held: held there.
  Eigen::Vector4d x = twin.state().x;
  x(0) += 1e-4;
  twin.set_actuator_position(x);
  native.set_actuator_position(x);
  for (int k = 0; k < 10; ++k) {
    native.step(u, 1e-3);
    twin.step(u, 1e-3);
  }
  EXPECT_EQ(twin.state().x(0), x(0));
  EXPECT_EQ(native.state().x(0), x(0));
  EXPECT_LE((twin.state().q - native.state().q).cwiseAbs().maxCoeff(), 1e-3);
  // Released, it moves again.
  twin.set_hold(false);
  for (int k = 0; k < 10; ++k) twin.step(u, 1e-3);
  EXPECT_NE(twin.state().x(0), x(0));
}

std::size_t g_mujoco_mallocs = 0;
void* counting_malloc(std::size_t size) {
  ++g_mujoco_mallocs;
  return std::aligned_alloc(64, (size + 63) / 64 * 64);
}

// A step of the MuJoCo plant allocates nothing: not in the project's code
// (the test binaries' malloc probe) and not in MuJoCo (its allocator hook),
// which works in the arena mj_makeData allocated.
TEST(MujocoPlant, AStepAllocatesNothing) {
  tendon::sim::PlantConfig<3> c = tendon::sim::r2_index_plant_config();
  c.engine = tendon::mujoco::serial_factory<3>({{0.001, 0.0, 'z'}, {0.025, 0.045, 'y'}, {0.025, 0.05, 'y'}});
  tendon::sim::Plant<3> p(c);
  p.set_actuator_position(Eigen::Vector4d::Constant(2e-4));
  const Eigen::Vector4d u(3.0, -1.0, 2.0, 0.5);
  g_mujoco_mallocs = 0;
  mju_user_malloc = &counting_malloc;
  TENDON_EXPECT_NO_ALLOCATION(for (int k = 0; k < 500; ++k) p.step(u, 1e-3));
  mju_user_malloc = nullptr;
  EXPECT_EQ(g_mujoco_mallocs, 0u);
  EXPECT_GT(p.state().q.cwiseAbs().maxCoeff(), 1e-3) << "the finger moved";
}

// The serial chain pointing along the yaw axis (proximal joint at 90 deg,
// medial straight): its inertia about the yaw hinge is the links'
// thickness alone. The run stays finite and returns.
TEST(MujocoSerial, StaysStableWithTheFingerAlongTheYawAxis) {
  StepSettings s = settings(Law::joint_space, PlantKind::mujoco_serial);
  s.target = Eigen::Vector3d(0.0, 90.0, 0.0) * kDeg;
  const StepRun r = tendon::experiments::run_step(s);
  for (const auto& row : r.rows) ASSERT_TRUE(row.q.allFinite() && row.f.allFinite());
  EXPECT_NEAR(r.rows[r.rows.size() / 2 - 1].q(1), 90.0 * kDeg, 0.5 * kDeg);
  EXPECT_LE(r.rows.back().q.cwiseAbs().maxCoeff(), 0.5 * kDeg);
}

}  // namespace
