#pragma once
// The paper's experiments on the simulated R2 index finger (host only):
// the step of sections 8.1-8.2 under either law, and the torque ramp of
// section 8.3.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "analysis.hpp"

namespace tendon_cli {

using Map = tendon::TendonMap<3, double>;
using Tda = tendon::TensionDistribution<3, double>;
using JointController = tendon::JointSpaceController<3, double>;
using TendonController = tendon::TendonSpaceController<3, double>;

/// The simulated R2 index finger with its tension distribution (exact
/// algorithm) and both laws' configurations, as the experiments use them.
struct Setup {
  tendon::sim::PlantConfig<3> plant;
  Map map;
  Tda tda;
  LoopModel model;
  GainChoice choice;
  JointController::Config joint_config;
  TendonController::Config tendon_config;
};

/// The R2 plant configuration (realistic sensors unless ideal_sensors),
/// the limits [f_min, f_max] [N] (UsageError if refused), and gains from
/// the rule: k_d = G(0)^-1, K of Table 1, u_max the rated voltage, 1 kHz.
Setup make_setup(double f_min, double f_max, GainRule rule, double rule_value, bool ideal_sensors);

/// Puts the plant at rest with the TDA's zero-torque preload.
void preload(tendon::sim::Plant<3>& plant, const Setup& s);

/// Settings of a step experiment.
struct StepSettings {
  Law law = Law::joint_space;
  Eigen::Vector3d target = Eigen::Vector3d(0.0, 45.0, 90.0) * (M_PI / 180.0);  // [rad]
  double duration = 8.0;       // [s]; the reference returns to zero at half of it
  double rate_hz = 1000.0;     // [Hz]
  double f_min = 8.9;          // [N] (section 5.2)
  double f_max = 178.0;        // [N]
  GainRule rule = GainRule::fastest_pole;
  double rule_value = 4.0;     // [rad/s], the gain rule's target (see GainRule)
  bool realtime = false;       // run on the wall clock
  bool ideal_sensors = false;  // no noise or quantisation
};

/// One controller tick of a logged run.
struct StepRow {
  double t;
  Eigen::Vector3d q, q_ref;
  Eigen::Vector4d f, u;
  double alpha;
};

/// A finished step run.
struct StepRun {
  StepSettings settings;
  std::vector<StepRow> rows;
  nlohmann::json report;  // the --json object
};

StepRun run_step(const StepSettings& s);
void write_step_csv(const StepRun& run, const std::string& path);

/// Settings of the torque ramp of section 8.3.
struct RampSettings {
  double peak = 3.0 * 0.1129848;  // 3 in-lb [N·m]
  double duration = 10.0;         // up for half, down for half [s]
  double rate_hz = 1000.0;
  double f_min = 4.4;             // 1 lb [N]
  double f_max = 36.0;            // 8 lb [N]
  GainRule rule = GainRule::fastest_pole;  // as for the step
  double rule_value = 4.0;
  bool ideal_sensors = false;
};

struct RampRow {
  double t;
  Eigen::Vector3d tau_ref, tau;
  Eigen::Vector4d f;
  double alpha;
};

struct RampRun {
  RampSettings settings;
  std::vector<RampRow> rows;
  nlohmann::json report;
};

RampRun run_torque_ramp(const RampSettings& s);
void write_ramp_csv(const RampRun& run, const std::string& path);

/// Runs the plotting script with /usr/bin/python3 (matplotlib); returns
/// false with a note on stderr when it cannot.
bool plot(const std::vector<std::string>& args);

}  // namespace tendon_cli
