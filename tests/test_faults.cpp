// The promises of docs/faults.md, scenario by scenario: the joint-space law
// on the simulated R2 finger never sends a non-finite command, never asks
// the tendons for a tension outside [f_min, f_max], recovers from every
// transient fault, and lets no tendon go slack except where no command
// could prevent it. The exception is shown, not assumed: the impacts are
// rerun with an oracle that drives the slackening tendon's motor at full
// rated voltage from the instant of the impact (more than any controller
// can do: it sees the impact a tick late). Under the heavy impact the
// tendon still goes slack; under the light one it does not, and neither
// does it under the controller with its slack guard.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "experiments.hpp"
#include "faults.hpp"
#include "finger_file.hpp"

namespace {

using tendon_cli::FaultResult;
using tendon_cli::FaultRun;
using tendon_cli::FaultSettings;

// The one scenario in which a tendon may go slack (docs/faults.md): the
// heavy impact, because the oracle below shows no command can prevent it.
bool slack_allowed(const std::string& name) { return name == "impact"; }

class FaultScenario : public ::testing::TestWithParam<std::string> {};

TEST_P(FaultScenario, KeepsItsPromises) {
  FaultSettings st;
  st.baseline = false;  // no deviation is checked here
  const FaultRun run = tendon_cli::run_fault_scenario(GetParam(), st);
  const FaultResult& r = run.result;
  ASSERT_EQ(run.rows.size(), static_cast<std::size_t>(st.duration * 1000.0 + 0.5));

  // Never a non-finite command, checked row by row as well as by the count.
  EXPECT_EQ(r.nonfinite_commands, 0);
  for (const auto& row : run.rows) ASSERT_TRUE(row.u.allFinite()) << "t = " << row.t;

  // The tension requests stay inside the limits whatever the readings did.
  const double tol = 1e-9 * st.f_max;
  for (const auto& row : run.rows) {
    ASSERT_GE(row.f_d.minCoeff(), st.f_min - tol) << "t = " << row.t;
    ASSERT_LE(row.f_d.maxCoeff(), st.f_max + tol) << "t = " << row.t;
  }

  // Every scenario ends back on its reference: within the band for at
  // least settle_hold before the end (recovered), independently rechecked
  // here on the last row.
  EXPECT_TRUE(r.recovered) << r.name;
  const auto& last = run.rows.back();
  const double band = st.band * st.target.cwiseAbs().maxCoeff();
  EXPECT_LE((last.q - last.q_d).cwiseAbs().maxCoeff(), band) << r.name;

  // No slack (any true tension below f_min / 2), except where allowed; and
  // even there none once the fault has been cleared for a second.
  double slack_late = 0;
  for (const auto& row : run.rows)
    if (row.t > r.fault_end + 1.0 && row.f.minCoeff() < st.f_min / 2) slack_late += 1;
  EXPECT_EQ(slack_late, 0) << r.name;
  if (!slack_allowed(r.name)) {
    EXPECT_EQ(r.slack_ms, 0) << r.name << ": tension_min " << r.tension_min;
    for (const auto& row : run.rows) ASSERT_GE(row.f.minCoeff(), st.f_min / 2) << r.name << " t = " << row.t;
  }
  // The true tension never exceeds f_max by more than the dynamics of a
  // step can add (the request is capped at f_max; an impact adds its own).
  EXPECT_LE(r.tension_max, st.f_max) << r.name;
}

INSTANTIATE_TEST_SUITE_P(All, FaultScenario, ::testing::ValuesIn(tendon_cli::fault_scenario_names()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(FaultDetection, MissingReadingsRaiseAFaultForTheWholeWindow) {
  FaultSettings st;
  st.baseline = false;
  const auto window = static_cast<std::int64_t>((st.fault_end - st.fault_start) * 1000.0 + 0.5);
  for (const FaultRun& r :
       tendon_cli::run_fault_runs({"tension_dropout", "tension_dropout_two", "angle_dropout"}, st, false))
    EXPECT_EQ(r.result.fault_ticks, window) << r.result.name;
  // Plausible but wrong readings cannot be told from true ones.
  for (const FaultRun& r :
       tendon_cli::run_fault_runs({"baseline", "tension_noise", "tension_bias", "tension_stuck"}, st, false))
    EXPECT_EQ(r.result.fault_ticks, 0) << r.result.name;
}

TEST(FaultDetection, OneLostLoadCellChangesTheMotionButKeepsEveryTendonTaut) {
  const FaultSettings st;
  const auto runs = tendon_cli::run_fault_runs({"baseline", "tension_dropout", "tension_stuck"}, st, false);
  const FaultResult& base = runs[0].result;
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const FaultResult& r = runs[k].result;
    const std::string& name = r.name;
    EXPECT_EQ(r.slack_ms, 0) << name;
    // The stale reading does matter (the motion differs from the fault-free
    // run), so this test would notice a scenario that injected nothing.
    EXPECT_GT(r.max_deviation_deg, 1.0) << name;
    EXPECT_GE(r.tension_min, 0.75 * base.tension_min) << name;
  }
}

// Reruns an impact scenario with the controller up to the impact, then an
// oracle: every motor keeps the controller's last command except the motor
// of `tendon`, which gets +rated voltage (positive voltage reels in, raising
// the tension) from the first instant of the impact. Returns the least true
// tension of that tendon over the impact and the 100 ms after it.
double oracle_min_tension(double impact_torque, int tendon, int delay_ticks) {
  const FaultSettings st;
  tendon_cli::Setup setup = tendon_cli::make_setup(st.f_min, st.f_max, st.rule, st.rule_value, false);
  tendon::sim::Plant<3> plant(setup.plant);
  tendon_cli::preload(plant, setup);
  auto controller = *tendon::JointSpaceController<3>::create(setup.tda, setup.joint_config);
  tendon::JointSpaceController<3>::Input in;
  tendon::JointSpaceController<3>::Output out;
  tendon::JointSpaceController<3>::Reference ref;
  ref.mode = tendon::ControlMode::stiffness;
  ref.q_d = st.target;
  const double dt = 1e-3;
  const auto k_on = static_cast<int>(st.fault_start / dt + 0.5);
  for (int k = 0; k < k_on; ++k) (void)tendon::sim::tick(plant, controller, in, ref, out, dt);

  Eigen::Vector4d u = out.u.cast<double>();
  const double full = setup.plant.motors[static_cast<std::size_t>(tendon)].rated_voltage;
  if (delay_ticks == 0) u(tendon) = full;
  plant.set_external_torque(Eigen::Vector3d(0.0, impact_torque, 0.0));
  double f_least = plant.state().tension(tendon);
  for (int k = 0; k < 120; ++k) {
    if (k == 20) plant.set_external_torque(Eigen::Vector3d::Zero());  // 20 ms, as in the scenario
    if (k == delay_ticks) u(tendon) = full;
    // Sub-stepped so that the oracle acts within the tick, not once per tick.
    for (int s = 0; s < 10; ++s) {
      plant.step(u, dt / 10);
      f_least = std::min(f_least, plant.state().tension(tendon));
    }
  }
  return f_least;
}

// The tendon that went slack under the controller in a scenario.
int slackest_tendon(const FaultRun& run) {
  int tendon = 0;
  double least = 1e300;
  for (const auto& row : run.rows) {
    Eigen::Index i = 0;
    const double m = row.f.minCoeff(&i);
    if (m < least) {
      least = m;
      tendon = static_cast<int>(i);
    }
  }
  return tendon;
}

TEST(ImpactSlack, TheHeavyImpactIsBeyondAnyCommand) {
  FaultSettings st;
  st.baseline = false;
  const FaultRun run = tendon_cli::run_fault_scenario("impact", st);
  ASSERT_GT(run.result.slack_ms, 0) << "the exception is no longer needed; update docs/faults.md";
  const int tendon = slackest_tendon(run);
  const double oracle = oracle_min_tension(0.5, tendon, 0);
  EXPECT_LT(oracle, st.f_min / 2) << "full voltage at the impact keeps tendon " << tendon << " at " << oracle
                                  << " N, so the slack is the controller's doing";
}

// The light impact's slack is the linear law's, not physics: full voltage
// one tick after the impact (what a 1 kHz controller could do at best)
// keeps the tendon taut, and so do the slack guard and the tension floor,
// each on its own; with neither the tendon goes slack.
TEST(ImpactSlack, TheSlackGuardOrTheFloorRidesOutTheLightImpact) {
  FaultSettings st;
  st.baseline = false;
  EXPECT_EQ(tendon_cli::run_fault_scenario("impact_light", st).result.slack_ms, 0);
  FaultSettings guard_only = st;
  guard_only.floor = false;
  EXPECT_EQ(tendon_cli::run_fault_scenario("impact_light", guard_only).result.slack_ms, 0);
  FaultSettings floor_only = st;
  floor_only.slack_guard = 0;
  EXPECT_EQ(tendon_cli::run_fault_scenario("impact_light", floor_only).result.slack_ms, 0);
  FaultSettings plain = guard_only;
  plain.slack_guard = 0;
  const FaultRun run = tendon_cli::run_fault_scenario("impact_light", plain);
  EXPECT_GT(run.result.slack_ms, 0) << "the law alone now rides it out; docs/faults.md says otherwise";
  EXPECT_GT(oracle_min_tension(0.05, slackest_tendon(run), 1), st.f_min / 2);
}

// The fast plant against the reference integrator where tendons go slack:
// the heavy impact, the light one under the law as written, the table, on
// R2 and on the two-joint finger. The slack intervals must be equal to the
// millisecond (the reports count 1 kHz samples).
TEST(FastPlant, GivesTheReferencesSlackIntervals) {
  for (const char* finger : {"", "two-joint"}) {
    FaultSettings st = *finger ? tendon_cli::fault_settings(tendon_cli::load_finger(
                                     std::string(TENDON_SOURCE_DIR "/fingers/examples/") + finger + ".json"))
                               : FaultSettings{};
    st.baseline = false;
    st.floor = false;
    st.slack_guard = 0;
    FaultSettings ref = st;
    ref.plant = tendon::sim::PlantIntegrator::reference;
    const std::vector<std::string> names = {"impact", "impact_light", "hard_surface"};
    const auto a = tendon_cli::run_fault_runs(names, st, false);
    const auto b = tendon_cli::run_fault_runs(names, ref, false);
    ASSERT_EQ(a.size(), b.size());
    double total = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].result.slack_ms, b[i].result.slack_ms) << finger << " " << names[i];
      total += b[i].result.slack_ms;
    }
    EXPECT_GT(total, 0) << finger << ": nothing went slack, nothing was compared";
  }
}

// With two load cells lost the tension loop cannot run; releasing the
// actuators lets the preload back-drive them and the tendons go slack,
// locking them keeps the tensions.
TEST(FaultHold, TheActuatorLockKeepsTwoLostLoadCellsTaut) {
  FaultSettings st;
  st.baseline = false;
  EXPECT_EQ(tendon_cli::run_fault_scenario("tension_dropout_two", st).result.slack_ms, 0);
  st.lock_pole = 0;
  EXPECT_GT(tendon_cli::run_fault_scenario("tension_dropout_two", st).result.slack_ms, 100);
}

// The same scenarios on fingers of our own design, from their files (the
// joint, the tendon and the impacts derived from each finger, FaultSpec):
// the promises that hold for any finger. No non-finite command, no request
// outside [f_min, f_max], the lost readings detected for exactly the fault
// window and the plausible ones not at all, no slack in the sensor and
// actuator faults, none a second after any fault, and recovery from every
// fault but 10x load-cell noise (which keeps the thumb outside its 0.8 deg
// band). The impacts and the table may slacken a tendon here
// (docs/faults.md gives the figures); R2's slack guard does not ride out
// the two-joint finger's light impact.
class FaultsOnAFile : public ::testing::TestWithParam<std::string> {};

tendon_cli::FingerSpec example_finger(const std::string& name) {
  return tendon_cli::load_finger(TENDON_SOURCE_DIR "/fingers/examples/" + name + ".json");
}

TEST_P(FaultsOnAFile, KeepsTheFingerIndependentPromises) {
  const FaultSettings st = tendon_cli::fault_settings(example_finger(GetParam()));
  const auto names = tendon_cli::fault_scenario_names();
  const std::vector<FaultRun> runs = tendon_cli::run_fault_runs(names, st, true);
  ASSERT_EQ(runs.size(), names.size());
  const auto window = static_cast<std::int64_t>((st.fault_end - st.fault_start) * 1000.0 + 0.5);
  const double tol = 1e-9 * st.f_max;
  for (const FaultRun& run : runs) {
    const FaultResult& r = run.result;
    EXPECT_EQ(r.nonfinite_commands, 0) << r.name;
    EXPECT_GE(r.commanded_min, st.f_min - tol) << r.name;
    EXPECT_LE(r.commanded_max, st.f_max + tol) << r.name;
    const bool lost = r.name == "tension_dropout" || r.name == "tension_dropout_two" || r.name == "angle_dropout";
    EXPECT_EQ(r.fault_ticks, lost ? window : 0) << r.name;
    const bool may_slacken = r.name == "impact" || r.name == "impact_light" || r.name == "hard_surface";
    if (!may_slacken) {
      EXPECT_EQ(r.slack_ms, 0) << r.name << ": tension_min " << r.tension_min;
    }
    for (const auto& row : run.rows) {
      if (row.t > r.fault_end + 1.0) {
        ASSERT_GE(row.f.minCoeff(), st.f_min / 2) << r.name << " t = " << row.t;
      }
    }
    if (r.name != "tension_noise") {
      EXPECT_TRUE(r.recovered) << r.name;
    }
  }
  // The faults do act: each but the baseline changes the motion.
  for (const FaultRun& run : runs) {
    if (run.result.name != "baseline") {
      EXPECT_GT(run.result.max_deviation_deg, 0.05) << run.result.name;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Examples, FaultsOnAFile, ::testing::Values("two-joint", "thumb"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           std::string n = p.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

}  // namespace
