// Monte-Carlo campaigns (campaign.hpp): slices merge into the summary of
// the whole, a run replays bit for bit from its seed alone, the draws stay
// inside their stated ranges, the CSV round-trips every field exactly, and
// every run that slackens a tendon is classified by the oracle.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <tendon/experiments/campaign.hpp>
#include <tendon/experiments/campaign_record.hpp>
#include <tendon/experiments/finger_file.hpp>
#include <tendon/experiments/error.hpp>
#include <tendon/experiments/finger.hpp>

namespace {

using tendon::experiments::CampaignRow;
using tendon::experiments::CampaignSettings;

CampaignSettings small() {
  CampaignSettings s;
  s.runs = 24;
  s.seed = 11;
  s.duration = 1.5;
  s.settle = 1.0;  // the moves end by 0.5 s, a stall and a fault begin by 1 s
  s.jobs = 2;
  return s;
}

// Every field but the wall-clock time.
void expect_same(const CampaignRow& a, const CampaignRow& b) {
  EXPECT_EQ(a.run, b.run);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.fault, b.fault);
  EXPECT_EQ(a.fault_at, b.fault_at);
  EXPECT_EQ(a.stall_ms, b.stall_ms);
  EXPECT_EQ(a.stiffness_error, b.stiffness_error);
  EXPECT_EQ(a.radius_error, b.radius_error);
  EXPECT_EQ(a.lowest_tension, b.lowest_tension);
  EXPECT_EQ(a.highest_tension, b.highest_tension);
  EXPECT_EQ(a.slack_ms, b.slack_ms);
  EXPECT_EQ(a.slack_class, b.slack_class);
  EXPECT_EQ(a.tracking_rms_deg, b.tracking_rms_deg);
  EXPECT_EQ(a.final_error_deg, b.final_error_deg);
  EXPECT_EQ(a.deviation_rms_deg, b.deviation_rms_deg);
  EXPECT_EQ(a.final_deviation_deg, b.final_deviation_deg);
  EXPECT_EQ(a.recovered, b.recovered);
  EXPECT_EQ(a.requests_outside, b.requests_outside);
  EXPECT_EQ(a.nonfinite_commands, b.nonfinite_commands);
}

const std::vector<CampaignRow>& whole() {
  static const std::vector<CampaignRow> rows = tendon::experiments::run_campaign(small());
  return rows;
}

TEST(Campaign, SlicesMergeIntoTheSummaryOfTheWhole) {
  std::vector<CampaignRow> merged;
  for (int k = 1; k <= 3; ++k) {
    CampaignSettings s = small();
    s.shard = k;
    s.shards = 3;
    s.jobs = 1;
    const auto part = tendon::experiments::run_campaign(s);
    for (const CampaignRow& r : part) EXPECT_EQ(r.run % 3, k - 1) << "slice " << k;
    merged.insert(merged.end(), part.begin(), part.end());
  }
  ASSERT_EQ(merged.size(), whole().size());
  std::sort(merged.begin(), merged.end(), [](const auto& a, const auto& b) { return a.run < b.run; });
  for (std::size_t i = 0; i < merged.size(); ++i) expect_same(merged[i], whole()[i]);
  const auto a = tendon::experiments::summarize(merged), b = tendon::experiments::summarize(whole());
  EXPECT_EQ(a.runs, b.runs);
  EXPECT_EQ(a.slack_runs, b.slack_runs);
  EXPECT_EQ(a.lowest_tension, b.lowest_tension);
  EXPECT_EQ(a.tracking_rms_p99, b.tracking_rms_p99);
  EXPECT_EQ(a.recovered_fraction, b.recovered_fraction);
  ASSERT_EQ(a.worst.size(), b.worst.size());
  for (std::size_t i = 0; i < a.worst.size(); ++i) EXPECT_EQ(a.worst[i].seed, b.worst[i].seed);
}

TEST(Campaign, ARunReplaysFromItsSeedAlone) {
  const CampaignRow& r = whole()[5];
  const CampaignRow again = tendon::experiments::run_campaign_seed(small(), r.run, r.seed);
  expect_same(again, r);
  EXPECT_EQ(r.seed, tendon::experiments::campaign_run_seed(small().seed, 5));
  EXPECT_NE(tendon::experiments::campaign_run_seed(11, 5), tendon::experiments::campaign_run_seed(12, 5));
  EXPECT_NE(tendon::experiments::campaign_run_seed(11, 5), tendon::experiments::campaign_run_seed(11, 6));
}

TEST(Campaign, TheCsvRoundTripsEveryField) {
  const std::string path = ::testing::TempDir() + "campaign_rows.csv";
  tendon::experiments::write_campaign_csv(whole(), path);
  const auto back = tendon::experiments::read_campaign_csv(path);
  ASSERT_EQ(back.size(), whole().size());
  for (std::size_t i = 0; i < back.size(); ++i) {
    const CampaignRow &a = back[i], &b = whole()[i];
    expect_same(a, b);
    EXPECT_EQ(a.moves, b.moves);
    EXPECT_EQ(a.largest_move_deg, b.largest_move_deg);
    EXPECT_EQ(a.dc_gain_error, b.dc_gain_error);
    EXPECT_EQ(a.load_cell_gain_error, b.load_cell_gain_error);
    EXPECT_EQ(a.load_cell_offset, b.load_cell_offset);
    EXPECT_EQ(a.sheath_friction, b.sheath_friction);
    EXPECT_EQ(a.stall_at, b.stall_at);
    EXPECT_EQ(a.slack_at, b.slack_at);
    EXPECT_EQ(a.slack_tendon, b.slack_tendon);
    EXPECT_EQ(a.watchdog_trips, b.watchdog_trips);
    EXPECT_EQ(a.max_interval_ms, b.max_interval_ms);
    EXPECT_EQ(a.wall_ms, b.wall_ms);
  }
  std::remove(path.c_str());
}

// The settings record is written and read by one field list: every field
// survives, and keys a file leaves out take the struct's own defaults.
TEST(CampaignRecord, RoundTripsAndTakesItsDefaults) {
  CampaignSettings s = small();
  s.watchdog = 0.02;
  s.hold_tension = false;
  s.integrator = false;
  s.sheath_compensation = false;
  s.sheath_error = 0.1;
  s.shard = 2;
  s.shards = 3;
  const auto r = tendon::experiments::campaign_record(s, "my.json", "lat.hist");
  EXPECT_EQ(r.runs, 24);
  EXPECT_EQ(r.seed, 11u);
  EXPECT_EQ(r.f_min, s.finger.f_min);
  const nlohmann::json j = r;
  const auto back = j.get<tendon::experiments::CampaignRecord>();
  EXPECT_EQ(nlohmann::json(back), j);
  EXPECT_EQ(back.finger_arg, "my.json");
  EXPECT_EQ(back.watchdog, 0.02);
  EXPECT_FALSE(back.hold_tension);
  EXPECT_FALSE(back.integrator);
  EXPECT_FALSE(back.sheath_compensation);
  EXPECT_EQ(back.sheath_error, 0.1);
  const auto empty = nlohmann::json::object().get<tendon::experiments::CampaignRecord>();
  const tendon::experiments::CampaignPlan plan;
  EXPECT_EQ(empty.runs, plan.runs);
  EXPECT_EQ(empty.duration, plan.duration);
  EXPECT_EQ(empty.settle, plan.settle);
  EXPECT_EQ(empty.watchdog, plan.watchdog);
  EXPECT_TRUE(empty.integrator);
  EXPECT_TRUE(empty.hold_tension);
  EXPECT_TRUE(empty.sheath_compensation);
  EXPECT_EQ(empty.sheath_error, plan.sheath_error);
  EXPECT_EQ(tendon::experiments::replay_options(empty), "");
  EXPECT_EQ(tendon::experiments::replay_options(back),
            " --finger my.json --duration 1.5 --settle 1 --watchdog 0.02 --hold-position --no-integrator "
            "--no-sheath-compensation --sheath-error 0.1 --latency lat.hist");
}

// The two runs of the 10,000 (docs/campaign.md) whose tendon went slack
// against the watchdog's hold of position while the finger moved on during
// a 75 and an 88 ms stall: with the hold that follows the motion neither
// slackens, and each keeps its tendons well above the slack line. Both
// without sheath friction, on the floor planned for the load cells alone,
// as when they were found (planned for the sheath too, neither slackens
// under either hold).
TEST(Campaign, TheWatchdogsHoldFollowsTheMotion) {
  for (const std::uint64_t seed : {2864214649276385587ull, 2562001565696854026ull}) {
    SCOPED_TRACE(seed);
    CampaignSettings s;
    s.finger.tolerances.sheath_friction = 0.0;
    const CampaignRow held = tendon::experiments::run_campaign_seed(s, 0, seed);
    s.hold_tension = false;
    const CampaignRow position = tendon::experiments::run_campaign_seed(s, 0, seed);
    EXPECT_EQ(held.watchdog_trips, 1);
    EXPECT_EQ(position.watchdog_trips, 1);
    EXPECT_GT(position.slack_ms, 10.0);
    EXPECT_EQ(held.slack_ms, 0.0);
    EXPECT_GT(held.lowest_tension, s.finger.f_min / 2 + 0.5);
  }
}

// The two runs of the 10,000 that the oracle found avoidable, light impacts
// with sheath friction near the largest drawn (the controller's shortfalls
// while the floor planned for the load cells alone: 4 and 2 ms below the
// slack line): planned for the file's sheath too (R2: mu theta up to 0.3)
// the floor keeps their tendons taut. The margin is the least that keeps
// the finger's tension at the floor through the worst cell and the sheath.
TEST(Campaign, TheFloorPlansForTheSheathAndTheLightImpactsKeepTheirTendonsTaut) {
  const tendon::experiments::FingerSpec& r2 = CampaignSettings{}.finger;
  const tendon::experiments::ToleranceSpec& t = r2.tolerances;
  ASSERT_GT(t.sheath_friction, 0.0);
  const double target = r2.f_min + tendon::experiments::floor_facts(r2, r2.f_min, r2.f_max).offset;
  const auto finger_side = [&](double m, double friction) {  // the worst cell, then the sheath reeling in
    return ((target + m) * (1.0 - t.load_cell_gain) - t.load_cell_offset) * std::exp(-friction);
  };
  const double m = tendon::experiments::tolerance_margin(r2, r2.f_min, r2.f_max);
  EXPECT_NEAR(finger_side(m, t.sheath_friction), target, 1e-9);
  EXPECT_LT(finger_side(0.99 * m, t.sheath_friction), target);
  tendon::experiments::FingerSpec cells_only = r2;
  cells_only.tolerances.sheath_friction = 0.0;
  const double m_cells = tendon::experiments::tolerance_margin(cells_only, r2.f_min, r2.f_max);
  EXPECT_NEAR(finger_side(m_cells, 0.0), target, 1e-9);
  for (const std::uint64_t seed : {3065155207226383080ull, 13088249695283949298ull}) {
    SCOPED_TRACE(seed);
    CampaignSettings s;
    const CampaignRow planned = tendon::experiments::run_campaign_seed(s, 0, seed);
    EXPECT_EQ(planned.fault, "impact_light");
    EXPECT_GT(planned.sheath_friction, 0.25);
    EXPECT_EQ(planned.slack_ms, 0.0);
    EXPECT_GT(planned.lowest_tension, s.finger.f_min / 2 + 0.5);
  }
}

// The two runs of the 10,000 left the farthest from the reference by the
// sheath (22.6 and 20.6 deg at the end, mu theta 0.30 and 0.29, no fault)
// while the controller read the load cells as they are: with the readings
// corrected for the sheath, mu theta known to +-25% (the default) or to
// +-50%, both recover, their other draws the same; without, neither does.
TEST(Campaign, TheSheathCorrectionFreesTheJointsTheSheathHeld) {
  for (const std::uint64_t seed : {1877567306104344152ull, 14984310196436591576ull}) {
    SCOPED_TRACE(seed);
    CampaignSettings s;
    const CampaignRow corrected = tendon::experiments::run_campaign_seed(s, 0, seed);
    s.sheath_error = 0.5;
    const CampaignRow rough = tendon::experiments::run_campaign_seed(s, 0, seed);
    s.sheath_compensation = false;
    const CampaignRow raw = tendon::experiments::run_campaign_seed(s, 0, seed);
    EXPECT_GT(raw.sheath_friction, 0.28);
    EXPECT_EQ(corrected.sheath_friction, raw.sheath_friction);
    EXPECT_EQ(corrected.fault, raw.fault);
    EXPECT_GT(raw.final_error_deg, 15.0);
    EXPECT_FALSE(raw.recovered);
    EXPECT_TRUE(corrected.recovered);
    EXPECT_LT(corrected.final_error_deg, 1.0);
    EXPECT_TRUE(rough.recovered);
  }
}

// Writes slice k of m of small() to dir as the program does.
void write_slice(const std::string& dir, CampaignSettings s, int k, int m) {
  s.shard = k;
  s.shards = m;
  std::filesystem::create_directories(dir);
  const auto rows = tendon::experiments::run_campaign(s);
  const std::string tag = "-" + std::to_string(k) + "-of-" + std::to_string(m);
  tendon::experiments::write_campaign_csv(rows, dir + "/runs" + tag + ".csv");
  const auto record = tendon::experiments::campaign_record(s, "r2-index", "");
  nlohmann::json j = tendon::experiments::campaign_summary_json(tendon::experiments::summarize(rows), "");
  j["settings"] = record;
  std::ofstream(dir + "/summary" + tag + ".json") << j.dump(2);
}

TEST(CampaignMerge, JoinsTheSlicesIntoTheWholeAndRefusesWhatIsNotOneCampaign) {
  const std::string root = ::testing::TempDir() + "campaign_merge";
  std::filesystem::remove_all(root);
  write_slice(root + "/a", small(), 1, 2);
  write_slice(root + "/b", small(), 2, 2);
  const auto m = tendon::experiments::merge_campaign({root + "/a", root + "/b"});
  ASSERT_EQ(m.rows.size(), whole().size());
  for (std::size_t i = 0; i < m.rows.size(); ++i) expect_same(m.rows[i], whole()[i]);
  EXPECT_EQ(m.record.merged_from, 2);
  EXPECT_EQ(m.record.shards, 1);
  EXPECT_EQ(m.record.runs, 24);

  auto refusal = [](const std::vector<std::string>& dirs) {
    try {
      (void)tendon::experiments::merge_campaign(dirs);
    } catch (const tendon::experiments::Error& e) {
      return std::string(e.what());
    }
    return std::string("(merged)");
  };
  EXPECT_NE(refusal({root + "/a"}).find("a slice is missing"), std::string::npos);
  EXPECT_NE(refusal({root + "/a", root + "/a"}).find("appears twice"), std::string::npos);
  CampaignSettings other = small();
  other.seed = 12;
  write_slice(root + "/c", other, 2, 2);
  EXPECT_NE(refusal({root + "/a", root + "/c"}).find("a slice of another campaign"), std::string::npos);
  std::ofstream(root + "/c/summary-2-of-2.json") << "{\"settings\": {\"runs\": \"many\"}}";
  const std::string bad = refusal({root + "/c"});
  EXPECT_NE(bad.find("summary-2-of-2.json: settings:"), std::string::npos) << bad;
  EXPECT_NE(refusal({root + "/none"}).find("not a folder"), std::string::npos);
  // Summaries written before a setting was recorded ran without what it now
  // turns on by default: 2 s of settling, the hold of position, no integrator,
  // the readings not corrected for the sheath.
  CampaignSettings legacy = small();
  legacy.duration = 2.5;
  legacy.settle = 2.0;
  write_slice(root + "/d", legacy, 1, 1);
  nlohmann::json old;
  std::ifstream(root + "/d/summary-1-of-1.json") >> old;
  ASSERT_TRUE(old["settings"].value("hold_tension", false));
  ASSERT_TRUE(old["settings"].value("integrator", false));
  old["settings"].erase("settle");
  old["settings"].erase("hold_tension");
  old["settings"].erase("integrator");
  old["settings"].erase("sheath_compensation");
  std::ofstream(root + "/d/summary-1-of-1.json") << old.dump(2);
  const tendon::experiments::CampaignRecord legacy_record = tendon::experiments::merge_campaign({root + "/d"}).record;
  EXPECT_EQ(legacy_record.settle, 2.0);
  EXPECT_FALSE(legacy_record.hold_tension);
  EXPECT_FALSE(legacy_record.integrator);
  EXPECT_FALSE(legacy_record.sheath_compensation);
  std::filesystem::remove_all(root);
}

// The default runs (8 s, the last 6 settling) draw the moves, faults and
// stalls of 4 s runs with 2 s of settling and go on: their first 4 s are
// those runs, sample for sample; what differs is the time left to settle.
TEST(Campaign, TheDefaultSettlingIsTheFourSecondRunGoneOn) {
  CampaignSettings longer;
  CampaignSettings shorter;
  shorter.duration = 4.0;
  shorter.settle = 2.0;
  ASSERT_EQ(longer.duration - longer.settle, shorter.duration - shorter.settle);
  int faulted = 0;
  for (std::int64_t i = 0; i < 6; ++i) {
    const std::uint64_t seed = tendon::experiments::campaign_run_seed(5, i);
    SCOPED_TRACE(seed);
    std::vector<tendon::experiments::CampaignSample> a, b;
    const CampaignRow l = tendon::experiments::run_campaign_seed(longer, i, seed, &a);
    const CampaignRow r = tendon::experiments::run_campaign_seed(shorter, i, seed, &b);
    EXPECT_EQ(l.moves, r.moves);
    EXPECT_EQ(l.largest_move_deg, r.largest_move_deg);
    EXPECT_EQ(l.fault, r.fault);
    EXPECT_EQ(l.fault_at, r.fault_at);
    EXPECT_EQ(l.stall_ms, r.stall_ms);
    EXPECT_EQ(l.stall_at, r.stall_at);
    if (l.fault != "none" || l.stall_ms > 0) ++faulted;
    ASSERT_EQ(a.size(), 8000u);
    ASSERT_EQ(b.size(), 4000u);
    for (std::size_t k = 0; k < b.size(); ++k) {
      ASSERT_EQ(a[k].q, b[k].q) << "sample " << k;
      ASSERT_EQ(a[k].f, b[k].f) << "sample " << k;
    }
  }
  EXPECT_GT(faulted, 0) << "no fault or stall in this sample: choose another campaign seed";
}

// Runs shorter than their settling would squeeze every move into the
// first 0.2 s: refused, naming both settings and what would do.
TEST(Campaign, RefusesASettlingThatLeavesTheMovesNoTime) {
  CampaignSettings s = small();
  s.runs = 1;
  s.duration = 4.0;
  s.settle = 6.0;
  try {
    tendon::experiments::run_campaign(s);
    ADD_FAILURE() << "a settling of 6 s in 4 s runs ran";
  } catch (const tendon::experiments::Error& e) {
    EXPECT_STREQ(e.what(),
                 "campaign: --settle 6 leaves the moves no time in runs of --duration 4 s: give --settle 3.8 or less "
                 "(the moves end by duration - settle)");
  }
  s.settle = 3.8;
  EXPECT_EQ(tendon::experiments::run_campaign(s).size(), 1u);
  s.settle = 0.4;
  EXPECT_THROW(tendon::experiments::run_campaign(s), tendon::experiments::Error);
}

TEST(Campaign, TheDrawsStayInsideTheirRanges) {
  int faults = 0, stalls = 0;
  for (const CampaignRow& r : whole()) {
    EXPECT_LE(r.stiffness_error, 0.2);
    EXPECT_LE(r.dc_gain_error, 0.26);  // G(0) scales by about, not exactly, the drawn factor
    EXPECT_LE(r.radius_error, 0.05);
    EXPECT_LE(r.load_cell_gain_error, 0.03);
    EXPECT_LE(r.load_cell_offset, 0.3);
    EXPECT_LE(r.sheath_friction, 0.3);  // R2's tolerance
    if (r.sheath_friction > 0) {
      EXPECT_GE(r.sheath_friction, 0.05);
    }
    if (r.stall_ms > 0) {
      ++stalls;
      EXPECT_GE(r.stall_ms, 5.0);
      EXPECT_LE(r.stall_ms, 200.0);
    }
    if (r.fault != "none") ++faults;
    EXPECT_GE(r.moves, 1);
    EXPECT_LE(r.moves, 3);
  }
  EXPECT_GT(faults, 0);
  EXPECT_GT(stalls, 0);
}

// A finger whose moment arms change with the pose: every run's controller
// follows the measured pose (its model errors scale each whole polynomial),
// and what the campaign promises of any finger holds.
TEST(Campaign, RunsAFingerWhoseArmsChangeWithThePose) {
  CampaignSettings s = small();
  s.runs = 8;
  s.finger = tendon::experiments::load_finger(TENDON_SOURCE_DIR "/fingers/examples/pose-dependent.json");
  ASSERT_TRUE(s.finger.pose_dependent());
  const std::vector<CampaignRow> rows = tendon::experiments::run_campaign(s);
  ASSERT_EQ(rows.size(), 8u);
  int settled = 0;
  for (const CampaignRow& r : rows) {
    EXPECT_EQ(r.nonfinite_commands, 0) << r.run;
    EXPECT_EQ(r.requests_outside, 0) << r.run;
    EXPECT_LE(r.radius_error, s.finger.tolerances.moment_arm + 1e-12) << r.run;
    if (r.fault == "none" && r.stall_ms == 0 && r.sheath_friction == 0 && r.final_deviation_deg < 1.0) ++settled;
  }
  EXPECT_GT(settled, 0);
  // A run replays from its seed alone on this finger too.
  expect_same(rows[3], tendon::experiments::run_campaign_seed(s, rows[3].run, rows[3].seed, nullptr));
}

// Whatever happens, the controller never sends a non-finite command nor
// asks for a tension outside the limits, and every slack run is
// classified; a heavy impact's slack is unavoidable (the oracle's full
// voltage cannot prevent it, as ImpactSlack.TheHeavyImpactIsBeyondAnyCommand
// shows for the fault scenario).
TEST(Campaign, EverySlackRunIsClassified) {
  CampaignSettings s = small();
  s.runs = 60;
  const auto rows = tendon::experiments::run_campaign(s);
  int impacts = 0;
  for (const CampaignRow& r : rows) {
    EXPECT_EQ(r.nonfinite_commands, 0) << r.seed;
    EXPECT_EQ(r.requests_outside, 0) << r.seed;
    if (r.slack_ms > 0) {
      EXPECT_TRUE(r.slack_class == "unavoidable" || r.slack_class == "shortfall") << r.seed;
      if (r.fault == "impact") {
        ++impacts;
        EXPECT_EQ(r.slack_class, "unavoidable") << r.seed;
      }
    } else {
      EXPECT_EQ(r.slack_class, "") << r.seed;
    }
  }
  EXPECT_GT(impacts, 0) << "no heavy impact slackened a tendon in this sample: choose another seed";
}

}  // namespace

// The summary counts what a reader of it needs: the runs that dipped below
// f_min without slackening (a user's campaign had 19 the summary did not
// mention), and the final error's quantiles.
TEST(CampaignSummary, CountsTheDipsBelowFminThatDidNotSlackenAndTheFinalError) {
  std::vector<tendon::experiments::CampaignRow> rows(5);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    rows[i].run = static_cast<std::int64_t>(i);
    rows[i].lowest_tension = 9.5;
    rows[i].final_error_deg = static_cast<double>(i);
    rows[i].final_deviation_deg = 0.1 * static_cast<double>(i);
    rows[i].recovered = i != 3 && i != 4;
  }
  rows[4].slack_ms = 60;  // slack nothing could avoid, and not recovered
  rows[4].slack_class = "unavoidable";
  rows[1].lowest_tension = 3.59;  // below f_min, taut: counted
  rows[2].lowest_tension = 7.0;   // counted
  rows[3].lowest_tension = 0.0;   // slack: counted as slack, not as a dip
  rows[3].slack_ms = 12;
  rows[3].slack_class = "shortfall";
  rows[2].sheath_friction = 0.2;  // recovered, with friction
  rows[3].sheath_friction = 0.1;  // not recovered, with friction
  rows[4].sheath_friction = 0.3;  // unavoidable slack: in neither count
  const auto s = tendon::experiments::summarize(rows, 10, 8.9);
  EXPECT_EQ(s.dipped_runs, 2);
  EXPECT_DOUBLE_EQ(s.dipped_lowest, 3.59);
  EXPECT_EQ(s.shortfall, 1);
  EXPECT_DOUBLE_EQ(s.final_error_max, 4.0);
  EXPECT_NEAR(s.final_error_p50, 2.0, 1e-12);
  EXPECT_NEAR(s.final_deviation_p50, 0.2, 1e-12);
  EXPECT_NEAR(s.final_deviation_max, 0.4, 1e-12);
  // Three of five recovered; three of the four without unavoidable slack.
  EXPECT_DOUBLE_EQ(s.recovered_fraction, 0.6);
  EXPECT_DOUBLE_EQ(s.recovered_fraction_avoidable, 0.75);
  EXPECT_EQ(s.friction_runs, 2);
  EXPECT_EQ(s.friction_recovered, 1);
  EXPECT_EQ(s.frictionless_runs, 2);
  EXPECT_EQ(s.frictionless_recovered, 2);
  const nlohmann::json j = tendon::experiments::campaign_summary_json(s, "");
  EXPECT_EQ(j["below_f_min_without_slack"]["runs"], 2);
  EXPECT_EQ(j["controller_shortfalls"], 1);
  EXPECT_EQ(j["final_error_deg"]["max"], 4.0);
  EXPECT_EQ(j["recovered_fraction_without_unavoidable_slack"], 0.75);
  EXPECT_EQ(j["recovered_without_unavoidable_slack"]["sheath_friction"]["runs"], 2);
  EXPECT_EQ(j["recovered_without_unavoidable_slack"]["sheath_friction"]["recovered"], 1);
  EXPECT_EQ(j["recovered_without_unavoidable_slack"]["no_sheath_friction"]["recovered"], 2);
  // Without f_min nothing is counted as a dip.
  EXPECT_EQ(tendon::experiments::summarize(rows).dipped_runs, 0);
}

namespace {

// On a finger whose file states no tolerances (the model exact, the
// sensors ideal) the runs without a fault, a stall or sheath friction end
// on the designed response (35): the deviation from it is a small fraction
// of the lag behind the reference that the final error includes. With the
// R2 file's tolerances and the integrator the deviation stays small too.
TEST(Campaign, TheDeviationFromTheDesignedResponseLeavesItsLagOut) {
  CampaignSettings s = small();
  s.duration = 3.0;
  s.settle = 2.0;
  s.finger.tolerances = {};
  s.finger.sensors.ideal = true;
  int clean = 0;
  double lag = 0, deviation = 0;
  for (const CampaignRow& r : tendon::experiments::run_campaign(s)) {
    EXPECT_EQ(r.sheath_friction, 0.0);  // the file states no sheath: none drawn
    if (r.fault != "none" || r.stall_ms > 0 || r.sheath_friction > 0) continue;
    ++clean;
    lag = std::max(lag, r.final_error_deg);
    deviation = std::max(deviation, r.final_deviation_deg);
    EXPECT_LT(r.final_deviation_deg, 0.05) << "seed " << r.seed;
  }
  ASSERT_GT(clean, 5);
  EXPECT_GT(lag, 5.0 * deviation) << "the designed response's lag should show in the final error alone";
}

}  // namespace
