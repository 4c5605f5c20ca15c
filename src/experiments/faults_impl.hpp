#pragma once
// The per-N part of the fault scenarios (faults.hpp): the scenarios on a
// finger of N joints. Included by the generated experiments_<N>.cpp, each
// of which instantiates run_fault_runs_n for its one N.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/faults.hpp"

namespace tendon::experiments {

namespace faults_detail {

// How long a scenario's fault lasts.
enum class Window {
  whole_run,  // a permanent fault, set up before the run
  transient,  // set at fault_start, cleared at fault_end
  impact,     // set at fault_start, cleared kImpactDuration later
  stall,      // the tick after the reference steps back wakes Scenario::stall late
};

constexpr double kImpactDuration = 0.02;  // [s]
constexpr double kBias = 10.0;            // tension_bias's offset [N]
constexpr double kDeg = M_PI / 180.0;

// What the scenarios act on, resolved from the finger's FaultSpec.
struct Plan {
  int joint = 0;                        // angle dropout, impacts
  int tendon = 0;                       // single-sensor, stiffness and actuator faults
  int second = 1;                       // the other lost load cell of tension_dropout_two
  double direction = 1;                 // the impacts push the joint this way (its step's)
  double impact = 0, light_impact = 0;  // [N·m]
  double surface_offset = 0;            // [m]
  double noise = 0;                     // tension_noise's standard deviation [N]
  double low_voltage = 0;               // voltage_saturation's supply [V]
};

template <int N>
struct Scenario {
  std::string name;
  std::string description;
  Window window;
  std::function<void(SetupT<N>&)> configure;          // changes the plant before the run (permanent faults)
  std::function<void(tendon::sim::Plant<N>&)> set;    // sets the fault at fault_start (transient faults)
  std::function<void(tendon::sim::Plant<N>&)> clear;  // clears it at fault_end
  std::function<std::int64_t(std::int64_t)> lateness =
      {};            // [ns] of the tick due at deadline d (tendon::sim::LateTicks)
  double stall = 0;  // Window::stall's length [s]
};

inline std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

template <int N>
Plan plan_of(const FaultSettings& st, const SetupT<N>& s) {
  const FingerSpec& f = st.finger;
  const FaultSpec& spec = f.faults;
  Plan p;
  Eigen::Index j = 0;
  st.target.cwiseAbs().maxCoeff(&j);
  p.joint = static_cast<int>(j);
  if (!spec.joint.empty())
    p.joint = static_cast<int>(std::find(f.joints.begin(), f.joints.end(), spec.joint) - f.joints.begin());
  p.direction = st.target(p.joint) < 0.0 ? -1.0 : 1.0;
  // The tendon that pulls the joint hardest against its step.
  Eigen::Index t = 0;
  (s.map.R().row(p.joint) * p.direction).minCoeff(&t);
  p.tendon = spec.tendon >= 0 ? spec.tendon : static_cast<int>(t);
  p.second = (p.tendon + 1) % (N + 1);
  // The joint's strength: the largest torque the limits allow along it.
  typename tendon::TensionDistribution<N, double>::Result r;
  Eigen::Matrix<double, N, 1> big = Eigen::Matrix<double, N, 1>::Zero();
  big(p.joint) = 1.0e3 * p.direction;
  (void)s.tda.solve(big, r);
  const double strength = r.alpha * 1.0e3;
  p.impact = spec.impact > 0.0 ? spec.impact : 0.4 * strength;
  p.light_impact = spec.light_impact > 0.0 ? spec.light_impact : 0.04 * strength;
  p.surface_offset =
      spec.surface_offset > 0.0 ? spec.surface_offset : 0.5 * std::abs(s.plant.surface.normal.dot(st.target));
  p.noise = std::max(10.0 * s.plant.sensors.tension.noise_stddev.maxCoeff(), 0.01 * st.f_max);
  double rated = 1e300;
  for (const auto& m : s.plant.motors) rated = std::min(rated, m.rated_voltage);
  p.low_voltage = rated / 8.0;
  return p;
}

template <int N>
std::vector<Scenario<N>> scenarios(const Plan& p, const FaultSettings& st, const SetupT<N>& s) {
  const FingerSpec& f = st.finger;
  using Plant = tendon::sim::Plant<N>;
  using tendon::sim::SensorChannel;
  using tendon::sim::SensorFault;
  using tendon::sim::SensorFaultKind;
  auto none = [](SetupT<N>&) {};
  auto nothing = [](Plant&) {};
  auto clear = [](Plant& pl) { pl.clear_sensor_faults(); };
  auto lose = [](Plant& pl, int tendon, SensorFaultKind kind, double offset) {
    SensorFault fault;
    fault.kind = kind;
    fault.offset = offset;
    pl.set_sensor_fault(SensorChannel::tension, tendon, fault);
  };
  const std::string joint = f.joints[static_cast<std::size_t>(p.joint)];
  const std::string tendon = "tendon " + std::to_string(p.tendon);
  double rated = 1e300;
  for (const auto& m : s.plant.motors) rated = std::min(rated, m.rated_voltage);
  const double kt = s.plant.tendon_stiffness(p.tendon);
  Eigen::Matrix<double, N, 1> heavy = Eigen::Matrix<double, N, 1>::Zero(), light = heavy;
  heavy(p.joint) = p.direction * p.impact;
  light(p.joint) = p.direction * p.light_impact;
  std::vector<Scenario<N>> v;
  v.push_back({"baseline", "no fault: the reference run", Window::whole_run, none, nothing, nothing});
  v.push_back({"tension_noise", "load-cell noise " + num(p.noise) + " N rms on every tendon", Window::whole_run,
               [n = p.noise](SetupT<N>& c) { c.plant.sensors.tension.noise_stddev.setConstant(n); }, nothing, nothing});
  v.push_back({"tension_bias", "load cell of " + tendon + " reads " + num(kBias) + " N high during the fault window",
               Window::transient, none, [=](Plant& pl) { lose(pl, p.tendon, SensorFaultKind::offset, kBias); }, clear});
  v.push_back({"tension_dropout", "load cell of " + tendon + " reads NaN during the fault window", Window::transient,
               none, [=](Plant& pl) { lose(pl, p.tendon, SensorFaultKind::not_a_number, 0.0); }, clear});
  v.push_back({"tension_stuck", "load cell of " + tendon + " repeats its last reading during the fault window",
               Window::transient, none, [=](Plant& pl) { lose(pl, p.tendon, SensorFaultKind::stuck, 0.0); }, clear});
  v.push_back({"angle_dropout", joint + " joint angle sensor reads NaN during the fault window", Window::transient,
               none,
               [=](Plant& pl) {
                 SensorFault fault;
                 fault.kind = SensorFaultKind::not_a_number;
                 pl.set_sensor_fault(SensorChannel::joint_angle, p.joint, fault);
               },
               clear});
  v.push_back({"tension_dropout_two",
               "load cells of tendons " + std::to_string(p.tendon) + " and " + std::to_string(p.second) +
                   " read NaN during the fault window",
               Window::transient, none,
               [=](Plant& pl) {
                 lose(pl, p.tendon, SensorFaultKind::not_a_number, 0.0);
                 lose(pl, p.second, SensorFaultKind::not_a_number, 0.0);
               },
               clear});
  v.push_back({"voltage_saturation",
               "supply at " + num(p.low_voltage) + " V instead of the rated " + num(rated) +
                   " V (the controller still assumes " + num(rated) + " V)",
               Window::whole_run,
               [lv = p.low_voltage](SetupT<N>& c) {
                 for (auto& m : c.plant.motors) m.rated_voltage = lv;
               },
               nothing, nothing});
  v.push_back({"impact_light",
               "a " + num(p.light_impact) + " N*m torque on the " + joint + " joint, the way of its step, for 20 ms " +
                   "at the fault start",
               Window::impact, none, [=](Plant& pl) { pl.set_external_torque(light); },
               [](Plant& pl) { pl.set_external_torque(Eigen::Matrix<double, N, 1>::Zero()); }});
  v.push_back({"impact",
               "a " + num(p.impact) + " N*m torque on the " + joint + " joint, the way of its step, for 20 ms at the " +
                   "fault start",
               Window::impact, none, [=](Plant& pl) { pl.set_external_torque(heavy); },
               [](Plant& pl) { pl.set_external_torque(Eigen::Matrix<double, N, 1>::Zero()); }});
  v.push_back(
      {"stiff_tendon",
       tendon + " 30% stiffer than the others (" + num(1.3 * kt / 1e3) + " kN/m instead of " + num(kt / 1e3) + " kN/m)",
       Window::whole_run, [t = p.tendon](SetupT<N>& c) { c.plant.tendon_stiffness(t) *= 1.3; }, nothing, nothing});
  v.push_back({"weak_actuator",
               "actuator " + std::to_string(p.tendon) +
                   " 30% weaker: torque and back-EMF constants at 70% (breaks the identical-actuator assumption "
                   "behind (28))",
               Window::whole_run,
               [t = p.tendon](SetupT<N>& c) {
                 auto& m = c.plant.motors[static_cast<std::size_t>(t)];
                 m.torque_constant *= 0.7;
                 m.back_emf_constant *= 0.7;
               },
               nothing, nothing});
  v.push_back({"hard_surface",
               "a table " + num(p.surface_offset) +
                   " m along the surface normal blocks the step; the finger presses on it until the reference returns",
               Window::whole_run,
               [o = p.surface_offset](SetupT<N>& c) {
                 c.plant.surface.enabled = true;
                 c.plant.surface.offset = o;
               },
               nothing, nothing});
  // Late ticks: the plant runs on with the last command while the loop is
  // late, and the controller is told the measured interval.
  const LatencyHistogram* hist = st.latency.total() > 0 ? &st.latency : &builtin_latency();
  char jitter[200];
  std::snprintf(jitter, sizeof jitter,
                "every tick wakes late by a draw from %s (p50 %.0f us, p99 %.0f us, max %.1f ms)", hist->source.c_str(),
                1e-3 * static_cast<double>(hist->quantile(0.5)), 1e-3 * static_cast<double>(hist->quantile(0.99)),
                1e-6 * static_cast<double>(hist->quantile(1.0)));
  v.push_back(
      {"jitter", jitter, Window::whole_run, none, nothing, nothing, [hist, seed = st.timing_seed](std::int64_t d) {
         return hist->draw(uniform_of(seed, static_cast<std::uint64_t>(d)));
       }});
  const double stall_at = st.stall_at >= 0.0 ? st.stall_at : st.step_back + 1e-3;
  const auto due = static_cast<std::int64_t>(stall_at / 1e-3 + 0.5);
  for (int ms : {5, 20, 100, 1000}) {
    v.push_back({"stall_" + std::to_string(ms) + "ms",
                 st.stall_at >= 0.0 ? "the tick due at " + num(stall_at) + " s wakes " + std::to_string(ms) +
                                          " ms late: the plant runs on the last command"
                                    : "the tick after the reference steps back wakes " + std::to_string(ms) +
                                          " ms late: the plant runs on the step's first command",
                 Window::stall, none, nothing, nothing,
                 [due, ns = std::int64_t{ms} * 1000000](std::int64_t d) { return d == due ? ns : std::int64_t{0}; },
                 1e-3 * ms});
  }
  return v;
}

/// The drives' hold under the watchdog (tendon::sim::DriveHold): position,
/// and where a tendon reads below the controller's planning floor a tension
/// loop to that floor, the file's stall voltage fed forward. Its pole,
/// k_t gain G(0) with no damping beyond the motor's back EMF, is the
/// actuator lock's (min(100 rad/s, a third of the motor's mechanical
/// pole)), well above the laws' tension loops (30 rad/s on R2): no joint
/// loop runs around it to be kept apart from, and it has to catch a
/// tendon the finger coasts away from. Position only unless `tension`.
template <int N, class Controller>
tendon::sim::DriveHold drive_hold(const SetupT<N>& s, const Controller& c, bool tension) {
  tendon::sim::DriveHold h;
  if (!tension) return h;
  h.tension = static_cast<double>(c.tda().limits().f_min);
  h.stall_voltage = s.tendon_config.floor.stall_voltage;
  // lock_gain = lock pole / G(0), so k_t gain G(0) = the lock pole.
  h.gain = s.joint_config.safety.lock_gain / s.model.tendon_stiffness;
  h.damping = 0.0;
  return h;
}

template <int N>
FaultRun run_one(const Scenario<N>& sc, const FaultSettings& st, const SetupT<N>& base_setup,
                 const std::vector<FaultRow>* baseline) {
  using Controller = tendon::JointSpaceController<N, double>;
  using JointVector = Eigen::Matrix<double, N, 1>;
  SetupT<N> setup = base_setup;
  sc.configure(setup);
  tendon::sim::Plant<N> plant(setup.plant);
  auto controller = *Controller::create(setup.tda, setup.joint_config);
  preload(plant, setup, controller);

  const double dt = 1e-3;
  const auto ticks = static_cast<std::int64_t>(st.duration / dt + 0.5);
  const auto k_on = static_cast<std::int64_t>(st.fault_start / dt + 0.5);
  const bool transient = sc.window != Window::whole_run && sc.window != Window::stall;
  const double window = sc.window == Window::impact ? kImpactDuration : st.fault_end - st.fault_start;
  const auto k_off = k_on + static_cast<std::int64_t>(window / dt + 0.5);
  const auto k_back = static_cast<std::int64_t>(st.step_back / dt + 0.5);

  FaultRun out;
  FaultResult& r = out.result;
  r.name = sc.name;
  r.description = sc.description;
  r.fault_start = transient ? st.fault_start : 0.0;
  r.fault_end = transient ? static_cast<double>(k_off) * dt : st.duration;
  if (sc.window == Window::stall) {
    r.fault_start = st.stall_at >= 0.0 ? static_cast<double>(static_cast<std::int64_t>(st.stall_at / dt + 0.5)) * dt
                                       : static_cast<double>(k_back + 1) * dt;
    r.fault_end = r.fault_start + sc.stall;
  }
  const auto k_stall_on = static_cast<std::int64_t>(r.fault_start / dt + 0.5);
  const auto k_stall_off = static_cast<std::int64_t>(r.fault_end / dt + 0.5);
  // The controller follows the measured pose where the arms change with it.
  using Ticked = experiments_detail::AtPose<Controller, decltype(setup.arms)>;
  Ticked ticked{controller, setup.arms};
  tendon::sim::LateTicks<tendon::sim::Plant<N>, Ticked> clock(1.0 / dt, sc.lateness);
  clock.set_watchdog(static_cast<std::int64_t>(std::llround(st.watchdog * 1e9)),
                     drive_hold(setup, controller, st.hold_tension));
  tendon::ControlStatus status = tendon::ControlStatus::ok;
  out.rows.reserve(static_cast<std::size_t>(ticks));

  typename Controller::Input in;
  typename Controller::Output o;
  typename Controller::Reference ref;
  ref.mode = tendon::ControlMode::stiffness;
  const JointVector target = st.target;
  double u_plant = 1e300;
  for (const auto& m : setup.plant.motors) u_plant = std::min(u_plant, m.rated_voltage);
  r.tension_min = r.commanded_min = 1e300;
  r.tension_max = r.commanded_max = -1e300;
  std::int64_t slack_ticks = 0;
  for (std::int64_t k = 0; k < ticks; ++k) {
    if (transient && k == k_on) sc.set(plant);
    if (transient && k == k_off) sc.clear(plant);
    ref.q_d = k < k_back ? target : JointVector::Zero();
    const int ran = clock.advance(plant, ticked, in, ref, o, (k + 1) * clock.period_ns(), status);
    FaultRow row;
    row.t = static_cast<double>(k + 1) * dt;
    row.q = plant.state().q;
    row.q_d = ref.q_d;
    row.f = plant.state().tension;
    row.f_read = in.tension;
    row.x = plant.sensors().actuator_position;
    row.f_d = o.f_d;
    row.u = o.u;
    row.surface_force = plant.state().surface_force;
    row.status = status;
    row.fault_active = sc.window == Window::stall ? (k >= k_stall_on && k < k_stall_off)
                       : transient                ? (k >= k_on && k < k_off)
                                                  : true;

    r.tension_min = std::min(r.tension_min, row.f.minCoeff());
    r.tension_max = std::max(r.tension_max, row.f.maxCoeff());
    r.commanded_min = std::min(r.commanded_min, row.f_d.minCoeff());
    r.commanded_max = std::max(r.commanded_max, row.f_d.maxCoeff());
    if (row.f.minCoeff() < st.f_min / 2) {
      ++slack_ticks;
      if (k >= (sc.window == Window::stall ? k_stall_off : k_off)) r.slack_after_fault_ms += dt * 1e3;
    }
    r.surface_force_max = std::max(r.surface_force_max, row.surface_force);
    // The per-tick counts count ticks that ran (none during a stall).
    if (ran > 0) {
      if (!o.u.allFinite()) ++r.nonfinite_commands;
      if (status == tendon::ControlStatus::sensor_fault || status == tendon::ControlStatus::reference_fault ||
          status == tendon::ControlStatus::pose_fault)
        ++r.fault_ticks;
      if (o.saturated > 0) ++r.saturated_ticks;
      if ((o.u.cwiseAbs().array() > u_plant).any()) ++r.plant_saturated_ticks;
    }
    out.rows.push_back(std::move(row));
  }
  r.slack_ms = static_cast<double>(slack_ticks) * dt * 1e3;
  r.watchdog_trips = clock.watchdog_trips();
  r.max_interval_ms = static_cast<double>(clock.max_interval_ns()) * 1e-6;

  // Recovery: the last tick outside the band, judged from fault_end.
  const double band = st.band * st.target.cwiseAbs().maxCoeff();
  const double judge_from = sc.window == Window::stall ? std::max(st.fault_end, r.fault_end) : st.fault_end;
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

}  // namespace faults_detail

namespace faults_detail {

// The finger, its plant and the joint-space law as the fault runs (and the
// campaigns) configure them: the step's setup with the settings' floor,
// integrator, slack guard and actuator lock.
template <int N>
SetupT<N> setup_of(const FaultSettings& st) {
  SetupT<N> setup = make_setup<N>(st.finger, st.f_min, st.f_max, st.rule, st.rule_value, false);
  if (!st.floor) without_floor(setup);
  if (!st.feedforward) without_feedforward(setup);
  if (st.integrator) with_integrator(setup);
  if (st.tolerance_margin && setup.joint_config.floor.motor_dc_gain > 0)
    setup.joint_config.floor.offset += tolerance_margin(st.finger, st.f_min, st.f_max);
  apply_plant<N>(st.plant, st.finger, setup.plant);
  setup.joint_config.safety.slack_guard_gain = st.slack_guard;
  setup.joint_config.safety.lock_gain = setup.joint_config.gains.kd * st.lock_pole;
  return setup;
}

}  // namespace faults_detail

template <int N>
std::vector<FaultRun> run_fault_runs_n(const std::vector<std::string>& names, const FaultSettings& st, bool keep_rows) {
  using namespace faults_detail;
  const SetupT<N> setup = setup_of<N>(st);
  const Plan plan = plan_of<N>(st, setup);
  const std::vector<Scenario<N>> all = scenarios<N>(plan, st, setup);
  std::vector<const Scenario<N>*> picked;
  for (const std::string& name : names) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const Scenario<N>& s) { return s.name == name; });
    if (it == all.end()) {
      std::string known;
      for (const Scenario<N>& s : all) known += (known.empty() ? "" : ", ") + s.name;
      throw Error("unknown fault scenario '" + name + "' (known: " + known + ")");
    }
    picked.push_back(&*it);
  }
  FaultRun base;
  if (st.baseline) base = run_one<N>(all.front(), st, setup, nullptr);
  std::vector<FaultRun> runs;
  for (const Scenario<N>* sc : picked) {
    if (sc == &all.front()) {
      runs.push_back(st.baseline ? base : run_one<N>(*sc, st, setup, nullptr));
    } else {
      runs.push_back(run_one<N>(*sc, st, setup, st.baseline ? &base.rows : nullptr));
    }
    if (!keep_rows) runs.back().rows.clear();
  }
  return runs;
}

}  // namespace tendon::experiments
