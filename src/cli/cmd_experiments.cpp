// tendon-sim step | compare | torque-ramp: the experiments of section 8.
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/experiments.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/identify.hpp"
#include "json.hpp"
#include "tendon/experiments/pil.hpp"
#include "plot.hpp"

namespace tendon_cli {

FingerSpec finger_of(const std::string& name_or_path) {
  FingerSpec f = load_finger(name_or_path);
  for (const std::string& w : f.warnings) std::cerr << "warning: " << w << "\n";
  const std::string d = describe_defaults(f);
  if (!d.empty()) std::cerr << d << "\n";
  return f;
}

std::string degrees(const Eigen::VectorXd& q) {
  std::string s = "(";
  char b[32];
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%g", i ? ", " : "", q(i) * 180.0 / M_PI);
    s += b;
  }
  return s + ")";
}

namespace {

// One angle per joint [deg] -> [rad]; an empty text: the finger's step_deg.
Eigen::VectorXd parse_target(const std::string& text, const FingerSpec& finger) {
  if (text.empty()) return finger.step_deg * (M_PI / 180.0);
  std::vector<double> v;
  std::stringstream ss(text);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    char* end = nullptr;
    const double d = std::strtod(cell.c_str(), &end);
    if (cell.empty() || *end != '\0' || !std::isfinite(d))
      throw UsageError("--target-deg: '" + cell + "' is not a number (expected one angle in degrees per joint, e.g. " +
                       "0,45,90)");
    v.push_back(d);
  }
  if (static_cast<int>(v.size()) != finger.n())
    throw UsageError("--target-deg: expected " + std::to_string(finger.n()) + " angles in degrees (one per joint of '" +
                     finger.name + "'), got " + std::to_string(v.size()));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())) * (M_PI / 180.0);
}

// A joint of the finger by name or by index.
int joint_index(const FingerSpec& f, const std::string& text) {
  for (std::size_t j = 0; j < f.joints.size(); ++j)
    if (f.joints[j] == text) return static_cast<int>(j);
  char* end = nullptr;
  const long k = std::strtol(text.c_str(), &end, 10);
  if (!text.empty() && *end == '\0' && k >= 0 && k < f.n()) return static_cast<int>(k);
  std::string names;
  for (const std::string& j : f.joints) names += (names.empty() ? "" : ", ") + j;
  throw UsageError("--joint: '" + text + "' is not a joint of '" + f.name + "' (" + names + ", or 0.." +
                   std::to_string(f.n() - 1) + ")");
}

void add_step_options(CLI::App& cmd, StepSettings& s, std::string& target, std::string& finger) {
  add_finger_option(cmd, finger);
  cmd.add_option("--target-deg", target,
                 "Step target, one angle per joint, comma-separated [deg] (default: the finger's step_deg; R2: "
                 "0,45,90)");
  cmd.add_option("--duration", s.duration, "Run length [s]; the reference returns to zero at half of it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--fmin", s.f_min, "Lower tension limit [N] (default: the finger's; R2: 8.9)");
  cmd.add_option("--fmax", s.f_max, "Upper tension limit [N] (default: the finger's; R2: 178)");
  cmd.add_option("--gain-rule", s.rule,
                 "How both laws' gains follow from --pole: fastest-pole (equal fastest analytic joint pole), "
                 "tension-gain (equal peak tension-feedback gain, --pole is the tendon tension-loop pole) or "
                 "every-joint-pole (joint space: every joint's pole of (35) at --pole, one k_p per joint; tendon "
                 "space as fastest-pole); a finger file's gains block, if any, is used instead")
      ->transform(CLI::CheckedTransformer(gain_rules()))
      ->capture_default_str();
  cmd.add_option("--pole", s.rule_value, "The gain rule's target pole [rad/s]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--ideal-sensors", s.ideal_sensors, "No sensor noise or quantisation");
  cmd.add_flag_callback(
      "--no-floor", [&s] { s.floor = false; },
      "Plan at f_min itself: no tension-floor margin (tendon::FloorSettings), the law as the paper wrote it");
  cmd.add_flag_callback(
      "--no-feedforward", [&s] { s.feedforward = false; },
      "No feedforward of the stall voltage r f_d in the tension loop (tendon::TensionLoopSettings): the "
      "proportional loop as the paper wrote it, whose tensions sag by about r f / k_p");
  cmd.add_flag("--integrator", s.integrator,
               "The stiffness law's integrator as tune designs it: sized for the finger file's tolerances, it "
               "removes the offset model error leaves and leaves the designed response (35) alone (default: "
               "off, the law (22) as the paper wrote it)");
  add_plant_option(cmd, s.plant);
  cmd.add_option("--friction", s.friction,
                 "Sheath friction mu theta on every tendon (0: none): the tension reaching the finger is "
                 "f exp(-mu theta) while the tendon slides toward its actuator, f exp(mu theta) while it slides "
                 "away (tendon::sim::PlantConfig::sheath_friction)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_flag("--correct-sheath", s.correct_sheath,
               "The controller reads each tension as the finger's side of its sheath, with --friction known "
               "exactly (tendon::SheathSettings, docs/api.md): a joint the sheath holds moves as a free one "
               "would (default: off, the load cells read as they are)");
}

// A number for a table whose header gives the unit; a settling time of -1
// means not settled within the segment ("> horizon", or "never").
std::string cell(double v, int prec = 2, double horizon = 0.0) {
  if (v < 0) {
    char b[32];
    std::snprintf(b, sizeof b, "> %.1f", horizon);
    return horizon > 0 ? std::string(b) : std::string("never");
  }
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

// A joint's name as a file name, as scripts/plot.py makes it: lower case,
// runs of other characters as one '_'.
std::string file_stem(const std::string& name) {
  std::string s;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) != 0)
      s += static_cast<char>(std::tolower(u));
    else if (!s.empty() && s.back() != '_')
      s += '_';
  }
  while (!s.empty() && s.back() == '_') s.pop_back();
  return s.empty() ? "joint" : s;
}

// A settling time with its unit, or "never" (-1: not settled).
std::string seconds(double v) { return v < 0 ? std::string("never") : cell(v) + " s"; }

// What the step's commands take: the step's settings, the target and the
// finger as typed, the law, the outputs.
struct StepArgs {
  StepSettings s;
  std::string target;
  std::string finger = "r2-index";
  std::string controller = law_name(Law::joint_space);
  std::string out;
  bool json = false;
  bool no_plots = false;
};

// Each joint's settling, wrong-way motion and overshoot, out and back.
void print_segments(const StepReport& r) {
  for (std::size_t sg = 0; sg < 2; ++sg)
    for (std::size_t j = 0; j < r.segments[sg].joints.size(); ++j) {
      const JointStepReport& m = r.segments[sg].joints[j];
      std::printf("  %s %-8s settling %s (analytic %s), wrong-way %.2f deg, overshoot %.2f deg\n",
                  sg == 0 ? "out " : "back", r.joints[j].c_str(), seconds(m.settling_time).c_str(),
                  seconds(m.analytic_settling_time).c_str(), m.wrong_way_deg, m.overshoot_deg);
    }
}

std::string tensions(const StepSegmentReport& sg) {
  return cell(sg.tension_min, 1) + " .. " + cell(sg.tension_max, 1) + " N";
}

void print_table(const StepRun& js, const StepRun& ts, std::ostream& os) {
  const std::vector<std::string>& names = js.report.joints;
  os << "Finger '" << js.report.finger << "': step to " << degrees(js.settings.target)
     << " deg at t = 0 and back at t = " << js.settings.duration / 2 << " s; " << js.report.gain_rule << "\n\n";
  const double half = js.settings.duration / 2;
  char line[256];
  std::snprintf(line, sizeof line, "%-8s %-9s | %-29s | %-29s\n", "segment", "joint", "joint space (30)",
                "tendon space (20)(21)");
  os << line;
  std::snprintf(line, sizeof line, "%-8s %-9s | %9s %9s %9s | %9s %9s %9s\n", "", "", "settle s", "(35) s", "wrong deg",
                "settle s", "(27) s", "wrong deg");
  os << line << std::string(80, '-') << "\n";
  auto wrong = [](const JointStepReport& x) {
    return x.stepped() ? cell(x.wrong_way_deg, 2) : cell(x.max_deviation_deg, 2) + "*";
  };
  for (std::size_t sg = 0; sg < 2; ++sg) {
    const StepSegmentReport& sa = js.report.segments[sg];
    const StepSegmentReport& sb = ts.report.segments[sg];
    for (std::size_t j = 0; j < sa.joints.size(); ++j) {
      const JointStepReport& a = sa.joints[j];
      const JointStepReport& b = sb.joints[j];
      std::snprintf(line, sizeof line, "%-8s %-9s | %9s %9s %9s | %9s %9s %9s\n", sg == 0 ? "out" : "back",
                    names[j].c_str(), cell(a.settling_time, 2, half).c_str(), cell(a.analytic_settling_time).c_str(),
                    wrong(a).c_str(), cell(b.settling_time, 2, half).c_str(), cell(b.analytic_settling_time).c_str(),
                    wrong(b).c_str());
      os << line;
    }
    std::snprintf(line, sizeof line, "%-8s %-9s | %29s | %29s\n", "", "tensions", tensions(sa).c_str(),
                  tensions(sb).c_str());
    os << line;
  }
  os << "(settle: 2% band, simulated; (35)/(27): the analytic model's settling time; wrong: motion against the step;\n"
        " * for a joint that is not stepped: its largest excursion)\n";
}

// Whether a run's true tensions stayed within [f_min, f_max], widened by
// what the load cells cannot resolve (`unseen`); if not, one line on
// stderr, and the run's exit status is 1 (docs/api.md, "The tension loop").
int tension_limits_status(const std::string& what, double lowest, double highest, double f_min, double f_max,
                          double unseen) {
  if (tensions_within(lowest, highest, f_min, f_max, unseen)) return 0;
  std::fprintf(stderr,
               "tendon-sim: %s: the true tensions left [f_min, f_max] = [%.2f, %.2f] N (by more than the load cells' "
               "%.2f N of noise): %.2f .. %.2f N; exit status 1\n",
               what.c_str(), f_min, f_max, unseen, lowest, highest);
  return 1;
}

// step --reference: the plan's run, its log, and whether the true tensions
// stayed within the limits (exit status 1 if not, as for the other runs).
int run_reference(StepSettings st, const std::string& plan_file, const std::string& csv, const std::string& out,
                  bool json) {
  const ReferencePlan plan = read_plan(plan_file, st.finger.n());
  st.duration = plan.duration();
  ProgressLine line("step --reference", "simulated s");
  st.progress = std::ref(line);
  const PlanRun run = run_plan(st, plan);
  if (!csv.empty()) write_plan_log(run, csv);
  if (!out.empty()) {
    std::filesystem::create_directories(out);
    write_plan_log(run, out + "/step.csv");
  }
  const double unseen = unseen_tension(st.finger, st.ideal_sensors);
  const bool within = tensions_within(run.true_tension_min, run.true_tension_max, run.f_min, run.f_max, unseen);
  if (json) {
    nlohmann::json j;
    j["finger"] = st.finger.name;
    j["plan"] = plan_file;
    j["duration"] = plan.duration();
    j["ticks"] = run.rows.size();
    j["fault_ticks"] = run.fault_ticks;
    j["f_min"] = run.f_min;
    j["f_max"] = run.f_max;
    j["true_tension_min"] = run.true_tension_min;
    j["true_tension_max"] = run.true_tension_max;
    j["tensions_within_limits"] = within;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf(
        "finger '%s' on the plan %s: %zu ticks (%.1f s), %d fault ticks; true tensions %.2f .. %.2f N in "
        "[%.2f, %.2f]%s\n",
        st.finger.name.c_str(), plan_file.c_str(), run.rows.size(), plan.duration(), run.fault_ticks,
        run.true_tension_min, run.true_tension_max, run.f_min, run.f_max, within ? "" : ": NOT within");
  }
  if (!csv.empty()) std::cerr << "tendon-sim: wrote " << csv << "\n";
  if (!out.empty()) std::cerr << "tendon-sim: wrote " << out << "/step.csv\n";
  return tension_limits_status("step --reference", run.true_tension_min, run.true_tension_max, run.f_min, run.f_max,
                               unseen);
}

}  // namespace

void add_experiment_commands(CLI::App& app, int& exit_code) {
  // ---- hand
  {
    struct Args {
      StepSettings s;
      std::vector<std::string> fingers;
      std::string controller = law_name(Law::joint_space);
      std::string out;
      bool json = false;
    };
    auto a = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "hand",
        "Several fingers in one 1 kHz loop, each with its own map, controller and plant: the step of `step` on "
        "each (to its step_deg and back), with one status per finger and the cost of the hand's tick");
    cmd->add_option("--finger", a->fingers, "A finger of the hand: r2-index or a finger file (repeat per finger)")
        ->required();
    add_law_option(*cmd, a->controller);
    cmd->add_option("--duration", a->s.duration, "Run length [s]; the references return to zero at half of it")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_flag("--ideal-sensors", a->s.ideal_sensors, "No sensor noise or quantisation");
    cmd->add_option("--out", a->out,
                    "Folder for hand.json and one CSV per finger, hand_<i>_<name>.csv, with the columns of step --csv");
    cmd->add_flag("--json", a->json, "Print the hand's report as JSON");
    cmd->callback([a, &exit_code] {
      HandSettings hs;
      for (const std::string& f : a->fingers) {
        StepSettings st = a->s;
        st.finger = finger_of(f);
        st.law = laws().at(a->controller);
        hs.fingers.push_back(st);
      }
      ProgressLine line("hand", "simulated s");
      hs.progress = std::ref(line);
      const HandRun run = run_hand(hs);
      nlohmann::json j = {{"ticks", run.ticks},
                          {"tick_p50_us", run.tick_p50_us},
                          {"tick_max_us", run.tick_max_us},
                          {"fingers", nlohmann::json::array()}};
      for (std::size_t i = 0; i < run.fingers.size(); ++i) {
        nlohmann::json f = to_json(run.fingers[i].report);
        f["fault_ticks"] = run.fault_ticks[i];
        j["fingers"].push_back(f);
      }
      if (!a->out.empty()) {
        std::filesystem::create_directories(a->out);
        std::string files;
        for (std::size_t i = 0; i < run.fingers.size(); ++i) {
          const std::string name = "hand_" + std::to_string(i) + "_" + file_stem(run.fingers[i].report.finger) + ".csv";
          write_step_csv(run.fingers[i], a->out + "/" + name);
          files += ", " + name;
        }
        std::ofstream(a->out + "/hand.json") << j.dump(2) << "\n";
        std::cerr << "tendon-sim: wrote " << a->out << "/hand.json" << files << "\n";
      }
      if (a->json) {
        std::cout << j.dump(2) << "\n";
      } else {
        std::printf("hand of %zu fingers, %s-space law, %lld ticks; one tick of the hand p50 %.1f us, max %.0f us\n",
                    run.fingers.size(), a->controller.c_str(), static_cast<long long>(run.ticks), run.tick_p50_us,
                    run.tick_max_us);
        for (std::size_t i = 0; i < run.fingers.size(); ++i) {
          const StepReport& r = run.fingers[i].report;
          std::printf("finger %zu '%s' (%zu joints): %lld fault ticks\n", i, r.finger.c_str(), r.joints.size(),
                      static_cast<long long>(run.fault_ticks[i]));
          print_segments(r);
        }
      }
      exit_code = 0;
    });
  }
  // ---- step
  {
    struct Args : StepArgs {
      std::string csv, reference;
    };
    auto a = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "step", "The step of sections 8.1-8.2 on the simulated finger (R2 index finger, or --finger FILE)");
    add_law_option(*cmd, a->controller);
    add_step_options(*cmd, a->s, a->target, a->finger);
    cmd->add_option("--csv", a->csv, "Write one row per controller tick to FILE");
    cmd->add_option("--reference", a->reference,
                    "Follow this plan instead of the step: CSV t, q0..q{n-1} [rad] and optionally tension (internal "
                    "tension along w [N]), as excite writes it; --csv then writes the log identify reads (readings "
                    "of q, x and f, true tensions, u)")
        ->check(CLI::ExistingFile);
    cmd->add_option("--out", a->out, "Folder for step.csv (one row per controller tick) and step.json (the report)");
    cmd->add_flag("--json", a->json, "Print the report as JSON");
    cmd->add_flag("--realtime", a->s.realtime, "Run on the wall clock at 1 kHz and report period lateness");
    add_mjcf_options(*cmd, a->s.plant.mjcf);
    cmd->callback([a, cmd, &exit_code] {
      if (!a->s.plant.mjcf.file.empty()) {
        if (a->s.plant.kind != PlantKind::native)
          throw UsageError("step: --mjcf runs your model; --plant " + std::string(plant_kind_name(a->s.plant.kind)) +
                           " is not taken with it");
        // The finger file gives what the model does not (its R2 defaults for
        // actuators and tendons are the model's here: not reported).
        const FingerSpec base = load_finger(a->finger);
        a->s.finger = finger_from_mjcf(a->s.plant.mjcf, cmd->count("--finger") ? &base : nullptr);
        for (const std::string& w : a->s.finger.warnings) std::cerr << "tendon-sim: " << w << "\n";
        a->s.plant.kind = PlantKind::mjcf;
      } else {
        a->s.finger = finger_of(a->finger);
      }
      a->s.target = parse_target(a->target, a->s.finger);
      a->s.law = laws().at(a->controller);
      if (a->s.realtime) {
        tendon::experiments::require_constant_arms(a->s.finger, "step --realtime");  // before saying it runs
        std::cerr << "tendon-sim: running " << a->s.duration << " s on the wall clock...\n";
      }
      ProgressLine line("step", "simulated s");
      if (!a->s.realtime) a->s.progress = std::ref(line);
      a->s.notice = [](const std::string& s) { std::cerr << "warning: " << s << "\n"; };
      if (!a->reference.empty()) {
        exit_code = run_reference(a->s, a->reference, a->csv, a->out, a->json);
        return;
      }
      const StepRun run = run_step(a->s);
      if (!a->csv.empty()) write_step_csv(run, a->csv);
      if (!a->out.empty()) {
        std::filesystem::create_directories(a->out);
        write_step_csv(run, a->out + "/step.csv");
        std::ofstream(a->out + "/step.json") << to_json(run).dump(2) << "\n";
        std::cerr << "tendon-sim: wrote " << a->out << "/step.csv, step.json\n";
      }
      if (a->json) {
        std::cout << to_json(run).dump(2) << "\n";
      } else {
        std::cout << "finger '" << run.report.finger << "', " << law_name(run.report.law) << "-space law; "
                  << run.report.gain_rule << "\n";
        print_segments(run.report);
        if (a->s.realtime) {
          const tendon::sim::LatenessStats& ls = run.report.timing;
          std::printf(
              "  wall clock: %lld ticks; wake-up lateness p50 %.0f us, p99 %.0f us, p99.9 %.0f us, max %.0f us; "
              "%lld overruns, %lld periods skipped; the tick itself p50 %.1f us, max %.0f us; SCHED_FIFO %s, "
              "mlockall %s\n",
              static_cast<long long>(ls.ticks), ls.p50 * 1e6, ls.p99 * 1e6, ls.p999 * 1e6, ls.max * 1e6,
              static_cast<long long>(ls.overruns), static_cast<long long>(ls.skipped), ls.tick_p50 * 1e6,
              ls.tick_max * 1e6, ls.fifo ? "granted" : "refused", ls.locked ? "granted" : "refused");
        }
      }
      const auto [lo, hi] = true_tension_range(run.report);
      exit_code =
          tension_limits_status("step", lo, hi, run.settings.f_min, run.settings.f_max, run.report.tension_tolerance);
    });
  }
  // ---- compare
  {
    auto a = std::make_shared<StepArgs>();
    a->out = "out";
    auto* cmd = app.add_subcommand("compare", "Both laws on the same step: a table, CSVs and plots (Fig. 9, Fig. 11)");
    add_step_options(*cmd, a->s, a->target, a->finger);
    cmd->add_option("--out", a->out, "Folder for the CSV, JSON and PNG files")->capture_default_str();
    cmd->add_flag("--json", a->json, "Print both reports as one JSON object instead of the table");
    cmd->add_flag("--no-plots", a->no_plots, "Skip the PNG plots");
    cmd->callback([a, &exit_code] {
      a->s.finger = finger_of(a->finger);
      a->s.target = parse_target(a->target, a->s.finger);
      std::filesystem::create_directories(a->out);
      std::cerr << "tendon-sim: simulating the joint-space law, then the tendon-space law...\n";
      ProgressLine line("compare", "simulated s");
      StepSettings sj = a->s;
      sj.law = Law::joint_space;
      sj.progress = [&](double done, double total) { line(done, 2.0 * total); };
      const StepRun js = run_step(sj);
      StepSettings st = a->s;
      st.law = Law::tendon_space;
      st.progress = [&](double done, double total) { line(total + done, 2.0 * total); };
      const StepRun ts = run_step(st);
      write_step_csv(js, a->out + "/step_joint.csv");
      write_step_csv(ts, a->out + "/step_tendon.csv");
      const nlohmann::json both = {{law_name(Law::joint_space), to_json(js)},
                                   {law_name(Law::tendon_space), to_json(ts)}};
      std::ofstream(a->out + "/compare.json") << both.dump(2) << "\n";
      if (a->json) {
        std::cout << both.dump(2) << "\n";
      } else {
        print_table(js, ts, std::cout);
      }
      bool plotted = false;
      std::string names;
      for (const std::string& j : js.report.joints) names += (names.empty() ? "" : ",") + j;
      if (!a->no_plots)
        plotted =
            plot({"compare", a->out + "/step_joint.csv", a->out + "/step_tendon.csv", a->out, names, js.report.finger});
      // The one-joint figure shows the second joint (the only one of a one-joint finger).
      const std::string& shown = js.report.joints[js.report.joints.size() > 1 ? 1 : 0];
      std::cerr << "tendon-sim: wrote " << a->out << "/step_joint.csv, step_tendon.csv, compare.json"
                << (plotted ? ", step_compare.png, step_" + file_stem(shown) + ".png" : std::string()) << "\n";
      const auto [jlo, jhi] = true_tension_range(js.report);
      const auto [tlo, thi] = true_tension_range(ts.report);
      const double unseen = js.report.tension_tolerance;
      exit_code = std::max(
          tension_limits_status("compare, joint space", jlo, jhi, js.settings.f_min, js.settings.f_max, unseen),
          tension_limits_status("compare, tendon space", tlo, thi, ts.settings.f_min, ts.settings.f_max, unseen));
    });
  }
  // ---- compare-plants
  {
    struct Args : StepArgs {
      bool sensors = false;
    };
    auto a = std::make_shared<Args>();
    a->out = "out";
    auto* cmd = app.add_subcommand(
        "compare-plants",
        "The same step and controller on the native plant and on MuJoCo (the twin and the serial chain): "
        "the differences, CSVs and a plot (docs/mujoco.md)");
    add_finger_option(*cmd, a->finger);
    add_law_option(*cmd, a->controller);
    cmd->add_option("--target-deg", a->target,
                    "Step target, one angle per joint [deg] (default: the finger's step_deg)");
    cmd->add_option("--duration", a->s.duration, "Run length [s]; the reference returns to zero at half of it")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--mujoco-timestep", a->s.plant.timestep,
                    "MuJoCo's step (RK4) [s], at most 0.1 ms near a joint limit or the surface")
        ->check(CLI::Range(1e-6, 0.1))
        ->default_str("0.001");
    cmd->add_flag("--sensors", a->sensors,
                  "With the finger's sensor noise and quantisation (default: ideal sensors, so that the traces "
                  "differ by the physics alone)");
    cmd->add_option("--out", a->out, "Folder for the CSV, JSON and PNG files")->capture_default_str();
    cmd->add_flag("--json", a->json, "Print the comparison as JSON instead of the table");
    cmd->add_flag("--no-plots", a->no_plots, "Skip the PNG plot");
    cmd->callback([a, &exit_code] {
      if (!have_mujoco()) throw UsageError(without_mujoco("compare-plants"));  // before any other message
      a->s.finger = finger_of(a->finger);
      a->s.target = parse_target(a->target, a->s.finger);
      a->s.law = laws().at(a->controller);
      a->s.ideal_sensors = !a->sensors;
      if (!(a->s.plant.timestep > 0.0)) a->s.plant.timestep = 1e-3;
      std::filesystem::create_directories(a->out);
      ProgressLine progress("compare-plants", "simulated s");
      a->s.progress = std::ref(progress);
      const PlantComparison c = compare_plants(a->s, [](PlantKind k) {
        std::cerr << "tendon-sim: simulating the step on the " << plant_kind_name(k) << " plant...\n";
      });
      std::vector<StepRun> runs;
      for (const PlantComparisonRow& p : c.plants) {
        runs.push_back(p.run);
        write_step_csv(p.run, a->out + "/plant_" + p.run.report.plant + ".csv");
      }
      nlohmann::json j;
      j["finger"] = runs[0].report.finger;
      j["law"] = law_name(a->s.law);
      j["mujoco_timestep"] = a->s.plant.timestep;
      j["ideal_sensors"] = a->s.ideal_sensors;
      char line[256];
      std::ostringstream table;
      table << "Finger '" << runs[0].report.finger << "', " << law_name(a->s.law) << "-space law, step to "
            << degrees(runs[0].settings.target) << " deg and back at " << a->s.duration / 2 << " s; "
            << (a->s.ideal_sensors ? "ideal sensors" : "the finger's sensors") << "; MuJoCo RK4 at "
            << a->s.plant.timestep * 1e3 << " ms\n\n";
      std::snprintf(line, sizeof line, "%-14s | %-28s | %-28s | %12s %12s\n", "plant", "settling out [s]",
                    "settling back [s]", "max dq [deg]", "max df [N]");
      table << line;
      for (std::size_t p = 0; p < runs.size(); ++p) {
        const StepRun& r = runs[p];
        const double dq = c.plants[p].max_angle_diff_deg, df = c.plants[p].max_tension_diff_N;
        std::string settle[2];
        for (std::size_t g = 0; g < 2; ++g)
          for (const JointStepReport& m : r.report.segments[g].joints)
            settle[g] += (settle[g].empty() ? "" : " ") + cell(m.settling_time, 3);
        std::snprintf(line, sizeof line, "%-14s | %-28s | %-28s | %12.2e %12.2e\n", r.report.plant.c_str(),
                      settle[0].c_str(), settle[1].c_str(), dq, df);
        table << line;
        j["plants"][r.report.plant] = {{"max_angle_diff_deg", dq},
                                       {"max_tension_diff_N", df},
                                       {"csv", a->out + "/plant_" + r.report.plant + ".csv"},
                                       {"report", to_json(r.report)}};
      }
      table << "\n(max dq, max df: the largest differences from the native plant, tick by tick; settling: "
               "2% band, per joint, 0 for a joint that does not move)\n";
      std::ofstream(a->out + "/compare_plants.json") << j.dump(2) << "\n";
      if (a->json) {
        std::cout << j.dump(2) << "\n";
      } else {
        std::cout << table.str();
      }
      bool plotted = false;
      std::string names;
      for (const std::string& n : runs[0].report.joints) names += (names.empty() ? "" : ",") + n;
      if (!a->no_plots)
        plotted = plot({"plants", a->out + "/plant_native.csv", a->out + "/plant_mujoco.csv",
                        a->out + "/plant_mujoco-serial.csv", a->out, names, runs[0].report.finger});
      std::cerr << "tendon-sim: wrote " << a->out << "/plant_native.csv, plant_mujoco.csv, plant_mujoco-serial.csv, "
                << "compare_plants.json" << (plotted ? ", plants.png" : "") << "\n";
      exit_code = 0;
    });
  }
  // ---- torque-ramp
  {
    struct Args {
      RampSettings s;
      std::string finger = "r2-index";
      std::string joint;
      std::string csv;
      std::string out = "out";
      bool json = false;
      bool no_plots = false;
    };
    auto a = std::make_shared<Args>();
    auto* cmd = app.add_subcommand("torque-ramp",
                                   "Section 8.3: joint-space torque mode against a hard surface, one joint's torque "
                                   "ramped up and back down (R2: proximal, 0 -> 3 in-lb -> 0 with f in [4.4, 36] N, "
                                   "Fig. 12)");
    add_finger_option(*cmd, a->finger, "its torque_ramp block sets the defaults of --joint, --peak, --fmin and --fmax");
    cmd->add_option("--joint", a->joint,
                    "Joint to ramp, by name or index (default: the file's torque_ramp.joint, else the joint with "
                    "the largest surface normal)");
    cmd->add_option("--peak", a->s.peak,
                    "Peak reference torque [N*m] (default: the file's, else 4/3 of where the tension distribution "
                    "begins to scale)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--csv", a->csv, "CSV file (default: OUT/torque_ramp.csv)");
    cmd->add_option("--out", a->out, "Folder for the CSV and PNG files")->capture_default_str();
    cmd->add_option("--duration", a->s.duration, "Ramp up for half, down for half [s]")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--fmin", a->s.f_min, "Lower tension limit [N] (default: the file's torque_ramp, else its f_min)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--fmax", a->s.f_max, "Upper tension limit [N] (default: the file's torque_ramp, else its f_max)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--settle", a->s.settle,
                    "Time on the surface at the preload before the ramp, not recorded, so that the trace starts "
                    "from rest [s]")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_flag("--ideal-sensors", a->s.ideal_sensors, "No sensor noise or quantisation");
    cmd->add_flag_callback(
        "--no-floor", [a] { a->s.floor = false; },
        "Plan at f_min itself: no tension-floor margin (tendon::FloorSettings), the law as the paper wrote it");
    cmd->add_flag_callback(
        "--no-feedforward", [a] { a->s.feedforward = false; },
        "No feedforward of the stall voltage r f_d in the tension loop (see step --help)");
    cmd->add_option("--kd", a->s.kd,
                    "The law's damping k_d [V*s/m] (default: the finger file's gains, else 0). In torque mode it "
                    "only slows the tension loop: while the actuators move, the tensions lag by (G(0)^-1 + k_d) "
                    "xdot / (k_p + r), half the step's lag (k_d = G(0)^-1) at 0, where the motors' back EMF alone "
                    "damps")
        ->check(CLI::NonNegativeNumber);
    add_plant_option(*cmd, a->s.plant);
    cmd->add_option("--friction", a->s.friction,
                    "Sheath friction mu theta on every tendon (0: none; see step --help); with it the ramp also "
                    "plots the tension that reaches the finger against the one requested, torque_ramp_friction.png")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_flag("--json", a->json, "Print the report as JSON");
    cmd->add_flag("--no-plots", a->no_plots, "Skip the PNG plot");
    cmd->callback([a, &exit_code] {
      a->s.finger = finger_of(a->finger);
      if (!a->joint.empty()) a->s.joint = joint_index(a->s.finger, a->joint);
      std::filesystem::create_directories(a->out);
      ProgressLine line("torque-ramp", "simulated s");
      a->s.progress = std::ref(line);
      const RampRun run = run_torque_ramp(a->s);
      const std::string csv = a->csv.empty() ? a->out + "/torque_ramp.csv" : a->csv;
      write_ramp_csv(run, csv);
      const RampReport& r = run.report;
      const std::string& name = r.joints[static_cast<std::size_t>(r.joint)];
      if (a->json) {
        std::cout << to_json(r).dump(2) << "\n";
      } else {
        std::printf(
            "Torque ramp (section 8.3) on %s, joint-space torque mode, %s torque to %.4f N*m and back, "
            "f in [%.1f, %.1f] N:\n",
            r.finger.c_str(), name.c_str(), r.peak, r.f_min, r.f_max);
        // Where the arms change with the pose, the TDA's prediction is at the pose the run reached.
        const std::string at =
            r.prediction_pose_deg.size() > 0
                ? " at q = " + degrees(Eigen::VectorXd(r.prediction_pose_deg * (M_PI / 180.0))) + " deg"
                : "";
        if (r.planning_f_min > r.f_min) {
          std::printf(
              "  saturation began at a %s reference of %.3f N*m (the TDA%s predicts %.3f N*m at the tension floor's "
              "%.2f N, %.3f N*m at f_min)\n",
              name.c_str(), r.saturation_reference_torque, at.c_str(), r.saturation_reference_torque_planned,
              r.planning_f_min, r.saturation_reference_torque_predicted);
        } else {
          std::printf("  saturation began at a %s reference of %.3f N*m (the TDA%s predicts %.3f N*m)\n", name.c_str(),
                      r.saturation_reference_torque, at.c_str(), r.saturation_reference_torque_predicted);
        }
        std::printf("  tensions %.2f .. %.2f N as measured; the least true tension %.2f N\n", r.tension_min,
                    r.tension_max, r.true_tension_min);
        std::printf("  largest torque of the joints not ramped:");
        for (std::size_t j = 0; j < r.joints.size(); ++j)
          if (static_cast<int>(j) != r.joint)
            std::printf(" %s %.4f", r.joints[j].c_str(), r.max_abs_torque(static_cast<Eigen::Index>(j)));
        std::printf(" N*m (at most %.1f%% of the peak; the law's k_d %.4g V*s/m)\n",
                    100.0 * r.max_abs_unramped_torque / r.peak, r.model.kd);
        std::printf("  %s torque within %.4f N*m of the scaled solution alpha * reference\n", name.c_str(),
                    r.max_error_to_scaled_solution);
      }
      bool plotted = false;
      if (!a->no_plots) {
        std::vector<std::string> args = {"torque-ramp", csv, a->out, std::to_string(r.f_min)};
        args.push_back(std::to_string(r.f_max));
        args.push_back(std::to_string(r.joint));
        args.push_back(r.finger);
        args.insert(args.end(), r.joints.begin(), r.joints.end());
        plotted = plot(args);
        if (plotted && a->s.friction > 0.0) {
          plotted = plot({"ramp-friction", csv, a->out, std::to_string(a->s.friction), r.finger});
          if (plotted) std::cerr << "tendon-sim: wrote " << a->out << "/torque_ramp_friction.png\n";
        }
      }
      std::cerr << "tendon-sim: wrote " << csv << (plotted ? ", " + a->out + "/torque_ramp.png" : std::string())
                << "\n";
      exit_code = tension_limits_status("torque-ramp", r.true_tension_min, r.true_tension_max, r.f_min, r.f_max,
                                        r.tension_tolerance);
    });
  }
  // ---- pil
  {
    struct Args {
      PilSettings p;
      std::string target;
      std::string finger = "r2-index";
      std::string controller = law_name(Law::joint_space);
      std::string csv, host_csv, ticks_csv, out;
      bool json = false;
      bool no_plots = false;
    };
    auto a = std::make_shared<Args>();
    auto* cmd = app.add_subcommand(
        "pil",
        "Processor in the loop: the step with its controller on the fw_pil image under QEMU (mps2-an386, "
        "Cortex-M4F, float), the finger simulated here, one frame pair per 1 ms tick in lockstep; compared with the "
        "same controller run on the host in float (docs/firmware.md)");
    cmd->add_option("--image", a->p.image,
                    "The fw_pil ELF (default: build/firmware-m4/tests/firmware/pil/fw_pil.elf, what cmake --workflow "
                    "--preset firmware-m4 builds)");
    cmd->add_option("--qemu", a->p.qemu, "The QEMU to run")->capture_default_str();
    add_law_option(*cmd, a->controller);
    // The images run the law as the paper wrote it: the tension floor's
    // products cost about 200 instructions a tick, past the budget of 1200.
    a->p.step.floor = false;
    add_step_options(*cmd, a->p.step, a->target, a->finger);
    cmd->add_flag_callback(
        "--floor", [a] { a->p.step.floor = true; },
        "Run the tension floor (tendon::FloorSettings) on the target too; off by default, as in the firmware "
        "images (--no-floor is then the default)");
    auto* drop =
        cmd->add_option("--drop-frames", a->p.drop_frames, "Lose this many data frames in a row, once, from --fault-at")
            ->check(CLI::NonNegativeNumber);
    auto* corrupt = cmd->add_option("--corrupt-frames", a->p.corrupt_frames,
                                    "Flip one byte in this many data frames in a row, once, from --fault-at")
                        ->check(CLI::NonNegativeNumber);
    auto* stall = cmd->add_option("--stall-ms", a->p.stall_ms,
                                  "Stall the link once, from --fault-at, for this many ms of simulated time: the "
                                  "frames due meanwhile arrive together when it ends, late")
                      ->check(CLI::NonNegativeNumber);
    drop->excludes(corrupt, stall);
    corrupt->excludes(stall);
    cmd->add_option("--fault-at", a->p.fault_at, "When the link fault starts [s of simulated time]")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--timeout", a->p.timeout, "Wall-clock seconds to wait for any one answer of the image")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    cmd->add_option("--csv", a->csv, "Write the PIL run, one row per tick, with the columns of step --csv, to FILE");
    cmd->add_option("--host-csv", a->host_csv, "Write the host's float run, the same columns, to FILE");
    cmd->add_option("--ticks-csv", a->ticks_csv,
                    "Write how each tick ran on the target (link, lost, status, instructions) to FILE");
    cmd->add_option("--out", a->out,
                    "Write pil.csv and pil_host.csv (the columns of step --csv), pil_ticks.csv, pil.json and the "
                    "plots pil_trace.png (the target's trace over the host's) and pil_instructions.png (the "
                    "tick's instruction counts) into this folder");
    cmd->add_flag("--no-plots", a->no_plots, "With --out: skip the PNG plots");
    cmd->add_flag("--json", a->json, "Print the report as JSON");
    cmd->callback([a, &exit_code] {
      a->p.step.finger = finger_of(a->finger);
      a->p.step.target = parse_target(a->target, a->p.step.finger);
      a->p.step.law = laws().at(a->controller);
      PilResult r;
      try {
        r = run_pil(a->p);
      } catch (const PilError& e) {
        std::cerr << "tendon-sim: " << e.what() << "\n";
        exit_code = 1;
        return;
      }
      const nlohmann::json j = to_json(r);
      if (!a->out.empty()) {
        std::filesystem::create_directories(a->out);
        write_step_csv(r.pil, a->out + "/pil.csv");
        write_step_csv(r.host, a->out + "/pil_host.csv");
        write_pil_ticks_csv(r, a->out + "/pil_ticks.csv");
        std::ofstream(a->out + "/pil.json") << j.dump(2) << "\n";
        bool plotted = false;
        if (!a->no_plots) {
          std::string names;
          for (const std::string& n : r.pil.report.joints) names += (names.empty() ? "" : ",") + n;
          plotted = plot({"pil", a->out + "/pil.csv", a->out + "/pil_host.csv", a->out + "/pil_ticks.csv", a->out,
                          names, r.pil.report.finger});
        }
        std::cerr << "tendon-sim: wrote " << a->out << "/pil.csv, pil_host.csv, pil_ticks.csv, pil.json"
                  << (plotted ? ", pil_trace.png, pil_instructions.png" : "") << "\n";
      }
      if (!a->csv.empty()) write_step_csv(r.pil, a->csv);
      if (!a->host_csv.empty()) write_step_csv(r.host, a->host_csv);
      if (!a->ticks_csv.empty()) write_pil_ticks_csv(r, a->ticks_csv);
      if (a->json) {
        std::cout << j.dump(2) << "\n";
      } else {
        std::printf(
            "pil: finger '%s', %s-space law, %zu ticks on the target in %.1f s\n"
            "  against the host in float: angles within %.2g deg, tensions within %.2g N, commands within %.2g V\n"
            "  controller tick: %u instructions at most, p99 %u, median %u; stack %u bytes\n"
            "  link: %d frames lost by injection, %u ticks lost on the target, %u holds, %s; %d commands outside "
            "+-%g V, %d non-finite\n",
            r.pil.report.finger.c_str(), law_name(r.pil.report.law), r.ticks.size(), r.wall_s, r.max_angle_diff_deg,
            r.max_tension_diff_N, r.max_command_diff_V, r.instructions_max, r.instructions_p99, r.instructions_p50,
            r.end.stack_bytes, r.frames_lost_injected, r.end.lost, r.end.holds,
            r.recovered ? "recovered" : "NOT recovered", r.commands_outside_limits, r.u_max, r.nonfinite_commands);
      }
      exit_code = 0;
    });
  }
}

}  // namespace tendon_cli
