#include "experiments.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "common.hpp"
#include "csv.hpp"

namespace tendon_cli {

namespace {

constexpr double kDeg = M_PI / 180.0;

// Stiffness of Table 1 of the paper, read as N·m/rad: the yaw joint is
// stiffer because its radii are smaller.
const Eigen::Vector3d kStiffness(0.3, 0.2, 0.2);

}  // namespace

Setup make_setup(double f_min, double f_max, GainRule rule, double rule_value, bool ideal_sensors) {
  auto cfg = tendon::sim::r2_index_plant_config();
  if (ideal_sensors) cfg.sensors = tendon::sim::ideal_sensors<3>();
  const Map map = *tendon::presets::r2_index<double>();
  tendon::LimitsStatus ls = tendon::LimitsStatus::ok;
  const auto tda = Tda::create(map, {f_min, f_max}, {tendon::Algorithm::exact}, &ls);
  if (!tda) {
    std::ostringstream os;
    os << "tension limits [" << f_min << ", " << f_max << "] N refused: " << tendon::to_string(ls);
    if (ls == tendon::LimitsStatus::breaks_condition_15)
      os << " (the smallest f_max that (15) allows for f_min = " << f_min << " N is " << map.min_f_max(f_min) << " N)";
    throw UsageError(os.str());
  }
  LoopModel m;
  m.R = map.R();
  m.K = kStiffness;
  m.tendon_stiffness = cfg.tendon_stiffness(0);
  m.dc_gain = tendon::sim::dc_gain(cfg.motors[0]);
  // k_d equal to G(0)^-1: the controller doubles the velocity damping the
  // motor's back EMF already gives (collocated, so it cannot destabilise).
  m.kd = 1.0 / m.dc_gain;
  const GainChoice choice = choose_gains(m, rule, rule_value);
  tendon::StiffnessSettings<3> stiffness;
  stiffness.stiffness = kStiffness;
  tendon::SafetySettings<> safety;
  safety.u_max = cfg.motors[0].rated_voltage;
  // Actuator lock for when the tension loop cannot run: its slow pole at
  // about 100 rad/s, well below the motor's mechanical pole (341 rad/s).
  // It never acts in a fault-free run.
  constexpr double kLockPole = 100.0;  // [rad/s]
  safety.lock_gain = m.kd * kLockPole;
  JointController::Config jc;
  jc.gains.kp = choice.kp_joint;
  jc.gains.kp_internal = choice.kp_internal;
  jc.gains.kd = m.kd;
  jc.stiffness = stiffness;
  jc.safety = safety;
  jc.dt = 1e-3;
  TendonController::Config tc;
  tc.gains.kp = choice.kp_tendon;
  tc.gains.kd = m.kd;
  tc.stiffness = stiffness;
  tc.safety = safety;
  tc.dt = 1e-3;
  return Setup{cfg, map, *tda, m, choice, jc, tc};
}

// Starts the plant at rest with the TDA's zero-torque preload.
void preload(tendon::sim::Plant<3>& plant, const Setup& s) {
  Tda::Result r;
  (void)s.tda.solve(Eigen::Vector3d::Zero(), r);
  Eigen::Vector4d x;
  for (int i = 0; i < 4; ++i) x(i) = r.f(i) / s.plant.tendon_stiffness(i);
  plant.set_actuator_position(x);
}

namespace {

// The joint-space law's gain as its controller is configured.
LawGain joint_gain(const Setup& s) { return joint_space_gain(Eigen::VectorXd(s.joint_config.gains.kp)); }

template <class Controller>
StepRun step_with(const StepSettings& st, const Setup& s, Controller controller, const LawGain& gain,
                  double kp_internal) {
  tendon::sim::Plant<3> plant(s.plant);
  preload(plant, s);
  StepRun run;
  run.settings = st;
  const double half = st.duration / 2.0;
  const auto n = static_cast<std::size_t>(st.duration * st.rate_hz + 0.5);
  run.rows.reserve(n);
  auto reference = [&](std::int64_t, double t) {
    typename Controller::Reference ref;
    ref.mode = tendon::ControlMode::stiffness;
    ref.q_d = t < half ? st.target : Eigen::Vector3d::Zero();
    return ref;
  };
  auto log = [&](std::int64_t, double t, const tendon::sim::Plant<3>& p, const typename Controller::Input&,
                 const typename Controller::Output& out, tendon::ControlStatus) {
    StepRow r;
    r.t = t + 1.0 / st.rate_hz;  // the plant state after the tick's period
    r.q = p.state().q;
    r.q_ref = t < half ? st.target : Eigen::Vector3d::Zero();
    r.f = p.state().tension;
    r.u = out.u;
    r.alpha = out.tda.alpha;
    run.rows.push_back(r);
  };
  tendon::sim::LoopConfig lc;
  lc.rate_hz = st.rate_hz;
  lc.duration = st.duration;
  StepReport& rep = run.report;
  if (st.realtime) {
    rep.wall_clock = true;
    rep.timing = tendon::sim::run_wall_clock(plant, controller, lc, reference, log, true);
  } else {
    tendon::sim::run_simulated(plant, controller, lc, reference, log);
  }

  // Metrics per segment and joint, beside the analytic prediction.
  std::vector<double> t(run.rows.size());
  for (std::size_t k = 0; k < run.rows.size(); ++k) t[k] = run.rows[k].t;
  rep.law = st.law;
  rep.rate_hz = st.rate_hz;
  rep.duration = st.duration;
  rep.f_min = st.f_min;
  rep.f_max = st.f_max;
  rep.model = s.model;
  rep.gain = gain;
  rep.kp_internal = kp_internal;
  rep.rule = st.rule;
  rep.gain_rule = s.choice.rule;
  rep.analytic_poles = analytic_poles(s.model, gain);
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  struct Seg {
    double t0, t1;
    Eigen::Vector3d from, to;
  };
  const Seg segs[2] = {{0.0, half + 0.5 / st.rate_hz, zero, st.target},
                       {half + 0.5 / st.rate_hz, st.duration + 1.0, st.target, zero}};
  double worst_dev = 0.0;
  for (std::size_t g = 0; g < 2; ++g) {
    const Seg& sg = segs[g];
    StepSegmentReport& js = rep.segments[g];
    js.t_start = sg.t0;
    double fmin = 1e300, fmax = -1e300;
    for (std::size_t k = 0; k < run.rows.size(); ++k) {
      if (t[k] < sg.t0 || t[k] >= sg.t1) continue;
      fmin = std::min(fmin, run.rows[k].f.minCoeff());
      fmax = std::max(fmax, run.rows[k].f.maxCoeff());
    }
    // The analytic response starts from the simulated state at the step.
    Eigen::Vector3d q0 = sg.from;
    for (std::size_t k = 0; k < run.rows.size(); ++k)
      if (t[k] < sg.t0) q0 = run.rows[k].q;
    std::vector<Eigen::Vector3d> analytic(run.rows.size(), q0);
    for (std::size_t k = 0; k < run.rows.size(); ++k) {
      if (t[k] < sg.t0 || t[k] >= sg.t1) continue;
      analytic[k] = analytic_response(s.model, gain, q0, sg.to, t[k] - sg.t0);
      worst_dev = std::max(worst_dev, (run.rows[k].q - analytic[k]).cwiseAbs().maxCoeff());
    }
    for (int j = 0; j < 3; ++j) {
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
      jr.analytic_settling_time = analytic_settling_time(s.model, gain, q0, sg.to, j);
      jr.overshoot_deg = m.overshoot / kDeg;
      jr.wrong_way_deg = m.wrong_way / kDeg;
      jr.analytic_wrong_way_deg = ma.wrong_way / kDeg;
      jr.max_deviation_deg = m.max_deviation / kDeg;
    }
    js.tension_min = fmin;
    js.tension_max = fmax;
  }
  rep.max_deviation_from_analytic_deg = worst_dev / kDeg;
  return run;
}

}  // namespace

StepRun run_step(const StepSettings& st) {
  const Setup s = make_setup(st.f_min, st.f_max, st.rule, st.rule_value, st.ideal_sensors);
  switch (st.law) {
    case Law::joint_space: {
      auto c = *JointController::create(s.tda, s.joint_config);
      return step_with(st, s, c, joint_gain(s), s.joint_config.gains.kp_internal);
    }
    case Law::tendon_space: {
      auto c = *TendonController::create(s.tda, s.tendon_config);
      return step_with(st, s, c, tendon_space_gain(s.tendon_config.gains.kp), 0.0);
    }
  }
  throw std::logic_error("run_step: unknown law");
}

void write_step_csv(const StepRun& run, const std::string& path) {
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", 3), indexed("qref", 3), indexed("f", 4), indexed("u", 4), "alpha");
  for (const StepRow& r : run.rows) csv.row(r.t, r.q, r.q_ref, r.f, r.u, r.alpha);
}

RampRun run_torque_ramp(const RampSettings& st) {
  Setup s = make_setup(st.f_min, st.f_max, st.rule, st.rule_value, st.ideal_sensors);
  // The finger rests on a hard surface; flexing the proximal joint presses into it.
  s.plant.surface.enabled = true;
  s.plant.surface.offset = 0.0;
  auto controller = *JointController::create(s.tda, s.joint_config);
  tendon::sim::Plant<3> plant(s.plant);
  preload(plant, s);
  RampRun run;
  run.settings = st;
  const double half = st.duration / 2.0;
  auto ref_torque = [&](double t) {
    const double a = t < half ? t / half : std::max(0.0, (st.duration - t) / half);
    return Eigen::Vector3d(0.0, st.peak * a, 0.0);
  };
  auto reference = [&](std::int64_t, double t) {
    JointController::Reference ref;
    ref.mode = tendon::ControlMode::torque;
    ref.tau_d = ref_torque(t);
    return ref;
  };
  auto log = [&](std::int64_t, double t, const tendon::sim::Plant<3>&, const JointController::Input& in,
                 const JointController::Output& out, tendon::ControlStatus) {
    RampRow r;
    r.t = t;
    r.tau_ref = ref_torque(t);
    r.f = in.tension;                  // measured, as the controller saw it
    r.tau = s.map.joint_torques(r.f);  // (4), from measured tensions
    r.alpha = out.tda.alpha;
    run.rows.push_back(r);
  };
  tendon::sim::LoopConfig lc;
  lc.rate_hz = st.rate_hz;
  lc.duration = st.duration;
  tendon::sim::run_simulated(plant, controller, lc, reference, log);

  RampReport& rep = run.report;
  rep.rate_hz = st.rate_hz;
  rep.f_min = st.f_min;
  rep.f_max = st.f_max;
  rep.peak = st.peak;
  rep.model = s.model;
  rep.gain = joint_gain(s);
  rep.kp_internal = s.joint_config.gains.kp_internal;
  rep.gain_rule = s.choice.rule;
  double sat_ref = -1.0, fmin = 1e300, fmax = -1e300, yaw = 0.0, medial = 0.0, track = 0.0;
  for (const RampRow& r : run.rows) {
    if (sat_ref < 0 && r.alpha < 1.0) sat_ref = r.tau_ref(1);
    if (r.t < 0.2) continue;  // skip the first 0.2 s while the loop settles on the preload
    fmin = std::min(fmin, r.f.minCoeff());
    fmax = std::max(fmax, r.f.maxCoeff());
    yaw = std::max(yaw, std::abs(r.tau(0)));
    medial = std::max(medial, std::abs(r.tau(2)));
    track = std::max(track, std::abs(r.tau(1) - r.alpha * r.tau_ref(1)));
  }
  // Where (15) and the limits say saturation must begin, from the TDA alone.
  double predicted = -1.0;
  Tda::Result sol;
  for (int k = 0; k <= 10000; ++k) {
    const double tau = st.peak * k / 10000.0;
    (void)s.tda.solve(Eigen::Vector3d(0.0, tau, 0.0), sol);
    if (sol.alpha < 1.0) {  // as the run's own saturation point is judged
      predicted = tau;
      break;
    }
  }
  rep.saturation_reference_torque = sat_ref;
  rep.saturation_reference_torque_predicted = predicted;
  rep.tension_min = fmin;
  rep.tension_max = fmax;
  rep.max_abs_yaw_torque = yaw;
  rep.max_abs_medial_torque = medial;
  rep.max_proximal_error_to_scaled_solution = track;
  return run;
}

void write_ramp_csv(const RampRun& run, const std::string& path) {
  CsvWriter csv(path, 9);
  csv.row("t", indexed("tauref", 3), indexed("tau", 3), indexed("f", 4), "alpha");
  for (const RampRow& r : run.rows) csv.row(r.t, r.tau_ref, r.tau, r.f, r.alpha);
}

}  // namespace tendon_cli
