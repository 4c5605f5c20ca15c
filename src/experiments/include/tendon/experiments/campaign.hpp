#pragma once
// Monte-Carlo campaigns (host only): thousands of runs of the joint-space
// law on a simulated finger whose model is wrong, whose loop runs late and
// which meets the fault scenarios at random times. Each run's draws follow
// from its own seed alone, a pure function of the campaign's seed and the
// run's index, so that any run replays alone (--replay SEED), any slice of
// a campaign runs on any machine (--shard K/M) and slices merge into the
// summary of the whole.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/latency.hpp"

namespace tendon::experiments {

/// What a campaign runs, beside its finger and its latency: the numbers
/// that, with them, fix every run's draws and results.
struct CampaignPlan {
  std::int64_t runs = 1000;
  std::uint64_t seed = 1;
  double duration = 8.0;  // [s] per run
  // [s] each run's last `settle` seconds: no move of the reference in them,
  // and a fault or a stall begins at the latest 0.5 s into them. They are
  // the time the designed integrator has to take out what model error and
  // a fault leave before recovery is judged over the last 0.5 s: its
  // slower roots are at most p_j / 2 (1.33 rad/s on R2, 0.51 on the yaw),
  // so 2 s leave about a quarter of an offset and 6 s under 5%. The
  // defaults (8 s, 6 s) draw the same moves, faults and stalls as the
  // 4 s runs with 2 s of settling did, and go on 4 s longer.
  double settle = 6.0;
  int shard = 1;  // this is slice `shard` of `shards` (1-based): runs i with i % shards == shard - 1
  int shards = 1;
  double watchdog = 0.05;    // the drive's watchdog [s] (tendon::sim::LateTicks); 0: off
  bool hold_tension = true;  // the watchdog's hold keeps the tendons taut (FaultSettings::hold_tension)
  bool integrator = true;    // the stiffness law's designed integrator (with_integrator()); false: (22) as written
  // The controller corrects its tension readings for each tendon's sheath
  // (tendon::SheathSettings) with mu theta as identified: the drawn value
  // times a factor uniform in [1 - sheath_error, 1 + sheath_error] per
  // tendon (0 where the run draws no friction). The factors come from a
  // stream of their own, so the run's other draws do not depend on these
  // two settings. false: the readings as they are, the law as written.
  bool sheath_compensation = true;
  double sheath_error = 0.25;
};

struct CampaignSettings : CampaignPlan {
  FingerSpec finger = builtin_finger();
  int jobs = 0;              // threads; 0: every core
  LatencyHistogram latency;  // the jitter's wake-up latency; empty: builtin_latency()
};

/// What one run drew and what it measured: one CSV row.
struct CampaignRow {
  std::int64_t run = 0;    // index in the campaign
  std::uint64_t seed = 0;  // the run's own seed (--replay)
  // Draws.
  int moves = 0;                    // reference moves (steps and ramps)
  double largest_move_deg = 0;      // the largest joint travel of the reference [deg]
  double stiffness_error = 0;       // largest |k_t / nominal - 1| over the tendons
  double dc_gain_error = 0;         // largest |G(0) / nominal - 1| over the actuators
  double radius_error = 0;          // largest |r / nominal - 1| over the radii
  double load_cell_gain_error = 0;  // largest |gain - 1| over the load cells
  double load_cell_offset = 0;      // largest |offset| over the load cells [N]
  double sheath_friction = 0;       // largest mu theta over the tendons (0: no friction)
  double stall_ms = 0;              // one stall of this length (0: none) [ms]
  double stall_at = 0;              // when the stalled tick was due [s]
  std::string fault = "none";       // the fault scenario drawn (faults.hpp)
  double fault_at = 0;              // when it was set [s]
  // Measures.
  std::int64_t nonfinite_commands = 0;  // ticks with a non-finite motor command
  std::int64_t requests_outside = 0;    // ticks with a requested tension outside [f_min, f_max]
  double lowest_tension = 0;            // least true tension [N]
  double highest_tension = 0;           // largest true tension [N]
  double slack_ms = 0;                  // time with a true tension below f_min / 2 [ms]
  double slack_at = -1;                 // first slack sample [s]; -1: none
  int slack_tendon = -1;
  std::string slack_class;      // "" (no slack), "unavoidable" or "shortfall" (the oracle, campaign.cpp)
  double tracking_rms_deg = 0;  // rms over the run of the largest joint error to the reference [deg]
  double final_error_deg = 0;   // the largest joint error at the end [deg]
  // The same against the designed response, (35) to the reference at each
  // joint's pole, instead of the reference: what model error, faults and
  // timing leave, the designed lag after a move taken out [deg].
  double deviation_rms_deg = 0;
  double final_deviation_deg = 0;
  bool recovered = false;  // every joint within its band over the last 0.5 s
  std::int64_t watchdog_trips = 0;
  double max_interval_ms = 0;  // longest gap between two ticks [ms]
  double wall_ms = 0;          // wall-clock time of the run (and its oracle) [ms]
};

/// One run by its seed: the draws, the run, the oracle if it slackened.
/// `trace`, if given, receives every 1 ms sample (t, q, q_ref, f).
struct CampaignSample {
  double t;
  Eigen::VectorXd q, q_ref, f;
};
CampaignRow run_campaign_seed(const CampaignSettings& s, std::int64_t run, std::uint64_t seed,
                              std::vector<CampaignSample>* trace = nullptr);

/// The seed of run i of a campaign seeded `seed`.
std::uint64_t campaign_run_seed(std::uint64_t seed, std::int64_t run);

/// Runs this shard's runs on s.jobs threads; progress(done, total) is
/// called from the calling thread about ten times a second.
std::vector<CampaignRow> run_campaign(const CampaignSettings& s,
                                      const std::function<void(std::int64_t, std::int64_t)>& progress = {});

struct CampaignSummary {
  std::int64_t runs = 0;
  std::int64_t nonfinite_commands = 0;       // runs with any
  std::int64_t requests_outside_limits = 0;  // runs with any
  std::int64_t slack_runs = 0;
  std::int64_t unavoidable = 0, shortfall = 0, unclassified = 0;  // of the slack runs
  double slack_ms_p50 = 0, slack_ms_p99 = 0, slack_ms_max = 0;    // over the slack runs
  double lowest_tension = 0;
  double tracking_rms_p50 = 0, tracking_rms_p99 = 0, tracking_rms_max = 0;  // the designed response included [deg]
  double final_error_p50 = 0, final_error_p99 = 0, final_error_max = 0;     // the largest joint error at the end [deg]
  double deviation_rms_p50 = 0, deviation_rms_p99 = 0, deviation_rms_max = 0;        // from the designed response [deg]
  double final_deviation_p50 = 0, final_deviation_p99 = 0, final_deviation_max = 0;  // the same at the end [deg]
  /// Runs whose true tension went below f_min without slackening (f_min / 2),
  /// and the lowest tension among them [N]; with summarize()'s f_min only.
  std::int64_t dipped_runs = 0;
  double dipped_lowest = 0;
  double f_min = 0;  // [N]
  /// Runs that ended with every joint within max(1 deg, 2% of the run's
  /// largest move) of the reference over their last 0.5 s: after a fault
  /// this is recovery, but it also fails on the steady offset model error
  /// leaves under the stiffness law (tau_err / K).
  double recovered_fraction = 0;
  /// The same among the runs without an unavoidable slack (what nothing the
  /// controller does could have kept taut: the heavy impacts).
  double recovered_fraction_avoidable = 0;
  /// Of those, the runs with sheath friction (which the controller does not
  /// model) and the runs without it, and how many of each recovered.
  std::int64_t friction_runs = 0, friction_recovered = 0;
  std::int64_t frictionless_runs = 0, frictionless_recovered = 0;
  double wall_s = 0;               // the sum of the runs' wall-clock times
  double elapsed_s = -1;           // the campaign's own wall-clock time (-1: merged)
  std::vector<CampaignRow> worst;  // the worst runs: shortfalls, unrecovered, slack, then by slack and lowest tension
};
/// `f_min` > 0: also count the runs that dipped below it without slackening.
CampaignSummary summarize(const std::vector<CampaignRow>& rows, std::size_t worst = 10, double f_min = -1);

void write_campaign_csv(const std::vector<CampaignRow>& rows, const std::string& path);
/// Reads rows written by write_campaign_csv (Error naming the file
/// and the line otherwise).
std::vector<CampaignRow> read_campaign_csv(const std::string& path);

template <int N>
CampaignRow run_campaign_seed_n(const CampaignSettings& s, std::int64_t run, std::uint64_t seed,
                                std::vector<CampaignSample>* trace);

}  // namespace tendon::experiments
