#pragma once
// The paper's experiments on the simulated finger (host only): the step of
// sections 8.1-8.2 under either law on any finger (a finger file, or the
// built-in R2 index finger), and the torque ramp of section 8.3.

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "tendon/experiments/analysis.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/plants.hpp"

namespace tendon::experiments {

/// A simulated finger with its tension distribution (exact algorithm) and
/// both laws' configurations, as the experiments use them.
template <int N>
struct SetupT {
  tendon::sim::PlantConfig<N> plant;
  tendon::TendonMap<N, double> map;
  tendon::TensionDistribution<N, double> tda;
  LoopModel model;
  GainChoice choice;
  typename tendon::JointSpaceController<N, double>::Config joint_config;
  typename tendon::TendonSpaceController<N, double>::Config tendon_config;
  /// The moment arms over the joint range when they change with the pose
  /// (FingerSpec::R_terms): the controllers follow them tick by tick; `map`
  /// and `tda` are those at q = 0.
  std::optional<tendon::PoseMap<N, double, kMaxArmOrder>> arms;
  /// The stiffness law with its integrator designed (tendon::design_gains):
  /// sized for the file's tolerances (integrator_torque()), following the
  /// joint law's poles of (35); with_integrator() puts it in both laws.
  tendon::StiffnessSettings<N, double> integrator{};
  Eigen::Matrix<double, N, 1> integrator_poles = Eigen::Matrix<double, N, 1>::Zero();  // [rad/s]
};

/// The finger's plant (its sensors unless ideal_sensors), the limits
/// [f_min, f_max] [N] (Error if refused), and the gains: the finger
/// file's (explicit, or designed by tendon::design_gains from its targets),
/// else the rule's. k_d = G(0)^-1 unless the file says otherwise, K of the
/// file, u_max the rated voltage, 1 kHz. f.n() == N.
template <int N>
SetupT<N> make_setup(const FingerSpec& f, double f_min, double f_max, GainRule rule, double rule_value,
                     bool ideal_sensors);

/// A finger file (or "r2-index") as everything a C++ program needs to run
/// it, in one call: the plant's configuration, the map, the TDA on the
/// file's limits, and both laws' configurations with the gains tune
/// designs (the file's gains, else one k_p for every joint at 4 rad/s,
/// the experiments' default) and the tension floor on. Error if the file
/// is refused or its finger has another number of joints than N.
template <int N>
SetupT<N> load_setup(const std::string& name_or_path) {
  const FingerSpec f = load_finger(name_or_path);
  if (f.n() != N)
    throw Error(f.source + ": the finger has " + std::to_string(f.n()) + " joints, load_setup<" + std::to_string(N) +
                "> wants " + std::to_string(N));
  return make_setup<N>(f, f.f_min, f.f_max, GainRule::fastest_pole, 4.0, false);
}

/// Puts the plant at rest with the TDA's zero-torque preload.
template <int N>
void preload(tendon::sim::Plant<N>& plant, const SetupT<N>& s);
/// Puts the plant at rest with the tensions `controller` asks for at rest
/// (its preload_tensions(): the TDA's preload raised by the tension
/// floor's margin), as if it had been holding the finger.
template <int N, class Controller>
void preload(tendon::sim::Plant<N>& plant, const SetupT<N>& s, const Controller& controller) {
  preload(plant, s);
  const auto f = controller.preload_tensions();
  Eigen::Matrix<double, N + 1, 1> x;
  for (int i = 0; i < N + 1; ++i) x(i) = static_cast<double>(f(i)) / s.plant.tendon_stiffness(i);
  plant.set_actuator_position(x);
}
/// Turns the tension loop's feedforward off in both laws' configurations:
/// the tension loop as the paper wrote it.
template <int N>
void without_feedforward(SetupT<N>& s) {
  s.joint_config.tension.feedforward = 0;
  s.tendon_config.tension.feedforward = 0;
}
/// Turns the stiffness law's designed integrator on in both laws'
/// configurations (SetupT::integrator). Its designed response is the joint
/// law's (35); the tendon law's (27) is coupled, so there the integrator
/// also removes, slowly, the coupling's transient.
template <int N>
void with_integrator(SetupT<N>& s) {
  s.joint_config.stiffness = s.integrator;
  s.tendon_config.stiffness = s.integrator;
}
/// Turns the tension floor off in both laws' configurations.
template <int N>
void without_floor(SetupT<N>& s) {
  s.joint_config.floor = {};
  s.tendon_config.floor = {};
}

// The built-in R2 index finger, as the tests and the firmware's host generator use it.
using Map = tendon::TendonMap<3, double>;
using Tda = tendon::TensionDistribution<3, double>;
using JointController = tendon::JointSpaceController<3, double>;
using TendonController = tendon::TendonSpaceController<3, double>;
using Setup = SetupT<3>;

/// The built-in R2 finger's setup (make_setup<3>(builtin_finger(), ...)).
Setup make_setup(double f_min, double f_max, GainRule rule, double rule_value, bool ideal_sensors);

namespace experiments_detail {

// What step_with() asks of its controller beyond update() and tda(), as
// functions that other controller types (the processor-in-the-loop's
// remote controller, pil.hpp) overload where they are declared.
/// One tick of `controller` on the moment arms at the measured pose when
/// the finger's arms change with it (the library's controllers), else as
/// the controller runs (tendon::sim::tick).
template <class C, class A, class = void>
struct follows_pose : std::false_type {};
template <class C, class A>
struct follows_pose<C, A,
                    std::void_t<decltype(std::declval<C&>().update(
                        std::declval<const A&>(), std::declval<const typename C::Input&>(),
                        std::declval<const typename C::Reference&>(), std::declval<typename C::Output&>()))>>
    : std::true_type {};

template <class Controller, class Arms>
tendon::ControlStatus update_at_pose(Controller& controller, const Arms& arms, const typename Controller::Input& in,
                                     const typename Controller::Reference& ref, typename Controller::Output& out) {
  if (arms) {
    if constexpr (follows_pose<Controller, typename Arms::value_type>::value) {
      return controller.update(*arms, in, ref, out);
    } else {
      throw Error("this controller runs constant moment arms; the finger's change with the pose");
    }
  }
  return controller.update(in, ref, out);
}
/// A controller on the moment arms at the measured pose where the finger's
/// change with it (update_at_pose), for the loops that call
/// update(in, ref, out) (tendon::sim::run_simulated, LateTicks).
template <class Controller, class Arms>
struct AtPose {
  using Input = typename Controller::Input;
  using Output = typename Controller::Output;
  using Reference = typename Controller::Reference;
  using Scalar = typename Controller::Scalar;
  Controller& inner;
  const Arms& arms;
  tendon::ControlStatus update(const Input& in, const Reference& ref, Output& out) {
    return update_at_pose(inner, arms, in, ref, out);
  }
};

}  // namespace experiments_detail

extern template SetupT<3> make_setup<3>(const FingerSpec&, double, double, GainRule, double, bool);
extern template void preload<3>(tendon::sim::Plant<3>&, const SetupT<3>&);

/// Settings of a step experiment.
/// A run's progress: progress(done, total), in the run's own unit
/// (simulated seconds, runs), every 0.1 s of simulated time or per run.
using Progress = std::function<void(double, double)>;
/// Something the user should read before a run starts (one line, no newline).
using Notice = std::function<void(const std::string&)>;

/// The stiffness law's integrator as a controller ran (tendon::StiffnessSettings).
struct IntegratorFacts {
  double ki = 0;                  // [N·m/(rad·s)]; 0: off
  double integrator_limit = 0;    // [N·m]
  Eigen::VectorXd response_pole;  // per joint [rad/s]; 0: it integrates q_d - q
};

struct StepSettings {
  Law law = Law::joint_space;
  FingerSpec finger = builtin_finger();
  Eigen::VectorXd target;   // [rad]; empty: the finger's step_deg
  double duration = 8.0;    // [s]; the reference returns to zero at half of it
  double rate_hz = 1000.0;  // [Hz]
  double f_min = -1.0;      // [N]; negative: the finger's (R2: 8.9 N, section 5.2)
  double f_max = -1.0;      // [N]; negative: the finger's (R2: 178 N)
  GainRule rule = GainRule::fastest_pole;
  double rule_value = 4.0;      // [rad/s], the gain rule's target (see GainRule)
  bool realtime = false;        // run on the wall clock
  bool ideal_sensors = false;   // no noise or quantisation
  bool floor = true;            // the tension floor's margin (tendon::FloorSettings); false: the law as written
  bool feedforward = true;      // the tension loop's feedforward r f_d (tendon::TensionLoopSettings); false: none
  bool integrator = false;      // the stiffness law's designed integrator (with_integrator()); false: (22) as written
  PlantChoice plant;            // --plant native | reference | mujoco | mujoco-serial, or --mjcf
  double friction = 0;          // sheath friction mu theta on every tendon (PlantConfig::sheath_friction)
  bool correct_sheath = false;  // the readings corrected for `friction`, known (tendon::SheathSettings)
  Progress progress;            // called as the run goes, (simulated s, of s); empty: nothing
  Notice notice;                // a line to show before the run starts (a plant much slower than usual); empty: nothing
};

/// One controller tick of a logged run.
struct StepRow {
  double t;
  Eigen::VectorXd q, q_ref;  // [rad], one per joint
  Eigen::VectorXd f, u;      // [N], [V], one per tendon
  Eigen::VectorXd x;         // actuator travel, as the motor encoders read it [m], one per tendon (identify's log)
  double alpha;
  double margin = 0;  // the tension floor's margin along w [N]
};

/// What one joint did over one segment of the step, beside the analytic
/// closed loop ((35) or (27)) started from the simulated state at the step.
struct JointStepReport {
  double start_deg = 0, target_deg = 0;  // the segment's reference [deg]
  double settling_time = -1;             // simulated, 2% band; -1: not settled within the segment [s]
  double analytic_settling_time = -1;    // the analytic model's, unbounded horizon; -1: not within 120 s [s]
  double overshoot_deg = 0;              // beyond the target, in the direction of the step [deg]
  double wrong_way_deg = 0;              // against the direction of the step [deg]
  double analytic_wrong_way_deg = 0;     // the same of the analytic response [deg]
  double max_deviation_deg = 0;          // largest excursion for a joint that is not stepped [deg]
  bool stepped() const { return start_deg != target_deg; }
};

/// One segment of the step: out to the target, or back to zero.
struct StepSegmentReport {
  double t_start = 0;                       // [s]
  std::vector<JointStepReport> joints;      // one per joint, in the finger's order
  double tension_min = 0, tension_max = 0;  // true tensions over the segment [N]
  double margin_max = 0;                    // the tension floor's largest margin along w [N]
};

/// What a step run measured (its JSON form is to_json() in the program).
struct StepReport {
  Law law = Law::joint_space;
  std::string finger;                // the finger's name
  std::string finger_source;         // its file, or "built-in r2-index"
  std::vector<std::string> joints;   // joint names
  double rate_hz = 0, duration = 0;  // [Hz], [s]
  double f_min = 0, f_max = 0;       // [N]
  LoopModel model;                   // R, K, k_t, G(0), k_d of the analysis
  LawGain gain;                      // the law's k_p as its controller ran
  double kp_internal = 0;            // joint space: k_pi [V/N]; tendon space 0
  GainRule rule = GainRule::fastest_pole;
  std::string gain_rule;           // the rule in words
  Eigen::VectorXd analytic_poles;  // [rad/s], ascending
  bool wall_clock = false;         // ran on the wall clock: `timing` holds its lateness
  tendon::sim::LatenessStats timing;
  std::array<StepSegmentReport, 2> segments;  // out, back
  double max_deviation_from_analytic_deg = 0;
  tendon::FloorSettings<> floor;               // the tension floor as the controller ran
  tendon::TensionLoopSettings<> tension_loop;  // its feedforward and integral as the controller ran
  IntegratorFacts integrator;                  // the stiffness integrator as the controller ran
  std::string plant = "native";                // the plant (plant_name)
  double planning_f_min = 0;                   // the controller's TDA's f_min: f_min + floor.offset when on [N]
  double tension_tolerance = 0;                // unseen_tension(): the limits' tolerance [N]
};

/// The true tensions' extremes over both segments of a step [N].
inline std::pair<double, double> true_tension_range(const StepReport& r) {
  double lo = 1e300, hi = -1e300;
  for (const StepSegmentReport& s : r.segments) {
    lo = std::min(lo, s.tension_min);
    hi = std::max(hi, s.tension_max);
  }
  return {lo, hi};
}
/// Whether a step's true tensions stayed within its limits (tensions_within()).
inline bool tensions_within_limits(const StepReport& r) {
  const auto [lo, hi] = true_tension_range(r);
  return tensions_within(lo, hi, r.f_min, r.f_max, r.tension_tolerance);
}

/// A finished step run.
struct StepRun {
  StepSettings settings;  // as run: target, f_min and f_max resolved
  std::vector<StepRow> rows;
  StepReport report;
};

/// Fills in what a step's settings leave to the finger (the target, f_min,
/// f_max); Error, naming `command`, for a target of the wrong size.
void resolve_step_settings(StepSettings& s, const std::string& command);
/// Runs the step on s.finger (any N in 1..kMaxJoints).
StepRun run_step(const StepSettings& s);
/// The step on a finger of N joints (experiments_impl.hpp; one source per N).
template <int N>
StepRun run_step_n(const StepSettings& s);
/// A hand: several fingers, each with its own map, controller and plant,
/// stepped in one loop at one rate, each through the step of run_step()
/// (the same numbers as run alone).
struct HandSettings {
  std::vector<StepSettings> fingers;  // the same rate_hz and duration for all; realtime is not taken
  Progress progress;                  // (simulated s, of s); empty: nothing
};
/// What each finger did (as run_step() gives it) and what the hand's ticks
/// cost: the wall time of one tick of every finger, on this machine.
struct HandRun {
  std::vector<StepRun> fingers;
  std::vector<std::int64_t> fault_ticks;  // per finger: ticks whose status was neither ok nor scaled
  std::int64_t ticks = 0;
  double tick_p50_us = 0, tick_max_us = 0;  // [us]
};
/// Runs the hand (Error for an empty hand, fingers at different rates or
/// durations, or a finger run_step() refuses).
HandRun run_hand(const HandSettings& s);

/// One finger of a hand, its step tick by tick (experiments_impl.hpp).
class HandFinger {
 public:
  virtual ~HandFinger() = default;
  virtual std::int64_t ticks() const = 0;
  virtual tendon::ControlStatus tick(std::int64_t k) = 0;
  virtual StepRun finish() = 0;
};
template <int N>
std::unique_ptr<HandFinger> hand_finger_n(const StepSettings& s);

/// One row per tick: t, q0..q(N-1), qref0.., f0..fN, u0..uN, alpha (SI).
void write_step_csv(const StepRun& run, const std::string& path);

/// One plant's run of a plant comparison, beside the native plant's.
struct PlantComparisonRow {
  StepRun run;
  double max_angle_diff_deg = 0;  // the largest |q - q_native| over the ticks and joints [deg]
  double max_tension_diff_N = 0;  // the largest |f - f_native| over the ticks and tendons [N]
};

/// The same step and controller on the native plant, MuJoCo's twin and its
/// serial chain (in that order), each compared tick by tick with the first.
struct PlantComparison {
  std::vector<PlantComparisonRow> plants;
};

/// Runs s on the native, mujoco and mujoco-serial plants (s.plant.kind is
/// ignored; its timestep is MuJoCo's). `on_plant(kind)` is called before
/// each run. Error if MuJoCo is not built in.
PlantComparison compare_plants(const StepSettings& s, const std::function<void(PlantKind)>& on_plant = {});

/// Settings of the torque ramp of section 8.3: joint-space torque mode,
/// the finger on its surface (the finger file's `surface`), one joint's
/// torque ramped up and back down, the others' held at zero.
struct RampSettings {
  FingerSpec finger = builtin_finger();
  Progress progress;  // (simulated s, of s), the settling included; empty: nothing
  // Negative: the finger file's torque_ramp, else what the finger gives
  // (RampSpec); on R2 the paper's: proximal, 3 in-lb, [4.4, 36] N.
  int joint = -1;          // the joint ramped; else the one with the largest surface normal
  double peak = -1.0;      // [N·m]; else 4/3 of where the TDA begins to scale on that joint
  double f_min = -1.0;     // [N]; else the finger's f_min
  double f_max = -1.0;     // [N]; else the finger's f_max
  double duration = 10.0;  // up for half, down for half [s]
  double rate_hz = 1000.0;
  GainRule rule = GainRule::fastest_pole;  // as for the step
  double rule_value = 4.0;
  bool ideal_sensors = false;
  bool floor = true;        // as for the step
  bool feedforward = true;  // as for the step
  PlantChoice plant;        // as for the step
  double friction = 0;      // as for the step
  double settle = 2.0;      // [s] on the surface at the preload before the ramp, not recorded
  // The law's damping k_d in torque mode [V·s/m]. Negative: the finger
  // file's gains state it (explicit gains' joint k_d, or the design
  // target's kd), else 0. In torque mode k_d has no designed response to
  // serve, and the tension loop's error while the actuators move is
  // (G(0)^-1 + k_d) xdot / (k_p + r) (docs/api.md, "The tension floor"):
  // at 0 the motors' back EMF alone damps, and that error is half what the
  // step's k_d = G(0)^-1 leaves.
  double kd = -1.0;
};

struct RampRow {
  double t;
  Eigen::VectorXd tau_ref, tau;  // [N·m], one per joint
  Eigen::VectorXd f;             // [N], one per tendon, measured
  Eigen::VectorXd f_d;           // [N], one per tendon, requested
  Eigen::VectorXd f_finger;      // [N], one per tendon, true, where it reaches the finger (after the sheath)
  double f_true_min = 0;         // the least true tension [N]
  double f_true_max = 0;         // the largest true tension [N]
  Eigen::VectorXd f_true;        // [N], one per tendon, true, at the actuator
  Eigen::VectorXd x;             // actuator travel, as the motor encoders read it [m], one per tendon
  Eigen::VectorXd q;             // joint angles [rad], true
  double alpha;
  double margin = 0;  // the tension floor's margin along w [N]
};

/// What the torque ramp measured, from its first tick: the finger has
/// settled onto the surface at the preload before it (RampSettings::settle).
struct RampReport {
  std::string finger;               // the finger's name
  std::string finger_source;        // its file, or "built-in r2-index"
  std::vector<std::string> joints;  // joint names
  int joint = 0;                    // the joint ramped
  double rate_hz = 0;
  double f_min = 0, f_max = 0;  // [N]
  double peak = 0;              // peak reference torque [N·m]
  LoopModel model;
  LawGain gain;            // joint space
  double kp_internal = 0;  // [V/N]
  std::string gain_rule;
  double saturation_reference_torque = -1;  // ramped joint's reference at the first alpha < 1; -1: never [N·m]
  double saturation_reference_torque_predicted = -1;  // where the TDA alone scales first, at f_min [N·m]
  double saturation_reference_torque_planned = -1;    // the same at the controller's planning floor [N·m]
  // Where the moment arms change with the pose: the pose the predictions
  // are made at, where the run began to scale (else where the ramp began)
  // [deg]; empty for constant arms.
  Eigen::VectorXd prediction_pose_deg;
  tendon::FloorSettings<> floor;               // the tension floor as the controller ran
  tendon::TensionLoopSettings<> tension_loop;  // its feedforward and integral as the controller ran
  std::string plant = "native";                // the plant (plant_name)
  double planning_f_min = 0;                   // f_min + floor.offset when on [N]
  double tension_min = 0, tension_max = 0;     // measured [N]
  double true_tension_min = 0;                 // the plant's own [N]
  double true_tension_max = 0;                 // the plant's own [N]
  double tension_tolerance = 0;                // unseen_tension(): the limits' tolerance [N]
  double margin_max = 0;                       // the tension floor's largest margin along w [N]
  Eigen::VectorXd max_abs_torque;              // per joint, from measured tensions (4) [N·m]
  double max_abs_unramped_torque = 0;          // the largest of max_abs_torque over the joints not ramped [N·m]
  double max_error_to_scaled_solution = 0;     // ramped joint's |tau - alpha tau_ref| [N·m]
};

/// Whether a torque ramp's true tensions stayed within its limits (tensions_within()).
inline bool tensions_within_limits(const RampReport& r) {
  return tensions_within(r.true_tension_min, r.true_tension_max, r.f_min, r.f_max, r.tension_tolerance);
}

struct RampRun {
  RampSettings settings;  // as run: joint, peak, f_min and f_max resolved
  std::vector<RampRow> rows;
  RampReport report;
};

/// The torque ramp on s.finger (any N in 1..kMaxJoints).
RampRun run_torque_ramp(const RampSettings& s);
/// The torque ramp on a finger of N joints, s resolved (experiments_impl.hpp).
template <int N>
RampRun run_torque_ramp_n(const RampSettings& s);
/// One row per tick: t, tauref0.., tau0.., f0..fN, alpha (SI).
void write_ramp_csv(const RampRun& run, const std::string& path);

}  // namespace tendon::experiments
