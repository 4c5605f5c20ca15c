#include "faults.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "common.hpp"
#include "csv.hpp"
#include "experiments.hpp"

namespace tendon_cli {

namespace {

constexpr double kDeg = M_PI / 180.0;
using Plant = tendon::sim::Plant<3>;
using tendon::sim::SensorChannel;
using tendon::sim::SensorFault;
using tendon::sim::SensorFaultKind;

// How long a scenario's fault lasts.
enum class Window {
  whole_run,  // a permanent fault, set up before the run
  transient,  // set at fault_start, cleared at fault_end
  impact,     // set at fault_start, cleared kImpactDuration later
};

struct Scenario {
  const char* name;
  const char* description;
  Window window;
  // Changes the plant before the run (permanent faults).
  std::function<void(Setup&)> configure;
  // Sets the fault at fault_start (transient faults).
  std::function<void(Plant&)> set;
  // Clears it at fault_end.
  std::function<void(Plant&)> clear;
};

// The tendon the single-sensor faults hit: tendon 1 pulls the proximal
// joint into extension, the joint that carries the 45 deg step.
constexpr int kFaultyTendon = 1;

// Impacts: proximal-joint torque pulses that flex the finger; 0.5 N*m is
// a 5 N blow on the fingertip 10 cm from the knuckle.
constexpr double kImpactTorque = 0.5;        // [N*m]
constexpr double kLightImpactTorque = 0.05;  // [N*m]
constexpr double kImpactDuration = 0.02;     // [s]

void no_config(Setup&) {}
void no_action(Plant&) {}

std::vector<Scenario> scenarios() {
  std::vector<Scenario> v;
  v.push_back({"baseline", "no fault: the reference run", Window::whole_run, no_config, no_action, no_action});
  v.push_back({"tension_noise", "load-cell noise 2 N rms on every tendon (ten times the R2 preset's 0.2 N)",
               Window::whole_run, [](Setup& s) { s.plant.sensors.tension.noise_stddev.setConstant(2.0); }, no_action,
               no_action});
  v.push_back({"tension_bias", "load cell of tendon 1 reads 10 N high during the fault window", Window::transient,
               no_config,
               [](Plant& p) {
                 SensorFault f;
                 f.kind = SensorFaultKind::offset;
                 f.offset = 10.0;
                 p.set_sensor_fault(SensorChannel::tension, kFaultyTendon, f);
               },
               [](Plant& p) { p.clear_sensor_faults(); }});
  v.push_back({"tension_dropout", "load cell of tendon 1 reads NaN during the fault window", Window::transient,
               no_config,
               [](Plant& p) {
                 SensorFault f;
                 f.kind = SensorFaultKind::not_a_number;
                 p.set_sensor_fault(SensorChannel::tension, kFaultyTendon, f);
               },
               [](Plant& p) { p.clear_sensor_faults(); }});
  v.push_back({"tension_stuck", "load cell of tendon 1 repeats its last reading during the fault window",
               Window::transient, no_config,
               [](Plant& p) {
                 SensorFault f;
                 f.kind = SensorFaultKind::stuck;
                 p.set_sensor_fault(SensorChannel::tension, kFaultyTendon, f);
               },
               [](Plant& p) { p.clear_sensor_faults(); }});
  v.push_back({"angle_dropout", "proximal joint angle sensor reads NaN during the fault window", Window::transient,
               no_config,
               [](Plant& p) {
                 SensorFault f;
                 f.kind = SensorFaultKind::not_a_number;
                 p.set_sensor_fault(SensorChannel::joint_angle, 1, f);
               },
               [](Plant& p) { p.clear_sensor_faults(); }});
  v.push_back({"tension_dropout_two", "load cells of tendons 1 and 2 read NaN during the fault window",
               Window::transient, no_config,
               [](Plant& p) {
                 SensorFault f;
                 f.kind = SensorFaultKind::not_a_number;
                 p.set_sensor_fault(SensorChannel::tension, kFaultyTendon, f);
                 p.set_sensor_fault(SensorChannel::tension, kFaultyTendon + 1, f);
               },
               [](Plant& p) { p.clear_sensor_faults(); }});
  v.push_back({"voltage_saturation", "supply at 3 V instead of the rated 24 V (the controller still assumes 24 V)",
               Window::whole_run,
               [](Setup& s) {
                 for (auto& m : s.plant.motors) m.rated_voltage = 3.0;
               },
               no_action, no_action});
  v.push_back({"impact_light", "a 0.05 N*m flexing torque on the proximal joint for 20 ms at the fault start",
               Window::impact, no_config,
               [](Plant& p) { p.set_external_torque(Eigen::Vector3d(0.0, kLightImpactTorque, 0.0)); },
               [](Plant& p) { p.set_external_torque(Eigen::Vector3d::Zero()); }});
  v.push_back({"impact", "a 0.5 N*m flexing torque on the proximal joint for 20 ms at the fault start", Window::impact,
               no_config, [](Plant& p) { p.set_external_torque(Eigen::Vector3d(0.0, kImpactTorque, 0.0)); },
               [](Plant& p) { p.set_external_torque(Eigen::Vector3d::Zero()); }});
  v.push_back({"stiff_tendon", "tendon 1 30% stiffer than the others (91 kN/m instead of 70 kN/m)", Window::whole_run,
               [](Setup& s) { s.plant.tendon_stiffness(kFaultyTendon) *= 1.3; }, no_action, no_action});
  v.push_back({"weak_actuator",
               "actuator 1 30% weaker: torque and back-EMF constants at 70% (breaks the identical-actuator "
               "assumption behind (28))",
               Window::whole_run,
               [](Setup& s) {
                 auto& m = s.plant.motors[kFaultyTendon];
                 m.torque_constant *= 0.7;
                 m.back_emf_constant *= 0.7;
               },
               no_action, no_action});
  v.push_back({"hard_surface",
               "a table under the fingertip blocks the step half way; the finger presses on it until the "
               "reference returns",
               Window::whole_run,
               [](Setup& s) {
                 s.plant.surface.enabled = true;
                 // Half of normal . target: 0.095 * 45 deg + 0.050 * 90 deg = 0.153 m.
                 s.plant.surface.offset = 0.075;
               },
               no_action, no_action});
  return v;
}

const Scenario& find(const std::vector<Scenario>& all, const std::string& name) {
  for (const Scenario& s : all)
    if (name == s.name) return s;
  std::string known;
  for (const Scenario& s : all) known += std::string(known.empty() ? "" : ", ") + s.name;
  throw UsageError("unknown fault scenario '" + name + "' (known: " + known + ")");
}

FaultRun run(const Scenario& sc, const FaultSettings& st, const std::vector<FaultRow>* baseline) {
  Setup setup = make_setup(st.f_min, st.f_max, st.rule, st.rule_value, false);
  setup.joint_config.safety.slack_guard_gain = st.slack_guard;
  setup.joint_config.safety.lock_gain = setup.joint_config.gains.kd * st.lock_pole;
  sc.configure(setup);
  Plant plant(setup.plant);
  preload(plant, setup);
  auto controller = *JointController::create(setup.tda, setup.joint_config);

  const double dt = 1e-3;
  const auto ticks = static_cast<std::int64_t>(st.duration / dt + 0.5);
  const auto k_on = static_cast<std::int64_t>(st.fault_start / dt + 0.5);
  const bool transient = sc.window != Window::whole_run;
  const double window = sc.window == Window::impact ? kImpactDuration : st.fault_end - st.fault_start;
  const auto k_off = k_on + static_cast<std::int64_t>(window / dt + 0.5);
  const auto k_back = static_cast<std::int64_t>(st.step_back / dt + 0.5);

  FaultRun out;
  FaultResult& r = out.result;
  r.name = sc.name;
  r.description = sc.description;
  r.fault_start = transient ? st.fault_start : 0.0;
  r.fault_end = transient ? static_cast<double>(k_off) * dt : st.duration;
  out.rows.reserve(static_cast<std::size_t>(ticks));

  JointController::Input in;
  JointController::Output o;
  JointController::Reference ref;
  ref.mode = tendon::ControlMode::stiffness;
  double u_plant = 1e300;
  for (const auto& m : setup.plant.motors) u_plant = std::min(u_plant, m.rated_voltage);
  r.tension_min = r.commanded_min = 1e300;
  r.tension_max = r.commanded_max = -1e300;
  std::int64_t slack_ticks = 0;
  for (std::int64_t k = 0; k < ticks; ++k) {
    if (transient && k == k_on) sc.set(plant);
    if (transient && k == k_off) sc.clear(plant);
    ref.q_d = k < k_back ? st.target : Eigen::Vector3d::Zero();
    const tendon::ControlStatus status = tendon::sim::tick(plant, controller, in, ref, o, dt);
    FaultRow row;
    row.t = static_cast<double>(k + 1) * dt;
    row.q = plant.state().q;
    row.q_d = ref.q_d;
    row.f = plant.state().tension;
    row.f_read = in.tension;
    row.f_d = o.f_d;
    row.u = o.u;
    row.surface_force = plant.state().surface_force;
    row.status = status;
    row.fault_active = transient ? (k >= k_on && k < k_off) : true;
    out.rows.push_back(row);

    r.tension_min = std::min(r.tension_min, row.f.minCoeff());
    r.tension_max = std::max(r.tension_max, row.f.maxCoeff());
    r.commanded_min = std::min(r.commanded_min, row.f_d.minCoeff());
    r.commanded_max = std::max(r.commanded_max, row.f_d.maxCoeff());
    if (row.f.minCoeff() < st.f_min / 2) {
      ++slack_ticks;
      if (k >= k_off) r.slack_after_fault_ms += dt * 1e3;
    }
    r.surface_force_max = std::max(r.surface_force_max, row.surface_force);
    if (!o.u.allFinite()) ++r.nonfinite_commands;
    if (status == tendon::ControlStatus::sensor_fault || status == tendon::ControlStatus::reference_fault)
      ++r.fault_ticks;
    if (o.saturated > 0) ++r.saturated_ticks;
    if ((o.u.cwiseAbs().array() > u_plant).any()) ++r.plant_saturated_ticks;
  }
  r.slack_ms = static_cast<double>(slack_ticks) * dt * 1e3;

  // Recovery: the last tick outside the band, judged from fault_end.
  const double band = st.band * st.target.cwiseAbs().maxCoeff();
  const double judge_from = st.fault_end;
  double last_outside = judge_from;
  for (std::size_t k = 0; k < out.rows.size(); ++k) {
    const FaultRow& row = out.rows[k];
    const double e = (row.q - row.q_d).cwiseAbs().maxCoeff();
    if (row.t >= judge_from && e > band) last_outside = row.t;
    if (baseline != nullptr && k < baseline->size())
      r.max_deviation_deg = std::max(r.max_deviation_deg, (row.q - (*baseline)[k].q).cwiseAbs().maxCoeff() / kDeg);
  }
  if (!out.rows.empty()) r.final_error_deg = (out.rows.back().q - out.rows.back().q_d).cwiseAbs().maxCoeff() / kDeg;
  r.recovered = st.duration - last_outside >= st.settle_hold;
  r.recovery_s = r.recovered ? last_outside - judge_from : -1.0;
  return out;
}

}  // namespace

std::vector<std::string> fault_scenario_names() {
  std::vector<std::string> names;
  for (const Scenario& s : scenarios()) names.push_back(s.name);
  return names;
}

FaultRun run_fault_scenario(const std::string& name, const FaultSettings& s) {
  const auto all = scenarios();
  const Scenario& sc = find(all, name);
  const FaultRun base = run(all.front(), s, nullptr);
  return run(sc, s, &base.rows);
}

std::vector<FaultResult> run_fault_scenarios(const FaultSettings& s) {
  const auto all = scenarios();
  const FaultRun base = run(all.front(), s, nullptr);
  std::vector<FaultResult> v;
  for (const Scenario& sc : all) v.push_back(run(sc, s, &base.rows).result);
  return v;
}

void write_fault_csv(const FaultRun& run, const std::string& path) {
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", 3), indexed("qd", 3), indexed("f", 4), indexed("fread", 4), indexed("fd", 4),
          indexed("u", 4), "surface", "status", "fault");
  for (const FaultRow& r : run.rows)
    csv.row(r.t, r.q, r.q_d, r.f, r.f_read, r.f_d, r.u, r.surface_force, tendon::to_string(r.status),
            r.fault_active ? 1 : 0);
}

}  // namespace tendon_cli
