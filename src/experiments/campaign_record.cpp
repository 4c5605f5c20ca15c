#include "tendon/experiments/campaign_record.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "tendon/experiments/error.hpp"

namespace tendon::experiments {

CampaignRecord campaign_record(const CampaignSettings& s, const std::string& finger_arg,
                               const std::string& latency_arg) {
  CampaignRecord r;
  static_cast<CampaignPlan&>(r) = s;
  r.finger = s.finger.name;
  r.finger_arg = finger_arg;
  r.f_min = s.finger.f_min;
  r.f_max = s.finger.f_max;
  r.latency = s.latency.total() > 0 ? s.latency.source : builtin_latency().source;
  r.latency_arg = latency_arg;
  return r;
}

std::string replay_options(const CampaignRecord& r) {
  const CampaignRecord defaults;
  std::string o;
  if (r.finger_arg != defaults.finger_arg) o += " --finger " + r.finger_arg;
  char b[64];
  if (r.duration != defaults.duration) {
    std::snprintf(b, sizeof b, " --duration %g", r.duration);
    o += b;
  }
  if (r.settle != defaults.settle) {
    std::snprintf(b, sizeof b, " --settle %g", r.settle);
    o += b;
  }
  if (r.watchdog != defaults.watchdog) {
    std::snprintf(b, sizeof b, " --watchdog %g", r.watchdog);
    o += b;
  }
  if (r.hold_tension != defaults.hold_tension) o += " --hold-position";
  if (r.integrator != defaults.integrator) o += r.integrator ? " --integrator" : " --no-integrator";
  if (r.sheath_compensation != defaults.sheath_compensation)
    o += r.sheath_compensation ? " --sheath-compensation" : " --no-sheath-compensation";
  if (r.sheath_error != defaults.sheath_error) {
    std::snprintf(b, sizeof b, " --sheath-error %g", r.sheath_error);
    o += b;
  }
  if (!r.latency_arg.empty()) o += " --latency " + r.latency_arg;
  return o;
}

nlohmann::json campaign_row_json(const CampaignRow& r, const std::string& options) {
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
          {"deviation_rms_deg", r.deviation_rms_deg},
          {"final_deviation_deg", r.final_deviation_deg},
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

nlohmann::json campaign_summary_json(const CampaignSummary& s, const std::string& options) {
  nlohmann::json j = {
      {"runs", s.runs},
      {"nonfinite_commands", s.nonfinite_commands},
      {"requests_outside_limits", s.requests_outside_limits},
      {"slack_runs", s.slack_runs},
      {"slack_classes", {{"unavoidable", s.unavoidable}, {"shortfall", s.shortfall}, {"unclassified", s.unclassified}}},
      {"slack_ms", {{"p50", s.slack_ms_p50}, {"p99", s.slack_ms_p99}, {"max", s.slack_ms_max}}},
      {"lowest_tension_N", s.lowest_tension},
      {"tracking_rms_deg", {{"p50", s.tracking_rms_p50}, {"p99", s.tracking_rms_p99}, {"max", s.tracking_rms_max}}},
      {"final_error_deg", {{"p50", s.final_error_p50}, {"p99", s.final_error_p99}, {"max", s.final_error_max}}},
      {"deviation_rms_deg", {{"p50", s.deviation_rms_p50}, {"p99", s.deviation_rms_p99}, {"max", s.deviation_rms_max}}},
      {"final_deviation_deg",
       {{"p50", s.final_deviation_p50}, {"p99", s.final_deviation_p99}, {"max", s.final_deviation_max}}},
      {"deviation_means", "from the designed response (35) to the reference, each joint at its pole"},
      {"below_f_min_without_slack", {{"runs", s.dipped_runs}, {"lowest_N", s.dipped_lowest}, {"f_min", s.f_min}}},
      {"controller_shortfalls", s.shortfall},
      {"recovered_fraction", s.recovered_fraction},
      {"recovered_fraction_without_unavoidable_slack", s.recovered_fraction_avoidable},
      {"recovered_without_unavoidable_slack",
       {{"sheath_friction", {{"runs", s.friction_runs}, {"recovered", s.friction_recovered}}},
        {"no_sheath_friction", {{"runs", s.frictionless_runs}, {"recovered", s.frictionless_recovered}}}}},
      {"recovered_means",
       "every joint within max(1 deg, 2% of the run's largest move) of the reference over the "
       "last 0.5 s (fails on a steady offset too)"},
      {"wall_s", s.elapsed_s >= 0 ? s.elapsed_s : s.wall_s},
      {"cpu_s_of_runs", s.wall_s}};
  j["worst"] = nlohmann::json::array();
  for (const CampaignRow& r : s.worst) j["worst"].push_back(campaign_row_json(r, options));
  return j;
}

namespace {

// The record of a slice's summary file, read with the record's own defaults.
CampaignRecord read_record(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": missing (each slice's settings are needed to check them)");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception&) {
    throw Error(path.string() + ": not JSON");
  }
  if (!j.is_object() || !j.contains("settings")) throw Error(path.string() + ": no settings");
  try {
    CampaignRecord r = j.at("settings").get<CampaignRecord>();
    // Summaries written before a setting was recorded ran without what it
    // now turns on by default: 2 s of settling, the drive's hold of
    // position, the law without its integrator, the readings not corrected
    // for the sheath.
    const nlohmann::json& set = j.at("settings");
    if (!set.contains("settle")) r.settle = 2.0;
    if (!set.contains("hold_tension")) r.hold_tension = false;
    if (!set.contains("integrator")) r.integrator = false;
    if (!set.contains("sheath_compensation")) r.sheath_compensation = false;
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw Error(path.string() + ": settings: " + e.what());
  }
}

// What must agree between the slices of one campaign: all but the slice's own index.
nlohmann::json identity(const CampaignRecord& r) {
  nlohmann::json j = r;
  j.erase("shard");
  return j;
}

}  // namespace

CampaignMerge merge_campaign(const std::vector<std::string>& dirs) {
  CampaignMerge m;
  std::set<std::int64_t> seen;
  std::string first;
  nlohmann::json key;
  for (const std::string& dir : dirs) {
    if (!std::filesystem::is_directory(dir)) throw Error(dir + ": not a folder");
    std::vector<std::filesystem::path> slices;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("runs-", 0) == 0 && name.find("-of-") != std::string::npos && e.path().extension() == ".csv")
        slices.push_back(e.path());
    }
    if (slices.empty() && std::filesystem::exists(std::filesystem::path(dir) / "runs.csv"))
      slices.push_back(std::filesystem::path(dir) / "runs.csv");
    if (slices.empty()) throw Error(dir + ": no runs-K-of-M.csv (nor runs.csv) in it");
    std::sort(slices.begin(), slices.end());
    for (const auto& csv : slices) {
      std::string summary = csv.filename().string();
      summary.replace(0, 4, "summary");
      summary.replace(summary.size() - 4, 4, ".json");
      const auto json_path = csv.parent_path() / summary;
      const CampaignRecord r = read_record(json_path);
      if (first.empty()) {
        m.record = r;
        key = identity(r);
        first = json_path.string();
      } else if (identity(r) != key) {
        throw Error(json_path.string() + ": a slice of another campaign than " + first +
                    " (settings differ: " + identity(r).dump() + " against " + key.dump() + ")");
      }
      for (CampaignRow& row : read_campaign_csv(csv.string())) {
        if (!seen.insert(row.run).second)
          throw Error(csv.string() + ": run " + std::to_string(row.run) +
                      " appears twice among the slices (the same slice merged twice?)");
        m.rows.push_back(row);
      }
    }
  }
  if (static_cast<std::int64_t>(m.rows.size()) != m.record.runs)
    throw Error("merge: " + std::to_string(m.rows.size()) + " of the campaign's " + std::to_string(m.record.runs) +
                " runs are here; a slice is missing");
  std::sort(m.rows.begin(), m.rows.end(), [](const CampaignRow& x, const CampaignRow& y) { return x.run < y.run; });
  m.record.merged_from = m.record.shards;
  m.record.shard = 1;
  m.record.shards = 1;
  return m;
}

}  // namespace tendon::experiments
