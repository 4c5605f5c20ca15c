#include "tendon/experiments/faults.hpp"

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/csv.hpp"
#include "experiment_joints.hpp"  // generated
#include "tendon/experiments/experiments.hpp"

namespace tendon::experiments {

FaultSettings fault_settings(const FingerSpec& finger, FaultSettings s) {
  s.finger = finger;
  s.target = finger.step_deg * (M_PI / 180.0);
  s.f_min = finger.f_min;
  s.f_max = finger.f_max;
  return s;
}

std::vector<std::string> fault_scenario_names() {
  return {"baseline",      "tension_noise",       "tension_bias",       "tension_dropout", "tension_stuck",
          "angle_dropout", "tension_dropout_two", "voltage_saturation", "impact_light",    "impact",
          "stiff_tendon",  "weak_actuator",       "hard_surface",       "jitter",          "stall_5ms",
          "stall_20ms",    "stall_100ms",         "stall_1000ms"};
}

std::vector<FaultRun> run_fault_runs(const std::vector<std::string>& names, const FaultSettings& s, bool keep_rows) {
  const int n = s.finger.n();
  if (s.target.size() != n)
    throw Error("faults: " + std::to_string(s.target.size()) + " target angles for " + std::to_string(n) + " joints");
  return with_joints(n, [&](auto k) -> std::vector<FaultRun> {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_fault_runs_n<kN>(names, s, keep_rows);
    } else {
      throw Error("faults: '" + s.finger.name + "' has " + std::to_string(kN) +
                  " joints; this build compiles the experiments for " + kExperimentJointList +
                  " joints only (CMake option TENDON_EXPERIMENT_JOINTS)");
    }
  });
}

FaultRun run_fault_scenario(const std::string& name, const FaultSettings& s) {
  return std::move(run_fault_runs({name}, s, true).front());
}

std::vector<FaultResult> run_fault_scenarios(const FaultSettings& s) {
  std::vector<FaultResult> v;
  for (FaultRun& r : run_fault_runs(fault_scenario_names(), s, false)) v.push_back(std::move(r.result));
  return v;
}

void write_fault_csv(const FaultRun& run, const std::string& path) {
  const int n = run.rows.empty() ? 0 : static_cast<int>(run.rows.front().q.size());
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", n), indexed("qd", n), indexed("f", n + 1), indexed("fread", n + 1), indexed("fd", n + 1),
          indexed("u", n + 1), "surface", "status", "fault", indexed("x", n + 1));
  for (const FaultRow& r : run.rows)
    csv.row(r.t, r.q, r.q_d, r.f, r.f_read, r.f_d, r.u, r.surface_force, tendon::to_string(r.status),
            r.fault_active ? 1 : 0, r.x);
}

}  // namespace tendon::experiments
