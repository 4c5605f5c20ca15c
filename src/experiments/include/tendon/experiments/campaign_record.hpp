#pragma once
/// \file
/// A campaign's files (host only): the settings record its summary.json
/// holds (one JSON form, written and read back by the same field list), the
/// JSON of its rows and summary, and the merge of a campaign's slices.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tendon/experiments/campaign.hpp"

namespace tendon::experiments {

/// The settings a campaign ran with, as its summary.json records them under
/// "settings": enough to tell the slices of one campaign apart from
/// another's, and to replay any of its runs.
struct CampaignRecord : CampaignPlan {
  std::string finger = "r2-index";      // the finger's name
  std::string finger_arg = "r2-index";  // --finger as given: a name or the path of a finger file
  double f_min = 0, f_max = 0;          // the finger's limits [N]
  std::string latency;                  // where the latency histogram came from
  std::string latency_arg;              // --latency as given; empty: the built-in histogram
  int merged_from = 1;                  // the number of slices a merged campaign was joined from
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE_WITH_DEFAULT(CampaignRecord, finger, finger_arg, runs, seed, duration, settle, shard,
                                                shards, watchdog, hold_tension, integrator, sheath_compensation,
                                                sheath_error, f_min, f_max, latency, latency_arg, merged_from)

/// The record of a campaign about to run on `s`; `finger_arg` and
/// `latency_arg` are what the user named them by (a replay repeats them).
CampaignRecord campaign_record(const CampaignSettings& s, const std::string& finger_arg,
                               const std::string& latency_arg);

/// The options a replay needs beside --replay SEED: those of the campaign
/// that differ from the defaults (" --finger F --duration D ...", or "").
std::string replay_options(const CampaignRecord& r);

/// One run as JSON, with its replay command (`options` from replay_options).
nlohmann::json campaign_row_json(const CampaignRow& r, const std::string& options);
/// The summary as JSON, its worst runs with their replay commands.
nlohmann::json campaign_summary_json(const CampaignSummary& s, const std::string& options);

/// The slices of one campaign, joined.
struct CampaignMerge {
  CampaignRecord record;          // the campaign's, as one slice of itself (shard 1 of 1, merged_from the slices)
  std::vector<CampaignRow> rows;  // every run, by index
};

/// Reads the slices in `dirs` (folders of runs-K-of-M.csv with their
/// summary-K-of-M.json, or of a whole campaign's runs.csv and summary.json)
/// and joins them. Error, naming the file, when a folder holds none, a
/// summary is missing or not a campaign's, the slices are of different
/// campaigns, a run appears twice or one is missing.
CampaignMerge merge_campaign(const std::vector<std::string>& dirs);

}  // namespace tendon::experiments
