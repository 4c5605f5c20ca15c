#include "tendon/experiments/campaign.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "tendon/experiments/common.hpp"
#include "experiment_joints.hpp"

namespace tendon::experiments {

std::uint64_t campaign_run_seed(std::uint64_t seed, std::int64_t run) {
  // Two rounds of SplitMix64 over the pair: neighbouring runs and
  // neighbouring campaign seeds give unrelated run seeds.
  const double u = uniform_of(seed, static_cast<std::uint64_t>(run));
  std::uint64_t z = static_cast<std::uint64_t>(u * 9007199254740992.0) ^ (seed << 1);
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

namespace {
void check(const CampaignSettings& s) {
  if (s.runs < 1) throw Error("campaign: --runs must be at least 1");
  if (s.shards < 1 || s.shard < 1 || s.shard > s.shards) throw Error("campaign: --shard K/M needs 1 <= K <= M");
  if (!(s.duration >= 1.0)) throw Error("campaign: --duration must be at least 1 s");
  if (!(s.settle >= 0.5))
    throw Error("campaign: --settle must be at least 0.5 s (recovery is judged over the last 0.5 s)");
  if (!(s.sheath_error >= 0.0 && s.sheath_error < 1.0))
    throw Error("campaign: --sheath-error must be at least 0 and below 1 (a fraction of each tendon's mu theta)");
  if (!(s.settle <= s.duration - 0.2)) {
    char b[200];
    std::snprintf(b, sizeof b,
                  "campaign: --settle %g leaves the moves no time in runs of --duration %g s: give --settle %g "
                  "or less (the moves end by duration - settle)",
                  s.settle, s.duration, s.duration - 0.2);
    throw Error(b);
  }
}
}  // namespace

CampaignRow run_campaign_seed(const CampaignSettings& s, std::int64_t run, std::uint64_t seed,
                              std::vector<CampaignSample>* trace) {
  check(s);
  return with_joints(s.finger.n(), [&](auto k) -> CampaignRow {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_campaign_seed_n<kN>(s, run, seed, trace);
    } else {
      throw Error("campaign: this build compiles the experiments for " + std::string(kExperimentJointList) +
                  " joints only");
    }
  });
}

template <int N>
std::vector<CampaignRow> run_campaign_n(const CampaignSettings& s,
                                        const std::function<void(std::int64_t, std::int64_t)>& progress);

std::vector<CampaignRow> run_campaign(const CampaignSettings& s,
                                      const std::function<void(std::int64_t, std::int64_t)>& progress) {
  check(s);
  return with_joints(s.finger.n(), [&](auto k) -> std::vector<CampaignRow> {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_campaign_n<kN>(s, progress);
    } else {
      throw Error("campaign: this build compiles the experiments for " + std::string(kExperimentJointList) +
                  " joints only");
    }
  });
}

namespace {
double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}
}  // namespace

CampaignSummary summarize(const std::vector<CampaignRow>& input, std::size_t worst, double f_min) {
  std::vector<CampaignRow> rows = input;
  std::sort(rows.begin(), rows.end(), [](const CampaignRow& a, const CampaignRow& b) { return a.run < b.run; });
  CampaignSummary s;
  s.runs = static_cast<std::int64_t>(rows.size());
  s.lowest_tension = rows.empty() ? 0.0 : 1e300;
  std::vector<double> slack, tracking, final_error, deviation, final_deviation;
  s.f_min = std::max(0.0, f_min);
  s.dipped_lowest = f_min;
  std::int64_t recovered = 0, recovered_avoidable = 0;
  for (const CampaignRow& r : rows) {
    if (r.nonfinite_commands > 0) ++s.nonfinite_commands;
    if (r.requests_outside > 0) ++s.requests_outside_limits;
    if (r.slack_ms > 0) {
      ++s.slack_runs;
      slack.push_back(r.slack_ms);
      if (r.slack_class == "unavoidable")
        ++s.unavoidable;
      else if (r.slack_class == "shortfall")
        ++s.shortfall;
      else
        ++s.unclassified;
    }
    s.lowest_tension = std::min(s.lowest_tension, r.lowest_tension);
    tracking.push_back(r.tracking_rms_deg);
    final_error.push_back(r.final_error_deg);
    deviation.push_back(r.deviation_rms_deg);
    final_deviation.push_back(r.final_deviation_deg);
    if (f_min > 0 && r.slack_ms <= 0 && r.lowest_tension < f_min) {
      ++s.dipped_runs;
      s.dipped_lowest = std::min(s.dipped_lowest, r.lowest_tension);
    }
    if (r.recovered) ++recovered;
    if (r.recovered && r.slack_class != "unavoidable") ++recovered_avoidable;
    if (r.slack_class != "unavoidable") {
      const bool friction = r.sheath_friction > 0;
      ++(friction ? s.friction_runs : s.frictionless_runs);
      if (r.recovered) ++(friction ? s.friction_recovered : s.frictionless_recovered);
    }
    s.wall_s += r.wall_ms * 1e-3;
  }
  s.slack_ms_p50 = quantile(slack, 0.5);
  s.slack_ms_p99 = quantile(slack, 0.99);
  s.slack_ms_max = slack.empty() ? 0.0 : *std::max_element(slack.begin(), slack.end());
  s.tracking_rms_p50 = quantile(tracking, 0.5);
  s.tracking_rms_p99 = quantile(tracking, 0.99);
  s.tracking_rms_max = tracking.empty() ? 0.0 : *std::max_element(tracking.begin(), tracking.end());
  s.final_error_p50 = quantile(final_error, 0.5);
  s.final_error_p99 = quantile(final_error, 0.99);
  s.final_error_max = final_error.empty() ? 0.0 : *std::max_element(final_error.begin(), final_error.end());
  s.deviation_rms_p50 = quantile(deviation, 0.5);
  s.deviation_rms_p99 = quantile(deviation, 0.99);
  s.deviation_rms_max = deviation.empty() ? 0.0 : *std::max_element(deviation.begin(), deviation.end());
  s.final_deviation_p50 = quantile(final_deviation, 0.5);
  s.final_deviation_p99 = quantile(final_deviation, 0.99);
  s.final_deviation_max =
      final_deviation.empty() ? 0.0 : *std::max_element(final_deviation.begin(), final_deviation.end());
  s.recovered_fraction = rows.empty() ? 0.0 : static_cast<double>(recovered) / static_cast<double>(rows.size());
  const std::int64_t avoidable = s.runs - s.unavoidable;
  s.recovered_fraction_avoidable =
      avoidable > 0 ? static_cast<double>(recovered_avoidable) / static_cast<double>(avoidable) : 0.0;
  // The worst: the controller's shortfalls first, then unrecovered runs,
  // then the longest slack, then the lowest tension; ties by run index.
  std::vector<CampaignRow> order = rows;
  auto rank = [](const CampaignRow& r) {
    return r.slack_class == "shortfall" ? 0 : !r.recovered ? 1 : r.slack_ms > 0 ? 2 : 3;
  };
  std::stable_sort(order.begin(), order.end(), [&](const CampaignRow& a, const CampaignRow& b) {
    if (rank(a) != rank(b)) return rank(a) < rank(b);
    if (a.slack_ms != b.slack_ms) return a.slack_ms > b.slack_ms;
    return a.lowest_tension < b.lowest_tension;
  });
  order.resize(std::min(order.size(), worst));
  s.worst = order;
  return s;
}

namespace {
const char* const kHeader =
    "run,seed,moves,largest_move_deg,stiffness_error,dc_gain_error,radius_error,load_cell_gain_error,"
    "load_cell_offset,sheath_friction,stall_ms,stall_at,fault,fault_at,nonfinite_commands,requests_outside,lowest_"
    "tension,"
    "highest_tension,slack_ms,slack_at,slack_tendon,slack_class,tracking_rms_deg,final_error_deg,deviation_rms_deg,"
    "final_deviation_deg,recovered,"
    "watchdog_trips,max_interval_ms,wall_ms";
}  // namespace

void write_campaign_csv(const std::vector<CampaignRow>& rows, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw Error(path + ": cannot write the CSV file");
  f << kHeader << "\n";
  char b[1024];
  for (const CampaignRow& r : rows) {
    std::snprintf(b, sizeof b,
                  "%" PRId64 ",%" PRIu64 ",%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%s,%.17g,%" PRId64
                  ",%" PRId64 ",%.17g,%.17g,%.17g,%.17g,%d,%s,%.17g,%.17g,%.17g,%.17g,%d,%" PRId64 ",%.17g,%.17g\n",
                  r.run, r.seed, r.moves, r.largest_move_deg, r.stiffness_error, r.dc_gain_error, r.radius_error,
                  r.load_cell_gain_error, r.load_cell_offset, r.sheath_friction, r.stall_ms, r.stall_at,
                  r.fault.c_str(), r.fault_at, r.nonfinite_commands, r.requests_outside, r.lowest_tension,
                  r.highest_tension, r.slack_ms, r.slack_at, r.slack_tendon, r.slack_class.c_str(), r.tracking_rms_deg,
                  r.final_error_deg, r.deviation_rms_deg, r.final_deviation_deg, r.recovered ? 1 : 0, r.watchdog_trips,
                  r.max_interval_ms, r.wall_ms);
    f << b;
  }
  if (!f) throw Error(path + ": cannot write the CSV file");
}

std::vector<CampaignRow> read_campaign_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw Error(path + ": cannot open the campaign CSV");
  std::string line;
  if (!std::getline(f, line) || line != kHeader)
    throw Error(path + ":1: not a campaign CSV (its header is not tendon-sim campaign's)");
  std::vector<CampaignRow> rows;
  int number = 1;
  while (std::getline(f, line)) {
    ++number;
    if (line.empty()) continue;
    std::vector<std::string> v;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(cell);
    if (!line.empty() && line.back() == ',') v.emplace_back();
    if (v.size() != 30) throw Error(path + ":" + std::to_string(number) + ": expected 30 fields");
    try {
      CampaignRow r;
      std::size_t i = 0;
      auto d = [&] { return std::stod(v[i++]); };
      auto ll = [&] { return static_cast<std::int64_t>(std::stoll(v[i++])); };
      r.run = ll();
      r.seed = std::stoull(v[i++]);
      r.moves = static_cast<int>(ll());
      r.largest_move_deg = d();
      r.stiffness_error = d();
      r.dc_gain_error = d();
      r.radius_error = d();
      r.load_cell_gain_error = d();
      r.load_cell_offset = d();
      r.sheath_friction = d();
      r.stall_ms = d();
      r.stall_at = d();
      r.fault = v[i++];
      r.fault_at = d();
      r.nonfinite_commands = ll();
      r.requests_outside = ll();
      r.lowest_tension = d();
      r.highest_tension = d();
      r.slack_ms = d();
      r.slack_at = d();
      r.slack_tendon = static_cast<int>(ll());
      r.slack_class = v[i++];
      r.tracking_rms_deg = d();
      r.final_error_deg = d();
      r.deviation_rms_deg = d();
      r.final_deviation_deg = d();
      r.recovered = ll() != 0;
      r.watchdog_trips = ll();
      r.max_interval_ms = d();
      r.wall_ms = d();
      rows.push_back(r);
    } catch (const std::exception&) {
      throw Error(path + ":" + std::to_string(number) + ": a field is not a number");
    }
  }
  return rows;
}

}  // namespace tendon::experiments
