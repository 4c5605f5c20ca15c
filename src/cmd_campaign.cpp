// tendon-sim campaign [merge]: Monte-Carlo campaigns (campaign.hpp).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <set>

#include <nlohmann/json.hpp>

#include "campaign.hpp"
#include "commands.hpp"
#include "common.hpp"
#include "csv.hpp"
#include "faults.hpp"
#include "plot.hpp"

namespace tendon_cli {

namespace {

// The options a replay needs beside --replay SEED: those of the campaign
// that differ from the defaults.
std::string replay_options(const nlohmann::json& settings) {
  std::string o;
  const std::string finger = settings.value("finger_arg", std::string("r2-index"));
  if (finger != "r2-index") o += " --finger " + finger;
  char b[64];
  if (settings.value("duration", 4.0) != 4.0) {
    std::snprintf(b, sizeof b, " --duration %g", settings.value("duration", 4.0));
    o += b;
  }
  if (settings.value("watchdog", 0.05) != 0.05) {
    std::snprintf(b, sizeof b, " --watchdog %g", settings.value("watchdog", 0.05));
    o += b;
  }
  const std::string latency = settings.value("latency_arg", std::string());
  if (!latency.empty()) o += " --latency " + latency;
  return o;
}

nlohmann::json row_json(const CampaignRow& r, const std::string& options) {
  return {{"run", r.run},
          {"seed", r.seed},
          {"replay", "tendon-sim campaign --replay " + std::to_string(r.seed) + options},
          {"fault", r.fault},
          {"fault_at", r.fault_at},
          {"stall_ms", r.stall_ms},
          {"stall_at", r.stall_at},
          {"lowest_tension", r.lowest_tension},
          {"highest_tension", r.highest_tension},
          {"slack_ms", r.slack_ms},
          {"slack_at", r.slack_at},
          {"slack_tendon", r.slack_tendon},
          {"slack_class", r.slack_class},
          {"tracking_rms_deg", r.tracking_rms_deg},
          {"final_error_deg", r.final_error_deg},
          {"recovered", r.recovered},
          {"nonfinite_commands", r.nonfinite_commands},
          {"requests_outside", r.requests_outside},
          {"watchdog_trips", r.watchdog_trips},
          {"model_error",
           {{"stiffness", r.stiffness_error},
            {"dc_gain", r.dc_gain_error},
            {"radius", r.radius_error},
            {"load_cell_gain", r.load_cell_gain_error},
            {"load_cell_offset_N", r.load_cell_offset},
            {"sheath_friction", r.sheath_friction}}}};
}

nlohmann::json summary_json(const CampaignSummary& s, const std::string& options) {
  nlohmann::json j = {
      {"runs", s.runs},
      {"nonfinite_commands", s.nonfinite_commands},
      {"requests_outside_limits", s.requests_outside_limits},
      {"slack_runs", s.slack_runs},
      {"slack_classes", {{"unavoidable", s.unavoidable}, {"shortfall", s.shortfall}, {"unclassified", s.unclassified}}},
      {"slack_ms", {{"p50", s.slack_ms_p50}, {"p99", s.slack_ms_p99}, {"max", s.slack_ms_max}}},
      {"lowest_tension_N", s.lowest_tension},
      {"tracking_rms_deg", {{"p50", s.tracking_rms_p50}, {"p99", s.tracking_rms_p99}, {"max", s.tracking_rms_max}}},
      {"recovered_fraction", s.recovered_fraction},
      {"wall_s", s.elapsed_s >= 0 ? s.elapsed_s : s.wall_s},
      {"cpu_s_of_runs", s.wall_s}};
  j["worst"] = nlohmann::json::array();
  for (const CampaignRow& r : s.worst) j["worst"].push_back(row_json(r, options));
  return j;
}

void print_summary(const CampaignSummary& s, const std::string& options, std::ostream& os) {
  char b[512];
  std::snprintf(b, sizeof b,
                "%" PRId64 " runs: %" PRId64 " with a non-finite command, %" PRId64
                " with a request outside [f_min, f_max]\n"
                "slack in %" PRId64 " runs (%" PRId64 " unavoidable, %" PRId64 " controller shortfalls, %" PRId64
                " unclassified); slack p50 %.0f ms, p99 %.0f ms, max %.0f ms\n"
                "lowest true tension %.2f N; rms tracking error p50 %.2f deg, p99 %.2f deg, max %.2f deg\n"
                "recovered %.1f%% of the runs",
                s.runs, s.nonfinite_commands, s.requests_outside_limits, s.slack_runs, s.unavoidable, s.shortfall,
                s.unclassified, s.slack_ms_p50, s.slack_ms_p99, s.slack_ms_max, s.lowest_tension, s.tracking_rms_p50,
                s.tracking_rms_p99, s.tracking_rms_max, 100.0 * s.recovered_fraction);
  os << b;
  if (s.elapsed_s >= 0) {
    std::snprintf(b, sizeof b, "; %.1f s of wall-clock time (%.1f s in the runs)\n", s.elapsed_s, s.wall_s);
  } else {
    std::snprintf(b, sizeof b, "; %.1f s in the runs\n", s.wall_s);
  }
  os << b;
  if (!s.worst.empty()) {
    os << "worst runs (replay one with tendon-sim campaign --replay SEED" << options << "):\n";
    for (const CampaignRow& r : s.worst) {
      std::snprintf(b, sizeof b,
                    "  seed %-20" PRIu64 " slack %4.0f ms%s%s  lowest %6.2f N  rms %5.2f deg  %s  fault %s%s\n", r.seed,
                    r.slack_ms, r.slack_class.empty() ? "" : " ", r.slack_class.c_str(), r.lowest_tension,
                    r.tracking_rms_deg, r.recovered ? "recovered" : "NOT recovered", r.fault.c_str(),
                    r.stall_ms > 0 ? (", stall " + std::to_string(static_cast<int>(r.stall_ms)) + " ms").c_str() : "");
      os << b;
    }
  }
}

// A progress bar on stderr: redrawn in place on a terminal, a line every
// tenth otherwise.
class Progress {
 public:
  Progress() : tty_(isatty(2) != 0), start_(std::chrono::steady_clock::now()) {}
  void operator()(std::int64_t done, std::int64_t total) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = done > 0 ? s * static_cast<double>(total - done) / static_cast<double>(done) : 0.0;
    const int width = 30;
    const int filled = total > 0 ? static_cast<int>(width * done / total) : width;
    if (tty_) {
      std::fprintf(stderr, "\r  campaign [%s%s] %" PRId64 "/%" PRId64 " runs, %.1f s, %.0f s to go  ",
                   std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total, s, eta);
      if (done == total) std::fprintf(stderr, "\n");
    } else {
      const std::int64_t tenth = total > 0 ? done * 10 / total : 10;
      if (tenth > last_) {
        last_ = tenth;
        std::fprintf(stderr, "  campaign: %" PRId64 "/%" PRId64 " runs, %.1f s\n", done, total, s);
      }
    }
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::int64_t last_ = 0;
};

void plot_campaign(const std::string& csv, const std::string& out, double f_min, const std::string& title) {
  if (plot({"campaign", csv, out, std::to_string(f_min), title}))
    std::cerr << "tendon-sim: wrote " << out << "/campaign.png\n";
}

void parse_shard(const std::string& text, CampaignSettings& s) {
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument(text);
    s.shard = std::stoi(text.substr(0, slash));
    s.shards = std::stoi(text.substr(slash + 1));
  } catch (const std::exception&) {
    throw UsageError("--shard: '" + text + "' is not K/M (slice K of M, 1 <= K <= M)");
  }
  if (s.shards < 1 || s.shard < 1 || s.shard > s.shards) throw UsageError("--shard: '" + text + "' needs 1 <= K <= M");
}

}  // namespace

void add_campaign_command(CLI::App& app, int& exit_code) {
  struct Args {
    CampaignSettings s;
    std::string finger = "r2-index";
    std::string out = "out/campaign";
    std::string shard;
    std::string latency;
    std::uint64_t replay = 0;
    bool replaying = false;
    bool json = false;
    bool no_plots = false;
    std::vector<std::string> dirs;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "campaign",
      "Monte-Carlo campaign: many runs of the joint-space law on a finger whose model is wrong (tendon stiffness and "
      "G(0) +-20%, radii +-5%, load-cell gain and offset, sheath friction in one run of ten), whose loop runs late "
      "(cyclictest jitter on every tick, a "
      "stall in three runs of ten) and which meets a fault scenario at a random time in four runs of ten, with "
      "steps and ramps of the reference; a summary, one CSV row per run, a plot");
  cmd->add_option("--runs", a->s.runs, "Number of runs")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--seed", a->s.seed, "Campaign seed: run i's own seed follows from it and i alone")
      ->capture_default_str();
  cmd->add_option("--jobs", a->s.jobs, "Threads (0: every core)")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--finger", a->finger, "r2-index (the default, built in) or a finger file")->capture_default_str();
  cmd->add_option("--duration", a->s.duration, "Length of each run [s] (at least 1)")->capture_default_str();
  cmd->add_option("--shard", a->shard,
                  "Run slice K of M (runs i with i % M == K - 1), for a scheduler to spread a campaign over machines; "
                  "'campaign merge' joins the slices' folders");
  cmd->add_option("--watchdog", a->s.watchdog, "The drive's watchdog [s] (0: off); see tendon-sim faults --help")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--latency", a->latency, "Wake-up latency histogram (cyclictest --histfile); default: the built-in");
  cmd->add_option("--replay", a->replay,
                  "Rerun the one run of this seed (a run's own seed, as the worst runs list them) and write its "
                  "trace, OUT/replay-SEED.csv")
      ->each([a](const std::string&) { a->replaying = true; });
  cmd->add_option("--out", a->out, "Folder for runs.csv (runs-K-of-M.csv for a slice), summary.json, campaign.png")
      ->capture_default_str();
  cmd->add_flag("--json", a->json, "Print the summary (or the replayed run) as JSON");
  cmd->add_flag("--no-plots", a->no_plots, "Skip the PNG plot");
  auto* merge = cmd->add_subcommand("merge", "Join the slices of a campaign (folders of runs*.csv) into one summary");
  merge->add_option("dirs", a->dirs, "Folders written by 'campaign --shard K/M --out DIR'")->required();
  merge->add_option("--out", a->out, "Folder for the merged runs.csv, summary.json and campaign.png")
      ->capture_default_str();
  merge->add_flag("--json", a->json, "Print the summary as JSON");
  merge->add_flag("--no-plots", a->no_plots, "Skip the PNG plot");

  merge->callback([a, &exit_code] {
    // Each folder holds slices (runs-K-of-M.csv with summary-K-of-M.json),
    // or a whole campaign (runs.csv with summary.json). They must be slices
    // of one campaign, and together hold every run of it.
    std::vector<CampaignRow> rows;
    std::set<std::int64_t> seen;
    nlohmann::json settings;
    std::string first;
    auto same_campaign = [&](const nlohmann::json& st, const std::string& from) {
      nlohmann::json key = st;
      key.erase("shard");
      if (settings.is_null()) {
        settings = key;
        first = from;
      } else if (key != settings) {
        throw UsageError(from + ": a slice of another campaign than " + first + " (settings differ: " + key.dump() +
                         " against " + settings.dump() + ")");
      }
    };
    for (const std::string& dir : a->dirs) {
      if (!std::filesystem::is_directory(dir)) throw UsageError(dir + ": not a folder");
      std::vector<std::filesystem::path> slices;
      for (const auto& e : std::filesystem::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name.rfind("runs-", 0) == 0 && name.find("-of-") != std::string::npos && e.path().extension() == ".csv")
          slices.push_back(e.path());
      }
      if (slices.empty() && std::filesystem::exists(std::filesystem::path(dir) / "runs.csv"))
        slices.push_back(std::filesystem::path(dir) / "runs.csv");
      if (slices.empty()) throw UsageError(dir + ": no runs-K-of-M.csv (nor runs.csv) in it");
      std::sort(slices.begin(), slices.end());
      for (const auto& csv : slices) {
        std::string summary = csv.filename().string();
        summary.replace(0, 4, "summary");
        summary.replace(summary.size() - 4, 4, ".json");
        const auto json_path = csv.parent_path() / summary;
        std::ifstream js(json_path);
        if (!js) throw UsageError(json_path.string() + ": missing (each slice's settings are needed to check them)");
        nlohmann::json sj;
        try {
          js >> sj;
        } catch (const std::exception&) {
          throw UsageError(json_path.string() + ": not JSON");
        }
        if (!sj.contains("settings")) throw UsageError(json_path.string() + ": no settings");
        same_campaign(sj["settings"], json_path.string());
        for (CampaignRow& r : read_campaign_csv(csv.string())) {
          if (!seen.insert(r.run).second)
            throw UsageError(csv.string() + ": run " + std::to_string(r.run) +
                             " appears twice among the slices (the same slice merged twice?)");
          rows.push_back(r);
        }
      }
    }
    const auto runs = settings.value("runs", std::int64_t{0});
    if (static_cast<std::int64_t>(rows.size()) != runs)
      throw UsageError("merge: " + std::to_string(rows.size()) + " of the campaign's " + std::to_string(runs) +
                       " runs are here; a slice is missing");
    std::sort(rows.begin(), rows.end(), [](const CampaignRow& x, const CampaignRow& y) { return x.run < y.run; });
    const std::string options = replay_options(settings);
    const CampaignSummary sum = summarize(rows);
    std::filesystem::create_directories(a->out);
    write_campaign_csv(rows, a->out + "/runs.csv");
    nlohmann::json j = summary_json(sum, options);
    settings["shard"] = 1;
    settings["merged_from"] = settings.value("shards", 1);
    settings["shards"] = 1;
    j["settings"] = settings;
    std::ofstream(a->out + "/summary.json") << j.dump(2) << "\n";
    if (a->json) {
      std::cout << j.dump(2) << "\n";
    } else {
      print_summary(sum, options, std::cout);
    }
    std::cerr << "tendon-sim: wrote " << a->out << "/runs.csv, summary.json\n";
    if (!a->no_plots)
      plot_campaign(a->out + "/runs.csv", a->out, settings.value("f_min", 0.0),
                    settings.value("finger", std::string("campaign")) + ": " + std::to_string(runs) +
                        " runs, merged from " + std::to_string(settings.value("merged_from", 1)) + " slices");
    exit_code = 0;
  });

  cmd->callback([a, cmd, &exit_code] {
    if (cmd->got_subcommand("merge")) return;
    if (!a->shard.empty()) parse_shard(a->shard, a->s);
    a->s.finger = finger_of(a->finger);
    if (!a->latency.empty()) a->s.latency = load_latency_histogram(a->latency);
    const FaultSettings fs = fault_settings(a->s.finger);
    std::filesystem::create_directories(a->out);
    const nlohmann::json settings = {
        {"finger", a->s.finger.name},
        {"finger_arg", a->finger},
        {"runs", a->s.runs},
        {"seed", a->s.seed},
        {"duration", a->s.duration},
        {"shard", a->s.shard},
        {"shards", a->s.shards},
        {"watchdog", a->s.watchdog},
        {"f_min", fs.f_min},
        {"f_max", fs.f_max},
        {"latency", a->s.latency.total() > 0 ? a->s.latency.source : builtin_latency().source},
        {"latency_arg", a->latency}};
    const std::string options = replay_options(settings);
    if (a->replaying) {
      std::vector<CampaignSample> trace;
      const CampaignRow r = run_campaign_seed(a->s, -1, a->replay, &trace);
      const std::string path = a->out + "/replay-" + std::to_string(a->replay) + ".csv";
      CsvWriter csv(path, 9);
      const int n = a->s.finger.n();
      csv.row("t", indexed("q", n), indexed("qref", n), indexed("f", n + 1));
      for (const CampaignSample& x : trace) csv.row(x.t, x.q, x.q_ref, x.f);
      if (a->json) {
        std::cout << row_json(r, options).dump(2) << "\n";
      } else {
        std::printf("seed %" PRIu64
                    ": %d moves (largest %.1f deg), fault %s at %.3f s, stall %.0f ms at %.3f s\n"
                    "  model error: stiffness %.1f%%, G(0) %.1f%%, radii %.1f%%, load-cell gain %.1f%%, offset %.2f N, "
                    "sheath friction mu theta %.2f\n"
                    "  lowest tension %.2f N, slack %.0f ms%s%s, rms tracking %.2f deg, final error %.2f deg, %s\n",
                    r.seed, r.moves, r.largest_move_deg, r.fault.c_str(), r.fault_at, r.stall_ms, r.stall_at,
                    100 * r.stiffness_error, 100 * r.dc_gain_error, 100 * r.radius_error, 100 * r.load_cell_gain_error,
                    r.load_cell_offset, r.sheath_friction, r.lowest_tension, r.slack_ms,
                    r.slack_class.empty() ? "" : ", ", r.slack_class.c_str(), r.tracking_rms_deg, r.final_error_deg,
                    r.recovered ? "recovered" : "NOT recovered");
      }
      std::cerr << "tendon-sim: wrote " << path << "\n";
      exit_code = 0;
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    Progress progress;
    const std::vector<CampaignRow> rows = run_campaign(a->s, std::ref(progress));
    CampaignSummary sum = summarize(rows);
    sum.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool sliced = a->s.shards > 1;
    const std::string tag = sliced ? "-" + std::to_string(a->s.shard) + "-of-" + std::to_string(a->s.shards) : "";
    const std::string csv = a->out + "/runs" + tag + ".csv";
    write_campaign_csv(rows, csv);
    nlohmann::json j = summary_json(sum, options);
    j["settings"] = settings;
    std::ofstream(a->out + "/summary" + tag + ".json") << j.dump(2) << "\n";
    if (a->json) {
      std::cout << j.dump(2) << "\n";
    } else {
      print_summary(sum, options, std::cout);
    }
    std::cerr << "tendon-sim: wrote " << csv << ", summary" << tag << ".json\n";
    if (!a->no_plots && !sliced) {
      char title[160];
      std::snprintf(title, sizeof title, "%s: %lld runs of %g s, seed %llu", a->s.finger.name.c_str(),
                    static_cast<long long>(a->s.runs), a->s.duration, static_cast<unsigned long long>(a->s.seed));
      plot_campaign(csv, a->out, fs.f_min, title);
    }
    exit_code = 0;
  });
}

}  // namespace tendon_cli
