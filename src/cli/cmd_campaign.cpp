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

#include <nlohmann/json.hpp>

#include "tendon/experiments/campaign.hpp"
#include "tendon/experiments/campaign_record.hpp"
#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/csv.hpp"
#include "tendon/experiments/faults.hpp"
#include "plot.hpp"

namespace tendon_cli {

namespace {

void print_summary(const CampaignSummary& s, const std::string& options, std::ostream& os) {
  char b[1536];
  std::snprintf(b, sizeof b,
                "%" PRId64 " runs: %" PRId64 " with a non-finite command, %" PRId64
                " with a request outside [f_min, f_max]\n"
                "slack in %" PRId64 " runs (%" PRId64 " unavoidable, %" PRId64 " controller shortfalls, %" PRId64
                " unclassified); slack p50 %.0f ms, p99 %.0f ms, max %.0f ms\n"
                "lowest true tension %.2f N; %" PRId64
                " runs below f_min = %.2f N without slackening, down to %.2f N\n"
                "final error p50 %.2f deg, p99 %.2f deg, max %.2f deg; rms tracking error (the designed response to "
                "each move included) p50 %.2f deg, p99 %.2f deg, max %.2f deg\n"
                "from the designed response (35) (what model error, faults and timing leave): at the end p50 %.3f "
                "deg, p99 %.2f deg, max %.2f deg; rms p50 %.3f deg, p99 %.2f deg, max %.2f deg\n"
                "recovered %.1f%% of the runs, %.1f%% of those without unavoidable slack: %" PRId64 " of %" PRId64
                " without sheath friction, %" PRId64 " of %" PRId64
                " with it (every joint within max(1 deg, 2%% of the largest move) of the reference over the last "
                "0.5 s)",
                s.runs, s.nonfinite_commands, s.requests_outside_limits, s.slack_runs, s.unavoidable, s.shortfall,
                s.unclassified, s.slack_ms_p50, s.slack_ms_p99, s.slack_ms_max, s.lowest_tension, s.dipped_runs,
                s.f_min, s.dipped_runs > 0 ? s.dipped_lowest : s.f_min, s.final_error_p50, s.final_error_p99,
                s.final_error_max, s.tracking_rms_p50, s.tracking_rms_p99, s.tracking_rms_max, s.final_deviation_p50,
                s.final_deviation_p99, s.final_deviation_max, s.deviation_rms_p50, s.deviation_rms_p99,
                s.deviation_rms_max, 100.0 * s.recovered_fraction, 100.0 * s.recovered_fraction_avoidable,
                s.frictionless_recovered, s.frictionless_runs, s.friction_recovered, s.friction_runs);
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
  add_finger_option(*cmd, a->finger);
  cmd->add_option("--duration", a->s.duration, "Length of each run [s] (at least 1)")->capture_default_str();
  cmd->add_option(
         "--settle", a->s.settle,
         "The last part of each run [s] (0.5 to --duration - 0.2): the reference stays still in it and a fault or a "
         "stall begins at the latest 0.5 s into it; the time the integrator has to take out what model "
         "error and faults leave before recovery is judged over the run's last 0.5 s")
      ->capture_default_str();
  cmd->add_option("--shard", a->shard,
                  "Run slice K of M (runs i with i % M == K - 1), for a scheduler to spread a campaign over machines; "
                  "'campaign merge' joins the slices' folders");
  cmd->add_option("--watchdog", a->s.watchdog, "The drive's watchdog [s] (0: off); see tendon-sim faults --help")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag_callback(
      "--hold-position", [a] { a->s.hold_tension = false; },
      "The watchdog holds position only, as a brake (see tendon-sim faults --help)");
  cmd->add_flag("--integrator,!--no-integrator", a->s.integrator,
                "The stiffness law's designed integrator (see step --help): on by default, so that model error "
                "leaves no offset; --no-integrator runs the law (22) as written")
      ->capture_default_str();
  cmd->add_flag("--sheath-compensation,!--no-sheath-compensation", a->s.sheath_compensation,
                "The controller reads each tension as the finger's side of its sheath (tendon::SheathSettings, "
                "docs/api.md), with each tendon's mu theta known to --sheath-error: on by default; "
                "--no-sheath-compensation reads the load cells as they are");
  cmd->add_option("--sheath-error", a->s.sheath_error,
                  "How well the controller knows each tendon's mu theta: its value is the drawn one times a "
                  "factor uniform within 1 +- this (0 to below 1)")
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
    CampaignMerge m = merge_campaign(a->dirs);
    const std::string options = replay_options(m.record);
    const CampaignSummary sum = summarize(m.rows, 10, m.record.f_min);
    std::filesystem::create_directories(a->out);
    write_campaign_csv(m.rows, a->out + "/runs.csv");
    nlohmann::json j = campaign_summary_json(sum, options);
    j["settings"] = m.record;
    std::ofstream(a->out + "/summary.json") << j.dump(2) << "\n";
    if (a->json) {
      std::cout << j.dump(2) << "\n";
    } else {
      print_summary(sum, options, std::cout);
    }
    std::cerr << "tendon-sim: wrote " << a->out << "/runs.csv, summary.json\n";
    if (!a->no_plots)
      plot_campaign(a->out + "/runs.csv", a->out, m.record.f_min,
                    m.record.finger + ": " + std::to_string(m.record.runs) + " runs, merged from " +
                        std::to_string(m.record.merged_from) + " slices, stiffness integrator " +
                        (m.record.integrator ? "on" : "off"));
    exit_code = 0;
  });

  cmd->callback([a, cmd, &exit_code] {
    if (cmd->got_subcommand("merge")) return;
    if (!a->shard.empty()) parse_shard(a->shard, a->s);
    a->s.finger = finger_of(a->finger);
    if (!a->latency.empty()) a->s.latency = load_latency_histogram(a->latency);
    std::filesystem::create_directories(a->out);
    const CampaignRecord record = campaign_record(a->s, a->finger, a->latency);
    const std::string options = replay_options(record);
    if (a->replaying) {
      std::vector<CampaignSample> trace;
      const CampaignRow r = run_campaign_seed(a->s, -1, a->replay, &trace);
      const std::string path = a->out + "/replay-" + std::to_string(a->replay) + ".csv";
      CsvWriter csv(path, 9);
      const int n = a->s.finger.n();
      csv.row("t", indexed("q", n), indexed("qref", n), indexed("f", n + 1));
      for (const CampaignSample& x : trace) csv.row(x.t, x.q, x.q_ref, x.f);
      if (a->json) {
        std::cout << campaign_row_json(r, options).dump(2) << "\n";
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
    ProgressLine line("campaign", "runs", 0.0);
    const std::vector<CampaignRow> rows = run_campaign(a->s, [&](std::int64_t done, std::int64_t total) {
      line(static_cast<double>(done), static_cast<double>(total));
    });
    CampaignSummary sum = summarize(rows, 10, record.f_min);
    sum.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool sliced = a->s.shards > 1;
    const std::string tag = sliced ? "-" + std::to_string(a->s.shard) + "-of-" + std::to_string(a->s.shards) : "";
    const std::string csv = a->out + "/runs" + tag + ".csv";
    write_campaign_csv(rows, csv);
    nlohmann::json j = campaign_summary_json(sum, options);
    j["settings"] = record;
    std::ofstream(a->out + "/summary" + tag + ".json") << j.dump(2) << "\n";
    if (a->json) {
      std::cout << j.dump(2) << "\n";
    } else {
      print_summary(sum, options, std::cout);
    }
    std::cerr << "tendon-sim: wrote " << csv << ", summary" << tag << ".json\n";
    if (!a->no_plots && !sliced) {
      char sheath[64] = "off";
      if (a->s.sheath_compensation)
        std::snprintf(sheath, sizeof sheath, "on (mu theta +-%g%%)", 100 * a->s.sheath_error);
      char title[256];
      std::snprintf(title, sizeof title,
                    "%s: %lld runs of %g s (the last %g settling), seed %llu, stiffness integrator %s, sheath "
                    "correction %s",
                    a->s.finger.name.c_str(), static_cast<long long>(a->s.runs), a->s.duration, a->s.settle,
                    static_cast<unsigned long long>(a->s.seed), a->s.integrator ? "on" : "off", sheath);
      plot_campaign(csv, a->out, record.f_min, title);
    }
    exit_code = 0;
  });
}

}  // namespace tendon_cli
