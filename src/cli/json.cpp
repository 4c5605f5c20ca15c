#include "json.hpp"

#include <tendon/tendon_space_controller.hpp>

#include "tendon/experiments/settings_io.hpp"

namespace tendon_cli {

namespace {

constexpr double kDeg = M_PI / 180.0;

// The analysis model and the law's gains, as the reports give them.
// The tension floor as the controller ran (tendon::FloorSettings); its
// planning floor is f_min + offset.
nlohmann::json floor_json(const tendon::FloorSettings<>& f, double planning_f_min) {
  tendon::TendonSpaceController<1, double>::Config c;  // only its floor block is read
  c.floor = f;
  const nlohmann::json settings = settings_json(c);
  nlohmann::json j = settings["floor"];
  j["on"] = f.motor_dc_gain > 0;
  j["planning_f_min"] = planning_f_min;
  j["units"] = settings["units"]["floor"];
  j["units"]["planning_f_min"] = "N";
  return j;
}

// The tension loop's feedforward and integral as the controller ran (tendon::TensionLoopSettings).
nlohmann::json tension_loop_json(const tendon::TensionLoopSettings<>& t) {
  tendon::TendonSpaceController<1, double>::Config c;  // only its tension block is read
  c.tension = t;
  const nlohmann::json settings = settings_json(c);
  nlohmann::json j = settings["tension"];
  j["units"] = settings["units"]["tension"];
  return j;
}

nlohmann::json model_json(const LoopModel& m, const LawGain& gain, double kp_internal) {
  nlohmann::json j;
  j["R"] = to_json(m.R);
  j["tendon_stiffness"] = m.tendon_stiffness;
  j["motor_dc_gain"] = m.dc_gain;
  switch (gain.law) {
    case Law::joint_space: j["kp"] = to_json(gain.kp_joint); break;
    case Law::tendon_space: j["kp"] = gain.kp_tendon; break;
  }
  j["kp_internal"] = kp_internal;
  j["kd"] = m.kd;
  j["K"] = to_json(m.K);
  j["units"] = {{"R", "m"},
                {"tendon_stiffness", "N/m"},
                {"motor_dc_gain", "m/s/V"},
                {"kp", "joint space V/(N*m^2), one per joint; tendon space V/N"},
                {"kp_internal", "V/N"},
                {"kd", "V*s/m"},
                {"K", "N*m/rad"}};
  return j;
}

nlohmann::json timing_json(const StepReport& r) {
  if (!r.wall_clock) return {{"clock", "simulated"}};
  const tendon::sim::LatenessStats& ls = r.timing;
  return {{"clock", "wall"},
          {"ticks", ls.ticks},
          {"overruns", ls.overruns},
          {"skipped", ls.skipped},
          {"lateness_p50_us", ls.p50 * 1e6},
          {"lateness_p99_us", ls.p99 * 1e6},
          {"lateness_p999_us", ls.p999 * 1e6},
          {"lateness_max_us", ls.max * 1e6},
          {"tick_p50_us", ls.tick_p50 * 1e6},
          {"tick_max_us", ls.tick_max * 1e6},
          {"sched_fifo", ls.fifo},
          {"mlockall", ls.locked}};
}

}  // namespace

nlohmann::json to_json(const StepRun& run) {
  nlohmann::json rep = to_json(run.report);
  const FingerSpec& f = run.settings.finger;
  if (f.pose_dependent()) {
    // model.R is the map at the start pose (q = 0); the arms as the file has them.
    nlohmann::json rows = nlohmann::json::array();
    for (int j = 0; j < f.n(); ++j) {
      nlohmann::json row = nlohmann::json::array();
      for (int i = 0; i < f.n() + 1; ++i) {
        std::vector<double> c{f.R(j, i)};
        for (const Eigen::MatrixXd& t : f.R_terms) c.push_back(t(j, i));
        while (c.size() > 1 && c.back() == 0.0) c.pop_back();
        if (c.size() == 1) {
          row.push_back(c[0]);
        } else {
          row.push_back(c);
        }
      }
      rows.push_back(row);
    }
    rep["model"]["R_polynomial"] = rows;
    rep["model"]["units"]["R_polynomial"] = "m/rad^c, lowest power of the joint's angle first";
  }
  return rep;
}

nlohmann::json to_json(const StepReport& r) {
  nlohmann::json rep;
  rep["controller"] = law_name(r.law);
  rep["finger"] = {{"name", r.finger}, {"source", r.finger_source}, {"joints", r.joints}};
  rep["plant"] = r.plant;
  rep["rate_hz"] = r.rate_hz;
  rep["duration"] = r.duration;
  rep["limits"] = {{"f_min", r.f_min}, {"f_max", r.f_max}};
  rep["model"] = model_json(r.model, r.gain, r.kp_internal);
  rep["gain_rule"] = r.gain_rule;
  rep["gain_rule_name"] = rule_name(r.rule);
  rep["analytic_poles"] = to_json(r.analytic_poles);
  rep["timing"] = timing_json(r);
  rep["segments"] = nlohmann::json::array();
  for (const StepSegmentReport& sg : r.segments) {
    nlohmann::json js;
    js["t_start"] = sg.t_start;
    js["joints"] = nlohmann::json::array();
    for (std::size_t j = 0; j < sg.joints.size(); ++j) {
      const JointStepReport& m = sg.joints[j];
      js["joints"].push_back({{"joint", j},
                              {"name", j < r.joints.size() ? r.joints[j] : std::string()},
                              {"start_deg", m.start_deg},
                              {"target_deg", m.target_deg},
                              {"settling_time", m.settling_time},
                              {"analytic_settling_time", m.analytic_settling_time},
                              {"overshoot_deg", m.overshoot_deg},
                              {"wrong_way_deg", m.wrong_way_deg},
                              {"analytic_wrong_way_deg", m.analytic_wrong_way_deg},
                              {"max_deviation_deg", m.max_deviation_deg}});
    }
    js["tension_min"] = sg.tension_min;
    js["tension_max"] = sg.tension_max;
    js["margin_max"] = sg.margin_max;
    rep["segments"].push_back(js);
  }
  rep["max_deviation_from_analytic_deg"] = r.max_deviation_from_analytic_deg;
  rep["tension_floor"] = floor_json(r.floor, r.planning_f_min);
  rep["tension_loop"] = tension_loop_json(r.tension_loop);
  rep["integrator"] = {{"on", r.integrator.ki > 0},
                       {"ki", r.integrator.ki},
                       {"integrator_limit", r.integrator.integrator_limit},
                       {"response_pole", to_json(r.integrator.response_pole)},
                       {"units", {{"ki", "N·m/(rad·s)"}, {"integrator_limit", "N·m"}, {"response_pole", "rad/s"}}}};
  // The segments' tensions are the plant's true ones.
  rep["tension_tolerance"] = r.tension_tolerance;
  rep["tensions_within_limits"] = tensions_within_limits(r);
  return rep;
}

nlohmann::json to_json(const RampReport& r) {
  nlohmann::json floor = floor_json(r.floor, r.planning_f_min);
  nlohmann::json rep;
  rep["finger"] = {{"name", r.finger}, {"source", r.finger_source}, {"joints", r.joints}};
  rep["plant"] = r.plant;
  rep["controller"] = law_name(r.gain.law);
  rep["mode"] = tendon::to_string(tendon::ControlMode::torque);
  rep["joint"] = r.joints[static_cast<std::size_t>(r.joint)];
  rep["rate_hz"] = r.rate_hz;
  rep["limits"] = {{"f_min", r.f_min}, {"f_max", r.f_max}};
  rep["peak_reference_torque"] = r.peak;
  rep["model"] = model_json(r.model, r.gain, r.kp_internal);
  rep["gain_rule"] = r.gain_rule;
  rep["saturation_reference_torque"] = r.saturation_reference_torque;
  rep["saturation_reference_torque_predicted"] = r.saturation_reference_torque_predicted;
  rep["saturation_reference_torque_planned"] = r.saturation_reference_torque_planned;
  if (r.prediction_pose_deg.size() > 0) rep["prediction_pose_deg"] = to_json(r.prediction_pose_deg);
  rep["tension_floor"] = floor;
  rep["tension_loop"] = tension_loop_json(r.tension_loop);
  rep["tension_min"] = r.tension_min;
  rep["tension_max"] = r.tension_max;
  rep["true_tension_min"] = r.true_tension_min;
  rep["true_tension_max"] = r.true_tension_max;
  rep["tension_tolerance"] = r.tension_tolerance;
  rep["tensions_within_limits"] = tensions_within_limits(r);
  rep["margin_max"] = r.margin_max;
  nlohmann::json most = nlohmann::json::object();
  for (std::size_t j = 0; j < r.joints.size(); ++j) most[r.joints[j]] = r.max_abs_torque(static_cast<Eigen::Index>(j));
  rep["max_abs_torque"] = most;
  rep["max_abs_unramped_torque"] = r.max_abs_unramped_torque;
  rep["max_error_to_scaled_solution"] = r.max_error_to_scaled_solution;
  return rep;
}

nlohmann::json to_json(const FaultResult& r) {
  return {{"name", r.name},
          {"description", r.description},
          {"fault_start", r.fault_start},
          {"fault_end", r.fault_end},
          {"tension_min", r.tension_min},
          {"tension_max", r.tension_max},
          {"commanded_min", r.commanded_min},
          {"commanded_max", r.commanded_max},
          {"slack_ms", r.slack_ms},
          {"nonfinite_commands", r.nonfinite_commands},
          {"fault_ticks", r.fault_ticks},
          {"saturated_ticks", r.saturated_ticks},
          {"plant_saturated_ticks", r.plant_saturated_ticks},
          {"recovered", r.recovered},
          {"recovery_s", r.recovery_s},
          {"max_deviation_deg", r.max_deviation_deg},
          {"final_error_deg", r.final_error_deg},
          {"slack_after_fault_ms", r.slack_after_fault_ms},
          {"watchdog_trips", r.watchdog_trips},
          {"max_interval_ms", r.max_interval_ms},
          {"surface_force_max", r.surface_force_max}};
}

nlohmann::json to_json(const FaultSettings& s) {
  return {{"finger", {{"name", s.finger.name}, {"source", s.finger.source}, {"joints", s.finger.joints}}},
          {"controller", law_name(Law::joint_space)},
          {"mode", tendon::to_string(tendon::ControlMode::stiffness)},
          {"target_deg", to_json(Eigen::VectorXd(s.target / kDeg))},
          {"step_back", s.step_back},
          {"fault_start", s.fault_start},
          {"fault_end", s.fault_end},
          {"duration", s.duration},
          {"f_min", s.f_min},
          {"f_max", s.f_max},
          {"gain_rule", rule_name(s.rule)},
          {"pole", s.rule_value},
          {"slack_guard_gain", s.slack_guard},
          {"lock_pole", s.lock_pole},
          {"tension_floor", s.floor},
          {"feedforward", s.feedforward},
          {"integrator", s.integrator},
          {"plant", plant_name(s.plant)},
          {"watchdog", s.watchdog},
          {"watchdog_hold", s.hold_tension ? "tension" : "position"},
          {"latency", s.latency.total() > 0 ? s.latency.source : builtin_latency().source},
          {"timing_seed", s.timing_seed},
          {"slack_threshold", s.f_min / 2},
          {"recovery_band_deg", s.band * s.target.cwiseAbs().maxCoeff() / kDeg},
          {"settle_hold", s.settle_hold},
          {"units", {{"time", "s"}, {"tension", "N"}, {"slack_ms", "ms"}, {"angles", "deg"}}}};
}

nlohmann::json to_json(const PilResult& r) {
  const PilSettings& s = r.settings;
  return {
      {"image", s.image},
      {"finger", r.pil.report.finger},
      {"law", law_name(r.pil.report.law)},
      {"plant", r.pil.report.plant},
      {"duration_s", r.pil.settings.duration},
      {"ticks", r.ticks.size()},
      {"max_angle_diff_deg", r.max_angle_diff_deg},
      {"max_tension_diff_N", r.max_tension_diff_N},
      {"max_command_diff_V", r.max_command_diff_V},
      {"instructions_max", r.instructions_max},
      {"instructions_p99", r.instructions_p99},
      {"instructions_p50", r.instructions_p50},
      {"stack_bytes", r.end.stack_bytes},
      {"faults",
       {{"drop_frames", s.drop_frames},
        {"corrupt_frames", s.corrupt_frames},
        {"stall_ms", s.stall_ms},
        {"fault_at_s", s.fault_at}}},
      {"frames_lost_injected", r.frames_lost_injected},
      {"holds", r.end.holds},
      {"recovered", r.recovered},
      {"target",
       {{"ticks", r.end.ticks},
        {"fresh", r.end.fresh},
        {"lost", r.end.lost},
        {"holds", r.end.holds},
        {"missing", r.end.missing},
        {"corrupt_frames", r.end.corrupt_frames},
        {"late_frames", r.end.late_frames},
        {"out_of_sequence", r.end.out_of_sequence},
        {"lost_ticks_before_hold", r.lost_ticks_before_hold},
        {"tick_instructions_max", r.end.tick_instructions_max}}},
      {"u_max_V", r.u_max},
      {"commands_outside_limits", r.commands_outside_limits},
      {"nonfinite_commands", r.nonfinite_commands},
      {"wall_s", r.wall_s},
      {"step", to_json(r.pil.report)},
      {"host_step", to_json(r.host.report)},
  };
}

}  // namespace tendon_cli
