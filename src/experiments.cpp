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
#include "experiment_joints.hpp"  // generated

namespace tendon_cli {

Setup make_setup(double f_min, double f_max, GainRule rule, double rule_value, bool ideal_sensors) {
  return make_setup<3>(builtin_finger(), f_min, f_max, rule, rule_value, ideal_sensors);
}

namespace {

// The joint-space law's gain as its controller is configured.
LawGain joint_gain(const Setup& s) { return joint_space_gain(Eigen::VectorXd(s.joint_config.gains.kp)); }

}  // namespace

StepRun run_step(const StepSettings& settings) {
  StepSettings st = settings;
  const FingerSpec& f = st.finger;
  const int n = f.n();
  if (st.target.size() == 0) st.target = f.step_deg * (M_PI / 180.0);
  if (st.target.size() != n)
    throw UsageError("step: " + std::to_string(st.target.size()) + " target angles for " + std::to_string(n) +
                     " joints");
  if (st.f_min < 0.0) st.f_min = f.f_min;
  if (st.f_max < 0.0) st.f_max = f.f_max;
  return with_joints(n, [&](auto k) -> StepRun {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_step_n<kN>(st);
    } else {
      throw UsageError("step: '" + f.name + "' has " + std::to_string(kN) +
                       " joints; this build compiles the step for " + kExperimentJointList +
                       " joints only (CMake option TENDON_EXPERIMENT_JOINTS)");
    }
  });
}

void write_step_csv(const StepRun& run, const std::string& path) {
  const int n = static_cast<int>(run.settings.target.size());
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", n), indexed("qref", n), indexed("f", n + 1), indexed("u", n + 1), "alpha");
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
  // The finger first settles onto the surface at the preload (torque mode,
  // no torque), unrecorded, so that the trace starts from rest and shows
  // the ramp, not the settling.
  tendon::sim::LoopConfig pre;
  pre.rate_hz = st.rate_hz;
  pre.duration = st.settle;
  auto rest = [&](std::int64_t, double) {
    JointController::Reference ref;
    ref.mode = tendon::ControlMode::torque;
    ref.tau_d.setZero();
    return ref;
  };
  auto unlogged = [](std::int64_t, double, const tendon::sim::Plant<3>&, const JointController::Input&,
                     const JointController::Output&, tendon::ControlStatus) {};
  if (st.settle > 0.0) tendon::sim::run_simulated(plant, controller, pre, rest, unlogged);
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
