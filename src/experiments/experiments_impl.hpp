#pragma once
// The per-N part of the experiments (experiments.hpp): the setup of a finger
// and the step. Included by the generated experiments_<N>.cpp, each of which
// instantiates them for its one N.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/shapes.hpp"

namespace tendon::experiments {

namespace experiments_detail {

constexpr double kDeg = M_PI / 180.0;

// The gains of the finger file: explicit, or designed from its targets.
inline GainChoice file_gains(const FingerSpec& f, double rate_hz, double& joint_kd, double& tendon_kd) {
  GainChoice g;
  const GainSpec& s = f.gains;
  std::ostringstream os;
  if (s.explicit_gains) {
    g.kp_joint = s.joint_kp;
    g.kp_internal = s.joint_kp_internal;
    g.kp_tendon = s.tendon_kp;
    joint_kd = s.joint_kd;
    tendon_kd = s.tendon_kd;
    os << "the finger file's explicit gains";
  } else {
    const DesignInput in = design_input(f, rate_hz);  // the same design as tune's
    const DesignResult d = design_gains(in);
    if (d.status != "ok") throw Error(f.source + ": gains: the design refused the targets (" + d.status + ")");
    g.kp_joint = d.joint_kp;
    g.kp_internal = d.joint_kp_internal;
    g.kp_tendon = d.tendon_kp;
    joint_kd = d.joint_kd;
    tendon_kd = d.tendon_kd;
    os << "designed from the finger file's targets (tendon::design_gains): joint space, every joint's pole of (35) "
          "at its target; tendon space, the fastest pole of (27) at the fastest target";
  }
  g.rule = os.str();
  return g;
}

}  // namespace experiments_detail

template <int N>
SetupT<N> make_setup(const FingerSpec& f, double f_min, double f_max, GainRule rule, double rule_value,
                     bool ideal_sensors) {
  using MapN = tendon::TendonMap<N, double>;
  using TdaN = tendon::TensionDistribution<N, double>;
  auto cfg = plant_config<N>(f, ideal_sensors);
  tendon::MapStatus ms = tendon::MapStatus::ok;
  const auto map = MapN::create(cfg.R, &ms);
  if (!map) throw Error(describe_map_fault(map_source(f), ms));
  tendon::LimitsStatus ls = tendon::LimitsStatus::ok;
  const auto tda = TdaN::create(*map, {f_min, f_max}, {tendon::Algorithm::exact}, &ls);
  if (!tda) {
    std::ostringstream os;
    os << "tension limits [" << f_min << ", " << f_max << "] N refused: " << tendon::to_string(ls);
    if (ls == tendon::LimitsStatus::breaks_condition_15)
      os << " (the smallest f_max that (15) allows for f_min = " << f_min << " N is " << map->min_f_max(f_min) << " N)";
    throw Error(os.str());
  }
  const ActuatorFacts a = actuator_facts(f);
  LoopModel m;
  m.R = map->R();
  m.K = f.stiffness;
  m.tendon_stiffness = a.tendon_stiffness;
  m.dc_gain = a.dc_gain;
  // k_d equal to G(0)^-1: the controller doubles the velocity damping the
  // motor's back EMF already gives (collocated, so it cannot destabilise).
  m.kd = 1.0 / m.dc_gain;
  constexpr double kRate = 1000.0;  // [Hz]
  GainChoice choice;
  double joint_kd = m.kd, tendon_kd = m.kd;
  if (f.gains.given) {
    choice = experiments_detail::file_gains(f, kRate, joint_kd, tendon_kd);
  } else {
    choice = choose_gains(m, rule, rule_value);
  }
  m.kd = joint_kd;
  choice.fastest_pole =
      std::max(analytic_poles(m, choice.joint_gain()).maxCoeff(), analytic_poles(m, choice.tendon_gain()).maxCoeff());
  choice.tension_pole = m.tendon_stiffness * choice.kp_tendon / (1.0 / m.dc_gain + tendon_kd);
  tendon::StiffnessSettings<N> stiffness;
  stiffness.k = f.stiffness;
  tendon::SafetySettings<> safety;
  safety.u_max = a.u_max;
  // The amplifier's current limit as a drive voltage (controller.hpp), from
  // the first actuator's resistance, back-EMF and transmission.
  const tendon::sim::MotorParams& motor = f.actuators.front();
  if (std::isfinite(motor.current_limit)) {
    safety.drive_limit = motor.current_limit * motor.resistance;
    safety.back_emf = motor.back_emf_constant / tendon::sim::transmission_ratio(motor);
  }
  // Actuator lock for when the tension loop cannot run: its slow pole at
  // about 100 rad/s, well below the R2 motor's mechanical pole (341 rad/s),
  // and never above a third of this finger's. It never acts in a fault-free run.
  const double lock_pole = std::min(100.0, a.mechanical_pole / 3.0);  // [rad/s]
  safety.lock_gain = (1.0 / m.dc_gain) * lock_pole;
  typename tendon::JointSpaceController<N, double>::Config jc;
  jc.gains.kp = choice.kp_joint;
  jc.gains.kp_internal = choice.kp_internal;
  jc.gains.kd = joint_kd;
  jc.stiffness = stiffness;
  jc.safety = safety;
  jc.dt = 1.0 / kRate;
  typename tendon::TendonSpaceController<N, double>::Config tc;
  tc.gains.kp = choice.kp_tendon;
  tc.gains.kd = tendon_kd;
  tc.stiffness = stiffness;
  tc.safety = safety;
  tc.dt = 1.0 / kRate;
  // The tension floor (tendon::FloorSettings, finger.hpp's floor_facts):
  // callers turn it off on request.
  const FloorFacts ff = floor_facts(f, f_min, f_max);
  jc.floor.motor_dc_gain = ff.motor_dc_gain;
  jc.floor.stall_voltage = ff.stall_voltage;
  jc.floor.offset = ff.offset;
  tc.floor = jc.floor;
  // The tension loop's feedforward of r f_d (tendon::TensionLoopSettings),
  // r the first actuator's stall voltage: without it each tension sags by
  // about r f / k_p (docs/api.md, "The tension loop"); callers turn it off on request.
  jc.tension.feedforward = ff.stall_voltage;
  tc.tension.feedforward = ff.stall_voltage;
  SetupT<N> out{cfg, *map, *tda, m, choice, jc, tc, std::nullopt};
  // The stiffness integrator (tendon::design_gains' design_integrator): the
  // joint law's poles of (35), sized for the file's tolerances.
  {
    const Eigen::Matrix<double, N, 1> poles = choice.kp_joint.cwiseProduct(f.stiffness) / (1.0 / m.dc_gain + joint_kd);
    tendon::detail::design_integrator<N, double>(poles, stiffness.k, integrator_torque(f, f_min, f_max),
                                                 tendon::GainTargets<N, double>{}.integrator_separation, out.integrator,
                                                 out.integrator_poles);
  }
  if (f.pose_dependent()) {
    out.arms = pose_map<N>(f);
    if (!out.arms) throw Error(f.source + ": R: the moment arms are refused within the joint range");
    const tendon::LimitsStatus pl = out.arms->check_limits({f_min, f_max});
    if (pl != tendon::LimitsStatus::ok)
      throw Error("tension limits [" + std::to_string(f_min) + ", " + std::to_string(f_max) +
                  "] N refused over the joint range: " + tendon::to_string(pl) + " (f_max must be at least " +
                  std::to_string(f_min * out.arms->max_w_ratio()) + " N)");
  }
  return out;
}

template <int N>
void preload(tendon::sim::Plant<N>& plant, const SetupT<N>& s) {
  typename tendon::TensionDistribution<N, double>::Result r;
  (void)s.tda.solve(Eigen::Matrix<double, N, 1>::Zero(), r);
  Eigen::Matrix<double, N + 1, 1> x;
  for (int i = 0; i < N + 1; ++i) x(i) = r.f(i) / s.plant.tendon_stiffness(i);
  plant.set_actuator_position(x);
}

namespace experiments_detail {

/// The fields every run's report shares, from its settings: the finger,
/// the rate and the tension limits.
template <class Report, class Settings>
void describe_run(Report& rep, const Settings& st) {
  rep.finger = st.finger.name;
  rep.finger_source = st.finger.source;
  rep.joints = st.finger.joints;
  rep.rate_hz = st.rate_hz;
  rep.f_min = st.f_min;
  rep.f_max = st.f_max;
}

/// The controller that preload() runs a copy of: the controller itself.
template <class Controller>
const Controller& preload_twin(const Controller& c) {
  return c;
}
/// Its tension floor, in double.
template <class Controller>
tendon::FloorSettings<> floor_of(const Controller& c) {
  const auto& f = c.config().floor;
  return {static_cast<double>(f.motor_dc_gain), static_cast<double>(f.stall_voltage), static_cast<double>(f.offset)};
}
/// Its stiffness integrator, in double.
template <class Controller>
IntegratorFacts stiffness_of(const Controller& c) {
  const auto& s = c.config().stiffness;
  return {static_cast<double>(s.ki), static_cast<double>(s.integrator_limit),
          Eigen::VectorXd(s.response_pole.template cast<double>())};
}
/// Its tension loop's settings, in double.
template <class Controller>
tendon::TensionLoopSettings<> tension_loop_of(const Controller& c) {
  const auto& t = c.config().tension;
  return {static_cast<double>(t.feedforward), static_cast<double>(t.ki), static_cast<double>(t.integral_limit)};
}

/// One finger's step, tick by tick: the plant, the controller, the
/// reference (the step, and back at half the run) and the rows it logs;
/// finish() measures the run. step_with() runs one alone, run_hand() several
/// in one loop, with the same numbers.
template <int N, class Controller>
class StepTicker {
 public:
  using JointVector = Eigen::Matrix<double, N, 1>;
  using Scalar = typename decltype(std::declval<typename Controller::Output>().u)::Scalar;

  StepTicker(const StepSettings& st, const SetupT<N>& s, Controller c, const LawGain& gain, double kp_internal,
             const LoopModel& model)
      : plant(s.plant), controller(std::move(c)), setup_(s), gain_(gain), kp_internal_(kp_internal), model_(model) {
    preload(plant, s, preload_twin(controller));
    // A stiff finger (or radii in millimetres) needs far smaller sub-steps
    // than the integrator's own: say so before a run that will take long
    // (not when MuJoCo integrates: its step is its own).
    const double slowdown = s.plant.max_substep / plant.stable_substep();
    if (st.notice && slowdown > 10.0 && !s.plant.engine) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "%s: the plant's fastest mode needs sub-steps of %.3g us (the integrator's own: %.3g us), so "
                    "the run takes about %.0f times longer than usual; check R, the stiffness and the inertia",
                    st.finger.source.c_str(), plant.stable_substep() * 1e6, s.plant.max_substep * 1e6, slowdown);
      st.notice(line);
    }
    run_.settings = st;
    target_ = st.target;
    half_ = st.duration / 2.0;
    ticks_ = static_cast<std::int64_t>(st.duration * st.rate_hz + 0.5);
    run_.rows.reserve(static_cast<std::size_t>(ticks_));
  }

  std::int64_t ticks() const noexcept { return ticks_; }

  typename Controller::Reference reference(double t) const {
    typename Controller::Reference ref;
    ref.mode = tendon::ControlMode::stiffness;
    ref.q_d = (t < half_ ? target_ : JointVector::Zero()).template cast<Scalar>();
    return ref;
  }

  void log(std::int64_t k, double t, const typename Controller::Output& out) {
    const StepSettings& st = run_.settings;
    if (st.progress && k % 100 == 0) st.progress(t, st.duration);
    StepRow r;
    r.t = t + 1.0 / st.rate_hz;  // the plant state after the tick's period
    r.q = plant.state().q;
    r.q_ref = t < half_ ? target_ : JointVector::Zero();
    r.f = plant.state().tension;
    r.x = plant.sensors().actuator_position;
    r.u = out.u.template cast<double>();
    r.alpha = out.tda.alpha;
    r.margin = out.margin;
    run_.rows.push_back(r);
  }

  /// Tick k, as tendon::sim::run_simulated runs it.
  tendon::ControlStatus tick(std::int64_t k) {
    const double dt = 1.0 / run_.settings.rate_hz;
    const double t = static_cast<double>(k) * dt;
    const typename Controller::Reference ref = reference(t);
    tendon::sim::read_sensors(plant.sensors(), in_);
    const tendon::ControlStatus status = update_at_pose(controller, setup_.arms, in_, ref, out_);
    plant.step(out_.u.template cast<double>(), dt);
    log(k, t, out_);
    return status;
  }

  StepReport& report() noexcept { return run_.report; }
  StepRun finish();

  tendon::sim::Plant<N> plant;
  Controller controller;

 private:
  const SetupT<N>& setup_;
  LawGain gain_;
  double kp_internal_;
  LoopModel model_;
  StepRun run_;
  JointVector target_;
  double half_ = 0;
  std::int64_t ticks_ = 0;
  typename Controller::Input in_;
  typename Controller::Output out_;
};

template <int N, class Controller>
StepRun step_with(const StepSettings& st, const SetupT<N>& s, Controller controller, const LawGain& gain,
                  double kp_internal, const LoopModel& model) {
  StepTicker<N, Controller> tk(st, s, std::move(controller), gain, kp_internal, model);
  if (st.realtime) {
    tk.report().wall_clock = true;
    tk.report().timing = tendon::sim::run_wall_clock(
        tk.plant, tk.controller, tendon::sim::LoopConfig{st.rate_hz, st.duration},
        [&](std::int64_t, double t) { return tk.reference(t); },
        [&](std::int64_t k, double t, const tendon::sim::Plant<N>&, const typename Controller::Input&,
            const typename Controller::Output& out, tendon::ControlStatus) { tk.log(k, t, out); },
        true);
  } else {
    for (std::int64_t k = 0; k < tk.ticks(); ++k) tk.tick(k);
  }
  return tk.finish();
}

template <int N, class Controller>
StepRun StepTicker<N, Controller>::finish() {
  const StepSettings& st = run_.settings;
  const SetupT<N>& s = setup_;
  const LawGain& gain = gain_;
  const LoopModel& model = model_;
  const double kp_internal = kp_internal_;
  const double half = half_;
  const JointVector target = target_;
  const JointVector zero = JointVector::Zero();
  StepRun& run = run_;
  StepReport& rep = run.report;

  // Metrics per segment and joint, beside the analytic prediction.
  std::vector<double> t(run.rows.size());
  for (std::size_t k = 0; k < run.rows.size(); ++k) t[k] = run.rows[k].t;
  describe_run(rep, st);
  rep.law = st.law;
  rep.duration = st.duration;
  rep.floor = floor_of(controller);
  rep.tension_loop = tension_loop_of(controller);
  rep.integrator = stiffness_of(controller);
  rep.tension_tolerance = unseen_tension(st.finger, st.ideal_sensors);
  rep.plant = plant_name(st.plant);
  rep.planning_f_min = controller.tda().limits().f_min;
  rep.model = model;
  rep.gain = gain;
  rep.kp_internal = kp_internal;
  rep.rule = st.rule;
  rep.gain_rule = s.choice.rule;
  rep.analytic_poles = analytic_poles(model, gain);
  struct Seg {
    double t0, t1;
    Eigen::VectorXd from, to;
  };
  const Seg segs[2] = {{0.0, half + 0.5 / st.rate_hz, zero, target},
                       {half + 0.5 / st.rate_hz, st.duration + 1.0, target, zero}};
  double worst_dev = 0.0;
  for (std::size_t g = 0; g < 2; ++g) {
    const Seg& sg = segs[g];
    StepSegmentReport& js = rep.segments[g];
    js.t_start = sg.t0;
    js.joints.assign(static_cast<std::size_t>(N), JointStepReport{});
    double fmin = 1e300, fmax = -1e300;
    for (std::size_t k = 0; k < run.rows.size(); ++k) {
      if (t[k] < sg.t0 || t[k] >= sg.t1) continue;
      fmin = std::min(fmin, run.rows[k].f.minCoeff());
      fmax = std::max(fmax, run.rows[k].f.maxCoeff());
      js.margin_max = std::max(js.margin_max, run.rows[k].margin);
    }
    // The analytic response starts from the simulated state at the step.
    Eigen::VectorXd q0 = sg.from;
    for (std::size_t k = 0; k < run.rows.size(); ++k)
      if (t[k] < sg.t0) q0 = run.rows[k].q;
    std::vector<Eigen::VectorXd> analytic(run.rows.size(), q0);
    for (std::size_t k = 0; k < run.rows.size(); ++k) {
      if (t[k] < sg.t0 || t[k] >= sg.t1) continue;
      analytic[k] = analytic_response(model, gain, q0, sg.to, t[k] - sg.t0);
      worst_dev = std::max(worst_dev, (run.rows[k].q - analytic[k]).cwiseAbs().maxCoeff());
    }
    for (int j = 0; j < N; ++j) {
      std::vector<double> q(run.rows.size()), qa(run.rows.size());
      for (std::size_t k = 0; k < run.rows.size(); ++k) {
        q[k] = run.rows[k].q(j);
        qa[k] = analytic[k](j);
      }
      const JointStepMetrics m = step_metrics(t, q, sg.t0, sg.t1, sg.from(j), sg.to(j));
      const JointStepMetrics ma = step_metrics(t, qa, sg.t0, sg.t1, sg.from(j), sg.to(j));
      JointStepReport& jr = js.joints[static_cast<std::size_t>(j)];
      jr.start_deg = sg.from(j) / kDeg;
      jr.target_deg = sg.to(j) / kDeg;
      jr.settling_time = m.settling_time;
      jr.analytic_settling_time = analytic_settling_time(model, gain, q0, sg.to, j);
      jr.overshoot_deg = m.overshoot / kDeg;
      jr.wrong_way_deg = m.wrong_way / kDeg;
      jr.analytic_wrong_way_deg = ma.wrong_way / kDeg;
      jr.max_deviation_deg = m.max_deviation / kDeg;
    }
    js.tension_min = fmin;
    js.tension_max = fmax;
  }
  rep.max_deviation_from_analytic_deg = worst_dev / kDeg;
  return std::move(run_);
}

// The controller, or Error naming the setting it refused.
template <class Controller, class Tda, class Config>
Controller controller_or_throw(const Tda& tda, const Config& config) {
  tendon::ControllerConfigStatus cs = tendon::ControllerConfigStatus::ok;
  auto c = Controller::create(tda, config, cs);
  if (!c) throw Error(std::string("controller configuration refused: ") + tendon::to_string(cs));
  return *c;
}

}  // namespace experiments_detail

namespace experiments_detail {

/// The step's setup and controller for st: fn(setup, controller, gain,
/// kp_internal, model) with the law's controller, gain and model.
template <int N, class Fn>
auto with_step_controller(const StepSettings& st, Fn&& fn) {
  SetupT<N> s = make_setup<N>(st.finger, st.f_min, st.f_max, st.rule, st.rule_value, st.ideal_sensors);
  if (!st.floor) without_floor(s);
  if (!st.feedforward) without_feedforward(s);
  if (st.integrator) with_integrator(s);
  apply_plant<N>(st.plant, st.finger, s.plant);
  s.plant.sheath_friction.setConstant(st.friction);
  if (st.correct_sheath) {
    s.joint_config.sheath.friction.setConstant(st.friction);
    s.tendon_config.sheath.friction.setConstant(st.friction);
  }
  if (st.law == Law::tendon_space) {
    auto c = controller_or_throw<tendon::TendonSpaceController<N, double>>(s.tda, s.tendon_config);
    LoopModel m = s.model;
    m.kd = s.tendon_config.gains.kd;
    const LawGain gain = tendon_space_gain(s.tendon_config.gains.kp);
    return fn(std::move(s), std::move(c), gain, 0.0, m);
  }
  auto c = controller_or_throw<tendon::JointSpaceController<N, double>>(s.tda, s.joint_config);
  const LawGain gain = joint_space_gain(Eigen::VectorXd(s.joint_config.gains.kp));
  const double kp_internal = s.joint_config.gains.kp_internal;
  const LoopModel m = s.model;
  return fn(std::move(s), std::move(c), gain, kp_internal, m);
}

/// A finger of a hand: its setup and its step, tick by tick.
template <int N, class Controller>
class HandFingerT final : public HandFinger {
 public:
  HandFingerT(const StepSettings& st, SetupT<N> s, Controller c, const LawGain& gain, double kp_internal,
              const LoopModel& model)
      : setup_(std::move(s)), ticker_(st, setup_, std::move(c), gain, kp_internal, model) {}
  std::int64_t ticks() const override { return ticker_.ticks(); }
  tendon::ControlStatus tick(std::int64_t k) override { return ticker_.tick(k); }
  StepRun finish() override { return ticker_.finish(); }

 private:
  SetupT<N> setup_;  // before ticker_, which keeps a reference to it
  StepTicker<N, Controller> ticker_;
};

}  // namespace experiments_detail

template <int N>
StepRun run_step_n(const StepSettings& st) {
  return experiments_detail::with_step_controller<N>(
      st, [&](SetupT<N> s, auto c, const LawGain& gain, double kp_internal, const LoopModel& m) {
        return experiments_detail::step_with<N>(st, s, std::move(c), gain, kp_internal, m);
      });
}

template <int N>
std::unique_ptr<HandFinger> hand_finger_n(const StepSettings& st) {
  return experiments_detail::with_step_controller<N>(
      st,
      [&](SetupT<N> s, auto c, const LawGain& gain, double kp_internal,
          const LoopModel& m) -> std::unique_ptr<HandFinger> {
        return std::make_unique<experiments_detail::HandFingerT<N, decltype(c)>>(st, std::move(s), std::move(c), gain,
                                                                                 kp_internal, m);
      });
}

template <int N>
RampRun run_torque_ramp_n(const RampSettings& st) {
  using JointVector = Eigen::Matrix<double, N, 1>;
  using Controller = tendon::JointSpaceController<N, double>;
  SetupT<N> s = make_setup<N>(st.finger, st.f_min, st.f_max, st.rule, st.rule_value, st.ideal_sensors);
  if (!st.floor) without_floor(s);
  if (!st.feedforward) without_feedforward(s);
  apply_plant<N>(st.plant, st.finger, s.plant);
  s.plant.sheath_friction.setConstant(st.friction);
  // Torque mode's damping (RampSettings::kd, resolved by run_torque_ramp);
  // the tension floor predicts with it.
  s.joint_config.gains.kd = std::max(0.0, st.kd);
  s.model.kd = s.joint_config.gains.kd;
  const int jr = st.joint;
  // Where (15) and the limits say saturation must begin on the ramped
  // joint, from the TDA alone: the first torque of a fine scan up to `top`
  // whose alpha falls below 1.
  auto onset = [&](double top, const tendon::TensionDistribution<N, double>& tda) {
    typename tendon::TensionDistribution<N, double>::Result sol;
    for (int k = 0; k <= 10000; ++k) {
      const double tau = top * k / 10000.0;
      JointVector t = JointVector::Zero();
      t(jr) = tau;
      (void)tda.solve(t, sol);
      if (sol.alpha < 1.0) return tau;  // as the run's own saturation point is judged
    }
    return -1.0;
  };
  RampRun run;
  run.settings = st;
  if (run.settings.peak < 0.0) {
    // 4/3 of the onset, which the TDA finds from alpha of a torque far beyond it.
    typename tendon::TensionDistribution<N, double>::Result sol;
    JointVector big = JointVector::Zero();
    big(jr) = 1.0e3;
    (void)s.tda.solve(big, sol);
    run.settings.peak = sol.alpha * big(jr) * 4.0 / 3.0;
  }
  const double peak = run.settings.peak;
  // The finger rests on a hard surface; the ramped joint presses into it.
  s.plant.surface.enabled = true;
  auto controller = experiments_detail::controller_or_throw<Controller>(s.tda, s.joint_config);
  tendon::sim::Plant<N> plant(s.plant);
  preload(plant, s, controller);
  // The controller on the arms at the measured pose where they change with
  // it, as the loop runs it.
  experiments_detail::AtPose<Controller, decltype(s.arms)> at_pose{controller, s.arms};
  const double half = st.duration / 2.0;
  auto ref_torque = [&](double t) {
    const double a = t < half ? t / half : std::max(0.0, (st.duration - t) / half);
    JointVector tau = JointVector::Zero();
    tau(jr) = peak * a;
    return tau;
  };
  auto reference = [&](std::int64_t, double t) {
    typename Controller::Reference ref;
    ref.mode = tendon::ControlMode::torque;
    ref.tau_d = ref_torque(t);
    return ref;
  };
  run.rows.reserve(static_cast<std::size_t>(st.duration * st.rate_hz + 0.5));
  auto log = [&](std::int64_t k, double t, const tendon::sim::Plant<N>& p, const typename Controller::Input& in,
                 const typename Controller::Output& out, tendon::ControlStatus) {
    if (st.progress && k % 100 == 0) st.progress(st.settle + t, st.settle + st.duration);
    RampRow r;
    r.f_true_min = p.state().tension.minCoeff();
    r.f_true_max = p.state().tension.maxCoeff();
    r.f_true = p.state().tension;
    r.x = p.sensors().actuator_position;
    r.q = p.state().q;
    r.t = t;
    r.tau_ref = ref_torque(t);
    r.f = in.tension;  // measured, as the controller saw it
    r.f_d = out.f_d;
    r.f_finger = p.state().finger_tension;
    // (4), from measured tensions, with the arms at the measured pose
    r.tau = s.arms ? (s.arms->R(in.joint_angle) * in.tension).eval() : s.map.joint_torques(in.tension).eval();
    r.alpha = out.tda.alpha;
    r.margin = out.margin;
    run.rows.push_back(r);
  };
  // The finger first settles onto the surface at the preload (torque mode,
  // no torque), unrecorded, so that the trace starts from rest and shows
  // the ramp, not the settling.
  const tendon::sim::LoopConfig pre{st.rate_hz, st.settle};
  auto rest = [&](std::int64_t, double) {
    typename Controller::Reference ref;
    ref.mode = tendon::ControlMode::torque;
    ref.tau_d.setZero();
    return ref;
  };
  auto unlogged = [&](std::int64_t k, double t, const tendon::sim::Plant<N>&, const typename Controller::Input&,
                      const typename Controller::Output&, tendon::ControlStatus) {
    if (st.progress && k % 100 == 0) st.progress(t, st.settle + st.duration);
  };
  if (st.settle > 0.0) tendon::sim::run_simulated(plant, at_pose, pre, rest, unlogged);
  tendon::sim::run_simulated(plant, at_pose, tendon::sim::LoopConfig{st.rate_hz, st.duration}, reference, log);

  RampReport& rep = run.report;
  experiments_detail::describe_run(rep, st);
  rep.joint = jr;
  rep.peak = peak;
  rep.model = s.model;
  rep.gain = joint_space_gain(Eigen::VectorXd(s.joint_config.gains.kp));
  rep.kp_internal = s.joint_config.gains.kp_internal;
  rep.gain_rule = s.choice.rule;
  double sat_ref = -1.0, fmin = 1e300, fmax = -1e300, track = 0.0;
  rep.true_tension_min = 1e300;
  rep.true_tension_max = -1e300;
  rep.tension_tolerance = unseen_tension(st.finger, st.ideal_sensors);
  Eigen::VectorXd most = Eigen::VectorXd::Zero(N);
  for (const RampRow& r : run.rows) {
    if (sat_ref < 0 && r.alpha < 1.0) sat_ref = r.tau_ref(jr);
    fmin = std::min(fmin, r.f.minCoeff());
    fmax = std::max(fmax, r.f.maxCoeff());
    rep.margin_max = std::max(rep.margin_max, r.margin);
    rep.true_tension_min = std::min(rep.true_tension_min, r.f_true_min);
    rep.true_tension_max = std::max(rep.true_tension_max, r.f_true_max);
    most = most.cwiseMax(r.tau.cwiseAbs());
    track = std::max(track, std::abs(r.tau(jr) - r.alpha * r.tau_ref(jr)));
  }
  rep.saturation_reference_torque = sat_ref;
  if (s.arms) {
    // With arms that change with the pose, the TDA at the pose where the
    // run began to scale (the finger moves as it presses into the
    // surface), else where the ramp began; at the limits and at the
    // planning floor.
    JointVector at = run.rows.empty() ? JointVector::Zero() : JointVector(run.rows.front().q);
    for (const RampRow& r : run.rows)
      if (r.alpha < 1.0) {
        at = r.q;
        break;
      }
    auto tda_at = [&](const tendon::TensionLimits<double>& limits) {
      const auto map = s.arms->at(at);
      if (!map) throw Error(st.finger.source + ": the map is refused at the pose the torque ramp reached");
      const auto tda = tendon::TensionDistribution<N, double>::create(*map, limits, {tendon::Algorithm::exact});
      if (!tda) throw Error(st.finger.source + ": the limits are refused at the pose the torque ramp reached");
      return *tda;
    };
    rep.prediction_pose_deg = at / experiments_detail::kDeg;
    rep.saturation_reference_torque_predicted = onset(peak, tda_at(s.tda.limits()));
    rep.saturation_reference_torque_planned = onset(peak, tda_at(controller.tda().limits()));
  } else {
    rep.saturation_reference_torque_predicted = onset(peak, s.tda);
    rep.saturation_reference_torque_planned = onset(peak, controller.tda());
  }
  rep.planning_f_min = controller.tda().limits().f_min;
  rep.floor = controller.config().floor;
  rep.tension_loop = controller.config().tension;
  rep.plant = plant_name(st.plant);
  rep.tension_min = fmin;
  rep.tension_max = fmax;
  rep.max_abs_torque = most;
  for (int j = 0; j < N; ++j)
    if (j != jr) rep.max_abs_unramped_torque = std::max(rep.max_abs_unramped_torque, most(j));
  rep.max_error_to_scaled_solution = track;
  return run;
}

}  // namespace tendon::experiments
