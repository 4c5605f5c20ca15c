// tendon-sim faults: the fault scenarios on a simulated finger (R2 by default).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/faults.hpp"
#include "json.hpp"

namespace tendon_cli {

void add_faults_command(CLI::App& app, int& exit_code) {
  struct Args {
    std::vector<std::string> only;
    std::string finger = "r2-index";
    std::string csv_dir;
    std::string latency_file;
    bool json = false;
    FaultSettings st;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "faults",
      "Fault scenarios on the simulated finger (R2 index finger, or --finger FILE): joint-space law (30) in "
      "stiffness mode, step to the finger's step_deg and back, sensor, actuator and contact faults "
      "(docs/faults.md)");
  add_finger_option(*cmd, a->finger, "its faults block picks the joint, the tendon and the impacts");
  cmd->add_flag("--json", a->json, "Print one JSON object instead of the table");
  cmd->add_option("--scenario", a->only, "Run only this scenario (repeatable)");
  cmd->add_option("--out,--csv-dir", a->csv_dir,
                  "Folder for one CSV per scenario, one row per tick (--csv-dir: the 1.x spelling, kept through 2.x)");
  cmd->add_option("--fault-start", a->st.fault_start, "When the transient faults are set [s]")->capture_default_str();
  cmd->add_option("--fault-end", a->st.fault_end, "When they are cleared; recovery is judged from here [s]")
      ->capture_default_str();
  cmd->add_option("--step-back", a->st.step_back, "When the reference returns to zero [s]")->capture_default_str();
  cmd->add_option("--duration", a->st.duration, "Run length [s]")->capture_default_str();
  cmd->add_option(
         "--stall-at", a->st.stall_at,
         "When the tick that stalls is due, for stall_5ms, stall_20ms, stall_100ms and stall_1000ms [s] (default: the "
         "tick after the reference steps back, when the command changes most)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--watchdog", a->st.watchdog,
                  "The drive's watchdog: a drive with no new command for this long holds its actuator until the "
                  "next one [s] (0: off, the plant runs on with the last command however late the loop is)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag_callback(
      "--hold-position", [a] { a->st.hold_tension = false; },
      "The watchdog's hold keeps every actuator where it is, as a brake, whatever the tension (by default a drive "
      "whose tendon reads below the controller's planning floor lets go and pulls it back to the floor, so that the "
      "tendons stay taut while the finger coasts; docs/faults.md)");
  cmd->add_option("--latency", a->latency_file,
                  "The jitter scenario's wake-up latency: a histogram as cyclictest --histfile writes it "
                  "('latency_us count' per line; default: the one measured on the development machine, "
                  "data/latency/cyclictest-1khz.hist)");
  cmd->add_option("--gain-rule", a->st.rule,
                  "How the gains follow from --pole (as for step): fastest-pole, tension-gain or every-joint-pole")
      ->transform(CLI::CheckedTransformer(gain_rules()))
      ->capture_default_str();
  cmd->add_flag_callback(
      "--no-floor", [a] { a->st.floor = false; },
      "Plan at f_min itself: no tension-floor margin (tendon::FloorSettings), the law as the paper wrote it");
  cmd->add_flag_callback(
      "--no-feedforward", [a] { a->st.feedforward = false; },
      "No feedforward of the stall voltage r f_d in the tension loop (see step --help)");
  cmd->add_flag("--integrator", a->st.integrator, "The stiffness law's designed integrator (see step --help)");
  add_plant_option(*cmd, a->st.plant);
  cmd->add_option("--slack-guard", a->st.slack_guard,
                  "Slack guard gain [V/N]: extra pull on a tendon read below f_min (0: the law as written)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--lock-pole", a->st.lock_pole,
                  "Actuator lock when the tension loop cannot run: lock_gain = kd * this [rad/s] (0: release to 0 V)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--pole", a->st.rule_value, "The gain rule's target pole [rad/s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->callback([a, &exit_code] {
    // The finger's step and limits; the timeline and gains as given.
    a->st = fault_settings(finger_of(a->finger), a->st);
    if (!a->latency_file.empty()) a->st.latency = load_latency_histogram(a->latency_file);
    const FaultSettings& st = a->st;
    for (double v : {st.fault_start, st.fault_end, st.step_back, st.duration})
      if (!std::isfinite(v) || v < 0)
        throw UsageError("--fault-start, --fault-end, --step-back and --duration must be finite and >= 0");
    if (!(st.fault_start < st.fault_end) || !(st.fault_end + st.settle_hold <= st.duration))
      throw UsageError("need --fault-start < --fault-end <= --duration - " + std::to_string(st.settle_hold) + " s");
    const std::vector<std::string> names = a->only.empty() ? fault_scenario_names() : a->only;
    // Throws UsageError for an unknown name before any output.
    std::vector<FaultRun> runs = run_fault_runs(names, st, !a->csv_dir.empty());
    if (!a->csv_dir.empty()) {
      std::filesystem::create_directories(a->csv_dir);
      for (FaultRun& run : runs) {
        write_fault_csv(run, a->csv_dir + "/faults_" + run.result.name + ".csv");
        run.rows.clear();
      }
    }
    if (a->json) {
      nlohmann::json j;
      j["settings"] = to_json(st);
      j["scenarios"] = nlohmann::json::array();
      for (const FaultRun& r : runs) j["scenarios"].push_back(to_json(r.result));
      std::cout << j.dump(2) << "\n";
    } else {
      std::printf(
          "Fault scenarios on %s: joint-space law, stiffness mode, step to %s deg at 0 s and back at %.1f s;\n"
          "transient faults during [%.1f, %.1f] s; f in [%.1f, %.1f] N; slack: f < %.2f N\n\n",
          st.finger.name.c_str(), degrees(st.target).c_str(), st.step_back, st.fault_start, st.fault_end, st.f_min,
          st.f_max, st.f_min / 2);
      std::printf("%-19s %8s %8s %8s %8s %9s %9s %10s\n", "scenario", "f min N", "f max N", "slack ms", "nonfin",
                  "fault tk", "recovered", "dev deg");
      for (const FaultRun& run : runs) {
        const FaultResult& r = run.result;
        char rec[32];
        if (r.recovered)
          std::snprintf(rec, sizeof rec, "%.2f s", r.recovery_s);
        else
          std::snprintf(rec, sizeof rec, "no");
        std::printf("%-19s %8.2f %8.2f %8.0f %8lld %9lld %9s %10.2f\n", r.name.c_str(), r.tension_min, r.tension_max,
                    r.slack_ms, static_cast<long long>(r.nonfinite_commands), static_cast<long long>(r.fault_ticks),
                    rec, r.max_deviation_deg);
      }
      std::printf(
          "\n(recovered: time after %.1f s until every joint stays within %.1f deg of the reference;\n"
          " dev: largest difference from the fault-free run)\n",
          st.fault_end, st.band * st.target.cwiseAbs().maxCoeff() * 180.0 / M_PI);
    }
    exit_code = 0;
  });
}

}  // namespace tendon_cli
