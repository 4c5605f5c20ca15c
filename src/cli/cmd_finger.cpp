// tendon-sim finger: checks a finger file and says what it took; writes the
// template. tendon-sim tune: the gains of both laws for a finger, with the
// closed loop they predict and the checks of the analysis behind them.
#include <cctype>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include <tendon/sim/actuator.hpp>

#include "tendon/experiments/analysis.hpp"
#include "commands.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "json.hpp"
#include "tendon/experiments/settings_io.hpp"
#include "tendon/experiments/shapes.hpp"

namespace tendon_cli {

namespace {

std::string fmt(double v, const char* f = "%.6g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string row(const Eigen::VectorXd& v, const char* f = "%.6g") {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? "  " : "") + fmt(v(i), f);
  return s;
}

// Prints the file's plausibility warnings and the keys it took from R2 on stderr.
void report_loading(const FingerSpec& f) {
  for (const std::string& w : f.warnings) std::cerr << "warning: " << w << "\n";
  const std::string d = describe_defaults(f);
  if (!d.empty()) std::cerr << d << "\n";
}

struct FingerArgs {
  std::string finger = "r2-index";
  int template_joints = 0;
  bool pose_dependent = false;  // --pose-dependent: a template whose arms change with the pose
  std::string out;
  bool force = false;
};

int run_finger(const FingerArgs& args) {
  if (args.template_joints != 0) {
    const std::string text = finger_template(args.template_joints, args.pose_dependent);
    if (args.out.empty()) {
      std::cout << text;
    } else {
      write_new_file(args.out, text, args.force);
      std::cerr << "finger: wrote " << args.out << " (" << args.template_joints << " joints)\n";
    }
    return 0;
  }
  const FingerSpec f = load_finger(args.finger);
  report_loading(f);
  const MapFacts map = map_facts(map_source(f));
  const ActuatorFacts a = actuator_facts(f);
  std::cout << "finger '" << f.name << "' (" << f.source << "): " << f.n() << " joints, " << f.n() + 1 << " tendons\n";
  std::cout << "joints: ";
  for (std::size_t j = 0; j < f.joints.size(); ++j) std::cout << (j ? ", " : "") << f.joints[j];
  std::cout << "\n\n" << format_matrix("R [m] (rows: joints, columns: tendons)", map.R, 5) << "\n";
  std::cout << "tension limits: f_min = " << fmt(f.f_min) << " N, f_max = " << fmt(f.f_max)
            << " N; (15) needs f_max >= " << fmt(f.f_min * map.w_ratio) << " N\n";
  std::cout << "stiffness K [N·m/rad]: " << row(f.stiffness) << "\n";
  std::cout << "step target [deg]: " << row(f.step_deg) << "\n";
  std::cout << "actuator" << (a.identical ? "s (all alike)" : " of tendon 0 (they differ)")
            << ": G(0) = " << fmt(a.dc_gain) << " m/(s·V), poles -" << fmt(a.mechanical_pole, "%.1f") << " and -"
            << fmt(a.electrical_pole, "%.0f") << " rad/s, rated " << fmt(a.u_max) << " V, holds "
            << fmt(tendon::sim::max_tension(f.actuators.front()), "%.1f") << " N\n";
  std::cout << "tendon stiffness [N/m]: " << row(f.tendon_stiffness) << "\n";
  std::cout << "joint inertia [kg·m^2]: " << row(f.inertia) << "; limits [deg]: " << row(f.q_min_deg, "%.1f") << " to "
            << row(f.q_max_deg, "%.1f") << "\n";
  std::cout << "sensors: " << (f.sensors.ideal ? "ideal" : "load cells, encoders and joint sensors with noise") << "\n";
  std::cout << "gains: "
            << (!f.gains.given           ? "none given (experiments take --gain-rule; tune puts every joint at 4 rad/s)"
                : f.gains.explicit_gains ? "explicit"
                                         : "design targets, joint poles " + row(f.gains.joint_poles) + " rad/s")
            << "\n";
  std::cout << "defaults from R2: " << (f.defaulted.empty() ? "none" : std::to_string(f.defaulted.size()) + " keys")
            << "; plausibility warnings: " << f.warnings.size() << "\n";
  return 0;
}

struct TuneArgs {
  std::string finger = "r2-index";
  double pole = 0.0;  // 0: the file's targets
  double internal_pole = 0.0;
  double rate_hz = 1000.0;
  bool json = false;
  std::string emit_cpp;
  std::string emit_namespace = "tendon_finger";
  bool force = false;
};

// 2% settling time of a first-order pole [s].
double settling(double pole) { return std::log(50.0) / pole; }

std::string cpp_array(const Eigen::VectorXd& v) {
  std::string s = "{";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + fmt(v(i), "%.17g");
  return s + "}";
}

// Both laws' configurations as tune designs them: the designed gains, K of
// the file, the rated voltage, the period, the tension floor; every other
// field at its default.
struct TunedSettings {
  nlohmann::json joint_json, tendon_json;
  // One assignment per field, on `c` of scalar S: each law's gains, and the
  // fields both laws share (K, the safety limits, the floor, the period).
  std::string joint_gains_cpp, tendon_gains_cpp, shared_cpp;
};

// The lines of `cpp` (one assignment each) that set `c.gains.` (gains) or not.
std::string gain_lines(const std::string& cpp, const std::string& indent, bool gains) {
  std::istringstream in(cpp);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if ((line.rfind(indent + "c.gains.", 0) == 0) == gains) out += line + "\n";
  return out;
}

TunedSettings tuned_settings(const FingerSpec& f, const DesignResult& d, const ActuatorFacts& a, double rate_hz) {
  const FloorFacts ff = floor_facts(f, f.f_min, f.f_max);
  return with_joints(f.n(), [&](auto joints) {
    constexpr int N = decltype(joints)::value;
    typename tendon::JointSpaceController<N, double>::Config jc;
    jc.gains.kp = d.joint_kp;
    jc.gains.kp_internal = d.joint_kp_internal;
    jc.gains.kd = d.joint_kd;
    jc.stiffness.k = f.stiffness;
    jc.safety.u_max = a.u_max;
    jc.dt = 1.0 / rate_hz;
    jc.floor.motor_dc_gain = ff.motor_dc_gain;
    jc.floor.stall_voltage = ff.stall_voltage;
    jc.floor.offset = ff.offset;
    jc.tension.feedforward = ff.stall_voltage;  // as the experiments run it (experiments_impl.hpp)
    typename tendon::TendonSpaceController<N, double>::Config tc;
    tc.gains.kp = d.tendon_kp;
    tc.gains.kd = d.tendon_kd;
    tc.stiffness = jc.stiffness;
    tc.safety = jc.safety;
    tc.floor = jc.floor;
    tc.tension = jc.tension;
    tc.dt = jc.dt;
    const std::string indent = "  ", joint_cpp = settings_cpp(jc, "c", "S", indent);
    return TunedSettings{settings_json(jc), settings_json(tc), gain_lines(joint_cpp, indent, true),
                         gain_lines(settings_cpp(tc, "c", "S", indent), indent, true),
                         gain_lines(joint_cpp, indent, false)};
  });
}

std::string emit_cpp(const FingerSpec& f, const DesignResult& d, const ActuatorFacts& a, double rate_hz,
                     const std::string& source, const std::string& ns) {
  std::ostringstream os;
  const int n = f.n();
  const FloorFacts ff = floor_facts(f, f.f_min, f.f_max);
  const TunedSettings settings = tuned_settings(f, d, a, rate_hz);
  os << "#pragma once\n// Generated by tendon-sim tune from " << source
     << ":\n// the finger's map, limits and both controllers' configurations, every field of\n"
        "// tendon::ControllerConfig (docs/api.md), for firmware: build the tendon::TendonMap from kR\n"
        "// (docs/your-finger.md). Units: SI.\n\n"
        "#include <tendon/joint_space_controller.hpp>\n#include <tendon/pose_map.hpp>\n"
        "#include <tendon/tendon_space_controller.hpp>\n\n"
        "// clang-format off\nnamespace "
     << ns << " {\n"
     << "inline constexpr int kJoints = " << n << ";\n"
     << "inline constexpr double kR[" << n << "][" << n + 1 << "] = {";
  for (int j = 0; j < n; ++j) os << (j ? ", " : "") << cpp_array(f.R.row(j).transpose());
  os << "};  // [m]\n"
     << "/// kR in the scalar S, converted when compiled: a float image does no double arithmetic to read it.\n"
     << "template <class S>\n"
     << "inline constexpr S kR_as[" << n << "][" << n + 1 << "] = {";
  for (int j = 0; j < n; ++j) {
    os << (j ? ", " : "") << "{";
    for (int i = 0; i < n + 1; ++i) os << (i ? ", " : "") << "S(kR[" << j << "][" << i << "])";
    os << "}";
  }
  os << "};  // [m]\n";
  // Moment arms that change with the pose: the polynomials' coefficients and
  // the joint range they were checked over (tendon::PoseMap; order 0: kR).
  const int order = static_cast<int>(f.R_terms.size());
  constexpr double kDeg = M_PI / 180.0;
  os << "/// The degree of the moment arms' polynomials in their joints' angles (0: kR is constant).\n"
     << "inline constexpr int kArmOrder = " << order << ";\n"
     << "/// The joint range [rad] the moment arms were checked over (finger.q_min_deg, q_max_deg).\n"
     << "inline constexpr double kQMin[" << n << "] = " << cpp_array(f.q_min_deg * kDeg) << ";\n"
     << "inline constexpr double kQMax[" << n << "] = " << cpp_array(f.q_max_deg * kDeg) << ";\n"
     << "template <class S>\ninline constexpr S kQMin_as[" << n << "] = {";
  for (int j = 0; j < n; ++j) os << (j ? ", " : "") << "S(kQMin[" << j << "])";
  os << "};\ntemplate <class S>\ninline constexpr S kQMax_as[" << n << "] = {";
  for (int j = 0; j < n; ++j) os << (j ? ", " : "") << "S(kQMax[" << j << "])";
  os << "};\n"
     << "/// The moment arms as tendon::PoseMap's coefficients: c[k](j, i) multiplies q_j^k in R_ji [m/rad^k].\n"
     << "template <class S>\n"
     << "typename tendon::PoseMap<kJoints, S, kArmOrder>::Coefficients arm_coefficients() noexcept {\n"
     << "  typename tendon::PoseMap<kJoints, S, kArmOrder>::Coefficients c;\n"
     << "  for (int j = 0; j < kJoints; ++j)\n"
     << "    for (int i = 0; i < kJoints + 1; ++i) c[0](j, i) = kR_as<S>[j][i];\n";
  for (int c = 0; c < order; ++c) {
    os << "  c[" << c + 1 << "] << ";
    const Eigen::MatrixXd& t = f.R_terms[static_cast<std::size_t>(c)];
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n + 1; ++i) os << (j || i ? ", " : "") << "S(" << fmt(t(j, i), "%.17g") << ")";
    os << ";  // [m/rad^" << c + 1 << "]\n";
  }
  os << "  return c;\n}\n";
  os << "inline constexpr double kFMin = " << fmt(f.f_min, "%.17g") << ";  // [N]\n"
     << "inline constexpr double kFMax = " << fmt(f.f_max, "%.17g") << ";  // [N]\n\n"
     << "/// The fields both laws share: K of (22), the safety limits, the tension floor, the period.\n"
     << "template <class S, class Config>\n"
     << "void set_shared_settings(Config& c) noexcept {\n"
     << settings.shared_cpp << "}\n\n"
     << "/// The joint-space controller (30), every field; S float on the target (the literals convert when "
        "compiled).\n"
     << "template <class S = float>\n"
     << "typename tendon::JointSpaceController<kJoints, S>::Config joint_space_config() noexcept {\n"
     << "  typename tendon::JointSpaceController<kJoints, S>::Config c;\n"
     << settings.joint_gains_cpp << "  set_shared_settings<S>(c);\n  return c;\n}\n\n"
     << "/// The tendon-space controller (20)(21), every field.\n"
     << "template <class S = float>\n"
     << "typename tendon::TendonSpaceController<kJoints, S>::Config tendon_space_config() noexcept {\n"
     << "  typename tendon::TendonSpaceController<kJoints, S>::Config c;\n"
     << settings.tendon_gains_cpp << "  set_shared_settings<S>(c);\n  return c;\n}\n\n"
     << "// The same values as constants, as 1.x wrote them.\n"
     << "inline constexpr double kStiffness[" << n << "] = " << cpp_array(f.stiffness) << ";  // K of (22) [N·m/rad]\n"
     << "inline constexpr double kJointKp[" << n << "] = " << cpp_array(d.joint_kp) << ";  // [V/(N·m^2)]\n"
     << "inline constexpr double kJointKpInternal = " << fmt(d.joint_kp_internal, "%.17g") << ";  // [V/N]\n"
     << "inline constexpr double kJointKd = " << fmt(d.joint_kd, "%.17g") << ";  // [V·s/m]\n"
     << "inline constexpr double kTendonKp = " << fmt(d.tendon_kp, "%.17g") << ";  // [V/N]\n"
     << "inline constexpr double kTendonKd = " << fmt(d.tendon_kd, "%.17g") << ";  // [V·s/m]\n"
     << "inline constexpr double kUMax = " << fmt(a.u_max, "%.17g") << ";  // rated voltage [V]\n"
     << "inline constexpr double kDt = " << fmt(1.0 / rate_hz, "%.17g") << ";  // [s]\n"
     << "inline constexpr double kMotorDcGain = " << fmt(ff.motor_dc_gain, "%.17g") << ";  // G(0) [m/(s·V)]\n"
     << "inline constexpr double kStallVoltage = " << fmt(ff.stall_voltage, "%.17g") << ";  // [V/N]\n"
     << "inline constexpr double kFloorOffset = " << fmt(ff.offset, "%.17g") << ";  // [N]\n"
     << "}  // namespace " << ns << "\n// clang-format on\n";
  return os.str();
}

int run_tune(const TuneArgs& args) {
  const FingerSpec f = load_finger(args.finger);
  report_loading(f);
  const int n = f.n();
  const ActuatorFacts a = actuator_facts(f);
  if (!a.identical)
    std::cerr << "warning: " << f.source
              << ": the actuators or tendons differ; the analysis of (25)-(35) assumes them alike and uses tendon "
                 "0's\n";
  if (f.gains.given && f.gains.explicit_gains && args.pole <= 0.0)
    std::cerr << "tune: " << f.source << " gives explicit gains; designing from the targets instead (--pole, or every "
              << "joint at 4 rad/s)\n";
  DesignInput in = design_input(f, args.rate_hz);  // the file's targets, else 4 rad/s; the options override them
  if (args.pole > 0.0) in.joint_poles = Eigen::VectorXd::Constant(n, args.pole);
  if (args.internal_pole > 0.0) in.internal_pole = args.internal_pole;
  const DesignResult d = design_gains(in);
  if (d.status != "ok") throw UsageError(f.source + ": gain design refused the input (" + d.status + ")");

  // Settling of the tendon-space law's coupled (27), on the step target.
  LoopModel m;
  m.R = f.R;
  m.K = f.stiffness;
  m.tendon_stiffness = a.tendon_stiffness;
  m.dc_gain = a.dc_gain;
  m.kd = d.tendon_kd;
  constexpr double kDeg = M_PI / 180.0;
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd qd = f.step_deg * kDeg;
  Eigen::VectorXd tendon_settling(n), joint_settling(n);
  for (int j = 0; j < n; ++j) {
    joint_settling(j) = settling(d.joint_space_poles(j));
    tendon_settling(j) =
        qd(j) != 0.0 ? analytic_settling_time(m, tendon_space_gain(d.tendon_kp), q0, qd, j) : std::nan("");
  }

  // Arms that change with the pose: the closed loops these gains give over
  // the joint range (the poles of (35) do not depend on R, those of (27) do).
  struct PoleRange {
    double lo = INFINITY, hi = 0.0;
    void add(const Eigen::VectorXd& p) {
      lo = std::min(lo, p.minCoeff());
      hi = std::max(hi, p.maxCoeff());
    }
  } joint_range, tendon_range;
  long long range_poses = 0;
  // design_input's grid over the joint range, which the design took the
  // tendon-space gain's worst pose from.
  for (const Eigen::MatrixXd& r : in.R_range) {
    LoopModel mq = m;
    mq.R = r;
    joint_range.add(analytic_poles(mq, joint_space_gain(d.joint_kp)));
    tendon_range.add(analytic_poles(mq, tendon_space_gain(d.tendon_kp)));
    ++range_poses;
  }

  if (!args.emit_cpp.empty()) {
    write_new_file(args.emit_cpp, emit_cpp(f, d, a, args.rate_hz, f.source, args.emit_namespace), args.force);
    std::cerr << "tune: wrote " << args.emit_cpp << "\n";
  }
  if (args.json) {
    nlohmann::json j;
    j["finger"] = {{"name", f.name}, {"source", f.source}, {"joints", n}};
    j["actuator"] = {{"dc_gain", a.dc_gain},
                     {"mechanical_pole", a.mechanical_pole},
                     {"electrical_pole", a.electrical_pole},
                     {"tendon_stiffness", a.tendon_stiffness},
                     {"identical", a.identical}};
    j["targets"] = {
        {"joint_poles", to_json(in.joint_poles)}, {"internal_pole", in.internal_pole}, {"sample_rate", args.rate_hz}};
    j["gains"] = {{"joint", {{"kp", to_json(d.joint_kp)}, {"kp_internal", d.joint_kp_internal}, {"kd", d.joint_kd}}},
                  {"tendon", {{"kp", d.tendon_kp}, {"kd", d.tendon_kd}}}};
    j["predicted"] = {{"joint_space_poles", to_json(d.joint_space_poles)},
                      {"joint_space_settling_time", to_json(joint_settling)},
                      {"torque_loop_poles", to_json(d.torque_loop_poles)},
                      {"internal_pole", d.internal_pole},
                      {"tendon_space_poles", to_json(d.tendon_space_poles)},
                      {"tendon_space_settling_time", nlohmann::json::array()},
                      {"tension_pole", d.tension_pole}};
    for (int i = 0; i < n; ++i) {
      if (std::isnan(tendon_settling(i))) {
        j["predicted"]["tendon_space_settling_time"].push_back(nullptr);
      } else {
        j["predicted"]["tendon_space_settling_time"].push_back(tendon_settling(i));
      }
    }
    j["checks"] = {{"loop_separation", d.loop_separation},
                   {"mechanical_margin", d.mechanical_margin},
                   {"max_pole_dt", d.max_pole_dt}};
    j["warnings"] = d.warnings;
    if (range_poses > 0)
      j["over_joint_range"] = {{"poses", range_poses},
                               {"joint_space_poles", {joint_range.lo, joint_range.hi}},
                               {"tendon_space_poles", {tendon_range.lo, tendon_range.hi}},
                               // (35) does not depend on R; the tendon-space gain is the worst pose's
                               {"tendon_space_designed_at_deg", to_json(Eigen::VectorXd(d.tendon_design_pose / kDeg))}};
    const TunedSettings settings = tuned_settings(f, d, a, args.rate_hz);
    j["settings"] = {{"joint_space", settings.joint_json}, {"tendon_space", settings.tendon_json}};
    const FloorFacts ff = floor_facts(f, f.f_min, f.f_max);
    j["integrator"] = {{"torque_error", in.integrator_torque},
                       {"ki", d.ki},
                       {"integrator_limit", d.integrator_limit},
                       {"response_pole", to_json(d.response_pole)},
                       {"integrator_poles", to_json(d.integrator_poles)},
                       {"tolerances",
                        {{"moment_arm", f.tolerances.moment_arm},
                         {"tendon_stiffness", f.tolerances.tendon_stiffness},
                         {"dc_gain", f.tolerances.dc_gain},
                         {"load_cell_gain", f.tolerances.load_cell_gain},
                         {"load_cell_offset", f.tolerances.load_cell_offset},
                         {"sheath_friction", f.tolerances.sheath_friction}}},
                       {"units",
                        {{"torque_error", "N·m"},
                         {"ki", "N·m/(rad·s)"},
                         {"integrator_limit", "N·m"},
                         {"response_pole", "rad/s"},
                         {"integrator_poles", "rad/s"}}}};
    j["tension_floor"] = {{"motor_dc_gain", ff.motor_dc_gain},
                          {"stall_voltage", ff.stall_voltage},
                          {"offset", ff.offset},
                          {"planning_f_min", f.f_min + ff.offset},
                          {"torque_cost_max", ff.torque_cost}};
    j["units"] = {{"poles", "rad/s"},     {"settling_time", "s (2%)"}, {"joint.kp", "V/(N*m^2)"},
                  {"kp_internal", "V/N"}, {"tendon.kp", "V/N"},        {"kd", "V*s/m"}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "gain design for finger '" << f.name << "' (" << f.source << "): " << n << " joints, " << n + 1
            << " tendons\n"
            << "actuator: G(0) = " << fmt(a.dc_gain) << " m/(s·V), poles -" << fmt(a.mechanical_pole, "%.1f")
            << " and -" << fmt(a.electrical_pole, "%.0f") << " rad/s; k_t = " << fmt(a.tendon_stiffness) << " N/m; "
            << fmt(args.rate_hz) << " Hz\n"
            << "targets: joint poles " << row(in.joint_poles) << " rad/s; internal-tension loop "
            << (in.internal_pole > 0.0 ? fmt(in.internal_pole) + " rad/s"
                : in.R_range.empty()   ? "as the tendon-space tension loop"
                                       : "as the tendon-space tension loop at q = 0")
            << "\n\n";
  std::cout << "joint-space law (30)\n"
            << "  k_p  [V/(N·m^2)]             " << row(d.joint_kp, "%.2f") << "\n"
            << "  k_pi [V/N]                   " << fmt(d.joint_kp_internal, "%.5g") << "\n"
            << "  k_d  [V·s/m]                 " << fmt(d.joint_kd, "%.5g") << "\n"
            << "  poles of (35) [rad/s]        " << row(d.joint_space_poles, "%.4g") << "\n"
            << "  settling, 2% [s]             " << row(joint_settling, "%.3f") << "\n"
            << "  torque loop (33), its modes, slowest first (not per joint) [rad/s]: "
            << row(d.torque_loop_poles, "%.4g") << "\n"
            << "  internal tension [rad/s]     " << fmt(d.internal_pole, "%.4g") << "\n"
            << "tendon-space law (21)\n"
            << "  k_p  [V/N]                   " << fmt(d.tendon_kp, "%.5g") << "\n"
            << "  k_d  [V·s/m]                 " << fmt(d.tendon_kd, "%.5g") << "\n"
            << "  poles of (27) [rad/s]        " << row(d.tendon_space_poles, "%.4g") << "\n"
            << "  settling of the step, 2% [s] " << row(tendon_settling, "%.3f") << "  (step to "
            << row(f.step_deg, "%.4g") << " deg; nan: joint not stepped)\n"
            << "  tension loop (25) [rad/s]    " << fmt(d.tension_pole, "%.4g") << "\n\n";
  if (range_poses > 0)
    std::cout << "moment arms that change with the pose: the tendon-space k_p designed at the worst pose, q = "
              << degrees(d.tendon_design_pose) << " deg (the poles of (27) above are there; (35) does not depend on "
              << "R); over the joint range (" << range_poses << " poses) these gains give poles of (35) in "
              << fmt(joint_range.lo, "%.4g") << " .. " << fmt(joint_range.hi, "%.4g") << " rad/s and of (27) in "
              << fmt(tendon_range.lo, "%.4g") << " .. " << fmt(tendon_range.hi, "%.4g") << " rad/s\n\n";
  std::cout << "checks (torque loop >= " << fmt(d.loop_separation) << "x the position loop, force loops <= mechanical "
            << "pole / " << fmt(d.mechanical_margin) << ", every pole x dt <= " << fmt(d.max_pole_dt) << "): ";
  if (d.warnings.empty()) {
    std::cout << "all hold\n";
  } else {
    std::cout << d.warnings.size() << " fail\n";
    for (const std::string& w : d.warnings) std::cout << "  warning: " << w << "\n";
  }
  const FloorFacts ff = floor_facts(f, f.f_min, f.f_max);
  std::cout << "tension floor (tendon::FloorSettings): stall voltage " << fmt(ff.stall_voltage, "%.4g")
            << " V/N, offset " << fmt(ff.offset, "%.2f") << " N (3x the load-cell noise): plans at "
            << fmt(f.f_min + ff.offset, "%.2f") << " N, at most " << fmt(100.0 * ff.torque_cost, "%.1f")
            << "% less torque than at f_min\n";
  if (d.ki > 0) {
    std::cout << "stiffness integrator (tendon::StiffnessSettings; --integrator in the experiments): ki = "
              << fmt(d.ki, "%.4g") << " N·m/(rad·s), limit " << fmt(d.integrator_limit, "%.3g")
              << " N·m (1.5x the torque error the file's tolerances imply at rest), on the deviation from the "
                 "response (35); a constant torque error decays at "
              << row(d.integrator_poles, "%.3g") << " rad/s\n";
  } else {
    std::cout << "stiffness integrator: none (the file's tolerances are all zero)\n";
  }
  std::cout << "tension loop (tendon::TensionLoopSettings): feedforward r f_d with r = "
            << fmt(ff.stall_voltage, "%.4g")
            << " V/N, the stall voltage per newton (without it each tension sags by about r f / k_p)\n";
  return 0;
}

}  // namespace

void add_finger_commands(CLI::App& app, int& exit_code) {
  auto fargs = std::make_shared<FingerArgs>();
  auto* finger = app.add_subcommand(
      "finger",
      "Check a finger file and print the finger it describes, the keys it took from the R2 index finger and any\n"
      "plausibility warnings; or write a commented template for N joints (--template N)");
  finger->add_option("file", fargs->finger, "r2-index (default, the built-in finger) or a finger file (JSON)");
  finger->add_option("--template", fargs->template_joints, "Write a finger file for this many joints (1-6)")
      ->check(CLI::Range(1, kMaxJoints));
  finger->add_flag("--pose-dependent", fargs->pose_dependent,
                   "With --template: moment arms that change with the pose (polynomials in the joints' angles)");
  finger->add_option("--out", fargs->out, "Write the template to this file instead of stdout (not overwritten)");
  finger->add_flag("--force", fargs->force, "Overwrite the --out file");
  finger->callback([fargs, &exit_code] { exit_code = run_finger(*fargs); });

  auto targs = std::make_shared<TuneArgs>();
  auto* tune = app.add_subcommand(
      "tune",
      "Gain design: both laws' gains for a finger from the wanted closed-loop poles, with the poles and\n"
      "settling times predicted by (25)-(35) and the checks of that analysis (warnings when they fail)");
  add_finger_option(*tune, targs->finger);
  tune->add_option("--pole", targs->pole,
                   "Every joint's pole of (35) [rad/s] (default: the file's gains targets, else 4)")
      ->check(CLI::PositiveNumber);
  tune->add_option("--internal-pole", targs->internal_pole,
                   "Internal-tension loop rate [rad/s] (default: the tendon-space tension loop's)")
      ->check(CLI::PositiveNumber);
  tune->add_option("--rate", targs->rate_hz, "Control rate [Hz] (default 1000)")->check(CLI::PositiveNumber);
  tune->add_flag("--json", targs->json, "Print one JSON object");
  tune->add_option("--emit-cpp", targs->emit_cpp, "Also write the map, limits and gains as a C++ header");
  tune->add_option("--emit-namespace", targs->emit_namespace,
                   "The namespace of the --emit-cpp constants (one per finger when an image holds several)")
      ->capture_default_str()
      ->check([](const std::string& v) {
        bool ok = !v.empty() && (std::isalpha(static_cast<unsigned char>(v[0])) || v[0] == '_');
        for (char c : v) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
        static const char* const keywords[] = {
            "alignas",  "alignof", "and",       "asm",    "auto",      "bool",     "break",    "case",
            "catch",    "char",    "class",     "const",  "constexpr", "continue", "decltype", "default",
            "delete",   "do",      "double",    "else",   "enum",      "explicit", "export",   "extern",
            "false",    "float",   "for",       "friend", "goto",      "if",       "inline",   "int",
            "long",     "mutable", "namespace", "new",    "noexcept",  "not",      "nullptr",  "operator",
            "or",       "private", "protected", "public", "register",  "return",   "short",    "signed",
            "sizeof",   "static",  "struct",    "switch", "template",  "this",     "throw",    "true",
            "try",      "typedef", "typename",  "union",  "unsigned",  "using",    "virtual",  "void",
            "volatile", "while",   "xor"};
        for (const char* k : keywords) ok = ok && v != k;
        return ok ? std::string() : "not a C++ identifier: '" + v + "'";
      });
  tune->add_flag("--force", targs->force, "Overwrite the --emit-cpp file");
  tune->callback([targs, &exit_code] { exit_code = run_tune(*targs); });
}

}  // namespace tendon_cli
