#pragma once
// Fault scenarios on a simulated finger (host only; the built-in R2 index
// finger or a finger file): the joint-space controller (30) in stiffness
// mode (22), with the gains and setup of the step experiment, against
// sensor faults, actuator faults, an impact, a mismatched tendon and a hard
// surface. docs/faults.md states what the controller promises under each
// and the measured figures.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <tendon/status.hpp>

#include "tendon/experiments/analysis.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/latency.hpp"
#include "tendon/experiments/plants.hpp"

namespace tendon::experiments {

/// The timeline and limits every scenario shares. The defaults are the
/// built-in R2 finger's; fault_settings(finger) gives another finger's.
struct FaultSettings {
  FingerSpec finger = builtin_finger();  // its `faults` block picks the joint, tendon and impacts (FaultSpec)
  Eigen::VectorXd target = Eigen::Vector3d(0.0, 45.0, 90.0) * (M_PI / 180.0);  // step at t = 0 [rad]
  double step_back = 2.5;                                                      // the reference returns to zero [s]
  double fault_start = 2.0;                                                    // a transient fault is set [s]
  double fault_end = 3.0;  // and cleared [s]; recovery is judged from here
  double duration = 6.0;   // [s]
  double f_min = 8.9;      // [N] (section 5.2)
  double f_max = 178.0;    // [N]
  GainRule rule = GainRule::fastest_pole;
  double rule_value = 4.0;        // [rad/s]
  double band = 0.02;             // recovery band, as a fraction of the largest step of the reference
  double settle_hold = 0.5;       // the band must hold for at least this long before the end [s]
  double slack_guard = 2.0;       // SafetySettings::slack_guard_gain of the joint-space law [V/N]
  double lock_pole = 100.0;       // actuator lock, lock_gain = kd * lock_pole (0: off) [rad/s]
  bool floor = true;              // the tension floor's margin (tendon::FloorSettings); false: the law as written
  bool feedforward = true;        // the tension loop's feedforward (tendon::TensionLoopSettings); false: none
  bool integrator = false;        // the stiffness law's designed integrator (with_integrator()); false: none
  bool tolerance_margin = false;  // the floor's offset also covers the file's load-cell tolerances (tolerance_margin())
  PlantChoice plant;              // --plant native | reference | mujoco | mujoco-serial
  bool baseline = true;           // also run the fault-free baseline for max_deviation_deg (false: 0, one run less)
  LatencyHistogram latency;       // the jitter scenario's wake-up latency; empty: builtin_latency()
  std::uint64_t timing_seed = 1;  // the jitter scenario's draws
  double stall_at = -1;           // when the stalls begin [s]; negative: the tick after step_back
  double watchdog = 0.05;         // the drive's watchdog: no command for this long holds the actuators [s]; 0: off
  // While the watchdog holds, each drive keeps its tendon at the planning
  // floor at least (tendon::sim::DriveHold; drive_hold()); false: it holds
  // position only, as a brake.
  bool hold_tension = true;
};

/// `s` (by default FaultSettings' defaults) on `finger`: the finger, its
/// step target and its limits; the timeline and gains stay as `s` has them.
FaultSettings fault_settings(const FingerSpec& finger, FaultSettings s = {});

/// One controller tick of a fault run (plant values after the tick's period).
struct FaultRow {
  double t = 0;              // [s]
  Eigen::VectorXd q, q_d;    // true joint angles, reference [rad], one per joint
  Eigen::VectorXd f;         // true tensions [N], one per tendon
  Eigen::VectorXd f_read;    // tension readings the controller got [N]
  Eigen::VectorXd f_d;       // commanded tensions (TDA) [N]
  Eigen::VectorXd u;         // motor commands [V]
  Eigen::VectorXd x;         // actuator travel, as the motor encoders read it [m]
  double surface_force = 0;  // [N]
  tendon::ControlStatus status = tendon::ControlStatus::ok;
  bool fault_active = false;  // inside the scenario's fault window
};

/// What one scenario measured. Definitions (docs/faults.md):
/// - tension_min / tension_max: extremes of the true tensions over the run;
/// - commanded_min / commanded_max: extremes of the TDA's f_d over the run;
/// - slack_ms: time (1 kHz samples) with any true tension below f_min / 2;
/// - nonfinite_commands: ticks whose command u held a NaN or an infinity;
/// - max_deviation_deg: largest difference of any joint angle from the
///   fault-free baseline run at the same tick;
/// - recovered: from some time t_r >= fault_end to the end of the run, and
///   for at least settle_hold, every joint is within band * (the largest
///   step of the reference) of its reference; recovery_s = t_r - fault_end
///   (-1 when not recovered).
struct FaultResult {
  std::string name;
  std::string description;
  double fault_start = 0, fault_end = 0;  // the window the fault is active in [s]
  double tension_min = 0, tension_max = 0;
  double commanded_min = 0, commanded_max = 0;
  double slack_ms = 0;
  std::int64_t nonfinite_commands = 0;
  std::int64_t fault_ticks = 0;            // ticks with status sensor_fault or reference_fault
  std::int64_t saturated_ticks = 0;        // ticks with a command at the controller's u_max
  std::int64_t plant_saturated_ticks = 0;  // ticks with a command beyond the plant's rated voltage
  bool recovered = false;
  double recovery_s = -1;
  double max_deviation_deg = 0;     // largest |q - q_baseline| of any joint: the fault's effect on the motion [deg]
  double final_error_deg = 0;       // largest |q - q_d| at the end [deg]
  double slack_after_fault_ms = 0;  // the part of slack_ms after the fault window ended
  std::int64_t watchdog_trips = 0;  // times the drive's watchdog held the actuators (late ticks)
  double max_interval_ms = 0;       // longest time between two controller ticks [ms]
  double surface_force_max = 0;     // largest surface reaction [N]
};

struct FaultRun {
  FaultResult result;
  std::vector<FaultRow> rows;
};

/// The scenario names, in the order run_fault_scenarios() runs them.
std::vector<std::string> fault_scenario_names();

/// Runs one scenario (Error for an unknown name).
FaultRun run_fault_scenario(const std::string& name, const FaultSettings& s = {});

/// Runs every scenario.
std::vector<FaultResult> run_fault_scenarios(const FaultSettings& s = {});

/// Runs the named scenarios against one fault-free baseline, in order
/// (Error for an unknown name, before any run); rows kept if asked.
std::vector<FaultRun> run_fault_runs(const std::vector<std::string>& names, const FaultSettings& s, bool keep_rows);

/// The same on a finger of N joints (faults_impl.hpp; one source per N).
template <int N>
std::vector<FaultRun> run_fault_runs_n(const std::vector<std::string>& names, const FaultSettings& s, bool keep_rows);

/// One row per tick: t, q0.., qd0.., f0..fN, fread0.., fd0.., u0..,
/// surface, status (its name), fault (1 inside the fault window) (SI).
void write_fault_csv(const FaultRun& run, const std::string& path);

}  // namespace tendon::experiments
