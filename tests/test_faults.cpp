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

#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/faults.hpp>
#include <tendon/experiments/finger_file.hpp>

namespace {

using tendon::experiments::FaultResult;
using tendon::experiments::FaultRun;
using tendon::experiments::FaultSettings;

// The one scenario in which a tendon may go slack (docs/faults.md): the
// heavy impact, because the oracle below shows no command can prevent it.
bool slack_allowed(const std::string& name) { return name == "impact"; }

class FaultScenario : public ::testing::TestWithParam<std::string> {};

TEST_P(FaultScenario, KeepsItsPromises) {
  FaultSettings st;
  st.baseline = false;  // no deviation is checked here
  const FaultRun run = tendon::experiments::run_fault_scenario(GetParam(), st);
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

INSTANTIATE_TEST_SUITE_P(All, FaultScenario, ::testing::ValuesIn(tendon::experiments::fault_scenario_names()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(FaultDetection, MissingReadingsRaiseAFaultForTheWholeWindow) {
  FaultSettings st;
  st.baseline = false;
  const auto window = static_cast<std::int64_t>((st.fault_end - st.fault_start) * 1000.0 + 0.5);
  for (const FaultRun& r :
       tendon::experiments::run_fault_runs({"tension_dropout", "tension_dropout_two", "angle_dropout"}, st, false))
    EXPECT_EQ(r.result.fault_ticks, window) << r.result.name;
  // Plausible but wrong readings cannot be told from true ones.
  for (const FaultRun& r :
       tendon::experiments::run_fault_runs({"baseline", "tension_noise", "tension_bias", "tension_stuck"}, st, false))
    EXPECT_EQ(r.result.fault_ticks, 0) << r.result.name;
}

TEST(FaultDetection, OneLostLoadCellChangesTheMotionButKeepsEveryTendonTaut) {
  const FaultSettings st;
  const auto runs = tendon::experiments::run_fault_runs({"baseline", "tension_dropout", "tension_stuck"}, st, false);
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
  tendon::experiments::Setup setup = tendon::experiments::make_setup(st.f_min, st.f_max, st.rule, st.rule_value, false);
  tendon::sim::Plant<3> plant(setup.plant);
  tendon::experiments::preload(plant, setup);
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
  const FaultRun run = tendon::experiments::run_fault_scenario("impact", st);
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
  EXPECT_EQ(tendon::experiments::run_fault_scenario("impact_light", st).result.slack_ms, 0);
  FaultSettings guard_only = st;
  guard_only.floor = false;
  EXPECT_EQ(tendon::experiments::run_fault_scenario("impact_light", guard_only).result.slack_ms, 0);
  FaultSettings floor_only = st;
  floor_only.slack_guard = 0;
  EXPECT_EQ(tendon::experiments::run_fault_scenario("impact_light", floor_only).result.slack_ms, 0);
  FaultSettings plain = guard_only;
  plain.slack_guard = 0;
  const FaultRun run = tendon::experiments::run_fault_scenario("impact_light", plain);
  EXPECT_GT(run.result.slack_ms, 0) << "the law alone now rides it out; docs/faults.md says otherwise";
  EXPECT_GT(oracle_min_tension(0.05, slackest_tendon(run), 1), st.f_min / 2);
}

// The fast plant against the reference integrator where tendons go slack:
// the heavy impact, the light one under the law as written, the table, on
// R2 and on the two-joint finger. The slack intervals must be equal to the
// millisecond (the reports count 1 kHz samples).
TEST(FastPlant, GivesTheReferencesSlackIntervals) {
  for (const char* finger : {"", "two-joint"}) {
    FaultSettings st = *finger ? tendon::experiments::fault_settings(tendon::experiments::load_finger(
                                     std::string(TENDON_SOURCE_DIR "/fingers/examples/") + finger + ".json"))
                               : FaultSettings{};
    st.baseline = false;
    st.floor = false;
    st.slack_guard = 0;
    FaultSettings ref = st;
    ref.plant.kind = tendon::experiments::PlantKind::reference;
    const std::vector<std::string> names = {"impact", "impact_light", "hard_surface"};
    const auto a = tendon::experiments::run_fault_runs(names, st, false);
    const auto b = tendon::experiments::run_fault_runs(names, ref, false);
    ASSERT_EQ(a.size(), b.size());
    double total = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].result.slack_ms, b[i].result.slack_ms) << finger << " " << names[i];
      total += b[i].result.slack_ms;
    }
    EXPECT_GT(total, 0) << finger << ": nothing went slack, nothing was compared";
  }
}

// A finger whose moment arms change with the pose rides out its faults as
// the constant ones do: the controller follows the measured pose through
// the fault hold, the lost load cell, the light impact and a stall.
TEST(FaultsOnThePose, TheControllerFollowsThePoseThroughEachFault) {
  FaultSettings st = tendon::experiments::fault_settings(
      tendon::experiments::load_finger(TENDON_SOURCE_DIR "/fingers/examples/pose-dependent.json"));
  ASSERT_TRUE(st.finger.pose_dependent());
  const std::vector<std::string> names = {"baseline", "tension_dropout", "angle_dropout", "impact_light", "stall_20ms"};
  const auto runs = tendon::experiments::run_fault_runs(names, st, false);
  ASSERT_EQ(runs.size(), names.size());
  for (const auto& run : runs) {
    const auto& r = run.result;
    EXPECT_EQ(r.nonfinite_commands, 0) << r.name;
    EXPECT_GE(r.commanded_min, st.f_min - 1e-9) << r.name;
    EXPECT_LE(r.commanded_max, st.f_max + 1e-9) << r.name;
    EXPECT_TRUE(r.recovered) << r.name;
    EXPECT_LT(r.final_error_deg, 0.5) << r.name;
  }
  EXPECT_GT(runs[2].result.fault_ticks, 0);  // the lost angle reading was a fault: the hold ran on it
}

// ------------------------------------------------------------- late ticks

// A recording wrapper around the joint-space controller: every tick's
// measured interval, as LateTicks passed it.
struct Recording {
  using Inner = tendon::JointSpaceController<3, double>;
  using Input = Inner::Input;
  using Output = Inner::Output;
  using Reference = Inner::Reference;
  using Scalar = double;
  Inner inner;
  std::vector<double> intervals;
  tendon::ControlStatus update(const Input& in, const Reference& ref, Output& out) {
    intervals.push_back(in.interval);
    return inner.update(in, ref, out);
  }
};

struct LoopRig {
  tendon::experiments::Setup setup =
      tendon::experiments::make_setup(8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  tendon::sim::Plant<3> plant{setup.plant};
  Recording ctl{*Recording::Inner::create(setup.tda, setup.joint_config), {}};
  Recording::Input in;
  Recording::Output out;
  Recording::Reference ref;
  LoopRig() {
    tendon::experiments::preload(plant, setup);
    ref.q_d << 0.0, 0.785, 1.571;
  }
};

// With no lateness, LateTicks is run_simulated: the same ticks, the plant
// stepped by exactly one period, bit for bit.
TEST(LateTicks, OnTimeTheyRepeatTheSimulatedLoopBitForBit) {
  LoopRig a, b;
  tendon::sim::LoopConfig lc;
  lc.duration = 0.5;
  tendon::sim::run_simulated(
      a.plant, a.ctl, lc, [&](std::int64_t, double) { return a.ref; },
      [](std::int64_t, double, const auto&, const auto&, const auto&, tendon::ControlStatus) {});
  tendon::sim::LateTicks<tendon::sim::Plant<3>, Recording> clock(1000.0, nullptr);
  tendon::ControlStatus status{};
  for (std::int64_t k = 0; k < 500; ++k) clock.advance(b.plant, b.ctl, b.in, b.ref, b.out, (k + 1) * 1000000, status);
  EXPECT_EQ(clock.ticks(), 500);
  EXPECT_EQ(clock.skipped(), 0);
  EXPECT_EQ(a.plant.state().q, b.plant.state().q);
  EXPECT_EQ(a.plant.state().tension, b.plant.state().tension);
  EXPECT_EQ(a.plant.state().time, b.plant.state().time);
  for (std::size_t k = 1; k < b.ctl.intervals.size(); ++k) ASSERT_EQ(b.ctl.intervals[k], 1e-3) << k;
}

// Late ticks: the controller is told the time since the previous tick; a
// tick that wakes past the next deadline skips it; the plant's clock is
// the loop's.
TEST(LateTicks, TheControllerIsToldTheMeasuredIntervalAndMissedDeadlinesAreSkipped) {
  LoopRig rig;
  // Deadline 3: 300 us late; deadline 10: 2.5 ms late (past deadlines 11
  // and 12, so the next tick is due at 13).
  auto lateness = [](std::int64_t d) -> std::int64_t { return d == 3 ? 300000 : d == 10 ? 2500000 : 0; };
  tendon::sim::LateTicks<tendon::sim::Plant<3>, Recording> clock(1000.0, lateness);
  tendon::ControlStatus status{};
  for (std::int64_t k = 0; k < 20; ++k)
    clock.advance(rig.plant, rig.ctl, rig.in, rig.ref, rig.out, (k + 1) * 1000000, status);
  const std::vector<double> want = {0,    1e-3,   1e-3,   1.3e-3, 0.7e-3, 1e-3, 1e-3, 1e-3, 1e-3,
                                    1e-3, 3.5e-3, 0.5e-3, 1e-3,   1e-3,   1e-3, 1e-3, 1e-3, 1e-3};
  ASSERT_EQ(rig.ctl.intervals.size(), want.size());
  for (std::size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(rig.ctl.intervals[k], want[k], 1e-12) << "tick " << k;
  EXPECT_EQ(clock.skipped(), 2);
  EXPECT_EQ(clock.max_lateness_ns(), 2500000);
  EXPECT_EQ(clock.max_interval_ns(), 3500000);
  EXPECT_NEAR(rig.plant.state().time, 0.020, 1e-12);
}

// The drive's watchdog: a stall longer than the timeout holds every
// actuator from last tick + timeout until the next tick, which lets go.
TEST(LateTicks, TheWatchdogHoldsTheActuatorsThroughAStallAndLetsGoOnTheNextCommand) {
  LoopRig rig;
  auto lateness = [](std::int64_t d) -> std::int64_t { return d == 100 ? 100000000 : 0; };  // 100 ms
  tendon::sim::LateTicks<tendon::sim::Plant<3>, Recording> clock(1000.0, lateness);
  clock.set_watchdog(50000000);  // 50 ms
  tendon::ControlStatus status{};
  Eigen::Vector4d x_trip = Eigen::Vector4d::Zero();
  for (std::int64_t k = 0; k < 300; ++k) {
    clock.advance(rig.plant, rig.ctl, rig.in, rig.ref, rig.out, (k + 1) * 1000000, status);
    // Ticks at 99 ms and then at 200 ms (the one due at 100 ms, 100 ms
    // late); held from 99 + 50 ms until that tick.
    const bool stalled = k >= 100 && k < 200;
    const bool held = k >= 149 && k < 200;
    SCOPED_TRACE(k);
    ASSERT_EQ(clock.watchdog_holding(), held);
    for (bool h : rig.plant.hold()) ASSERT_EQ(h, held);
    if (k == 149) x_trip = rig.plant.state().x;
    if (held) {
      ASSERT_EQ(rig.plant.state().x, x_trip) << "held actuators do not move";
    }
    if (!stalled) {
      ASSERT_EQ(rig.ctl.intervals.size(), static_cast<std::size_t>(k < 100 ? k + 1 : k - 99));
    }
  }
  EXPECT_EQ(clock.watchdog_trips(), 1);
  EXPECT_EQ(clock.max_interval_ns(), 101000000);
  EXPECT_EQ(clock.skipped(), 100);
}

// The hold that follows the motion (tendon::sim::DriveHold): the finger is
// pushed while the watchdog holds. A hold of position lets the tendon the
// finger moves away from go slack; the tension hold reels it in to the
// floor, keeps the taut ones where they are (braked: they do not move)
// and lets go of every actuator on the next command.
TEST(LateTicks, TheTensionHoldReelsInTheTendonTheFingerCoastsAwayFrom) {
  auto run = [](bool tension, double& least, double& at_end, bool& some_braked_still) {
    LoopRig rig;
    auto lateness = [](std::int64_t d) -> std::int64_t { return d == 100 ? 300000000 : 0; };  // 300 ms
    tendon::sim::LateTicks<tendon::sim::Plant<3>, Recording> clock(1000.0, lateness);
    tendon::sim::DriveHold hold;
    if (tension) {
      hold.tension = 8.9;
      hold.stall_voltage = rig.setup.tendon_config.floor.stall_voltage;
      hold.gain = rig.setup.joint_config.safety.lock_gain / rig.setup.model.tendon_stiffness;
    }
    clock.set_watchdog(50000000, hold);  // 50 ms
    tendon::ControlStatus status{};
    least = 1e9;
    some_braked_still = false;
    Eigen::Vector4d x_then = Eigen::Vector4d::Zero();
    tendon::sim::Plant<3>::HoldMask braked_then{};
    for (std::int64_t k = 0; k < 450; ++k) {
      if (k == 160) rig.plant.set_external_torque(Eigen::Vector3d(0.0, 0.2, 0.0));
      clock.advance(rig.plant, rig.ctl, rig.in, rig.ref, rig.out, (k + 1) * 1000000, status);
      SCOPED_TRACE(k);
      ASSERT_EQ(clock.watchdog_holding(), k >= 149 && k < 400);
      if (k == 399) at_end = rig.plant.state().tension.minCoeff();
      if (k >= 150 && k < 400) {
        least = std::min(least, rig.plant.state().tension.minCoeff());
        ASSERT_LE(rig.plant.state().tension.maxCoeff(), 178.0);
        // An actuator braked over two ticks in a row has not moved.
        for (int i = 0; i < 4; ++i) {
          const auto u = static_cast<std::size_t>(i);
          if (braked_then[u] && rig.plant.hold()[u]) {
            ASSERT_EQ(rig.plant.state().x(i), x_then(i)) << "tendon " << i;
            some_braked_still = true;
          }
        }
      }
      braked_then = rig.plant.hold();
      x_then = rig.plant.state().x;
      if (k >= 400) {
        for (bool h : rig.plant.hold()) ASSERT_FALSE(h);
      }
    }
    EXPECT_EQ(clock.watchdog_trips(), 1);
  };
  double least_position = 0, least_tension = 0, end_position = 0, end_tension = 0;
  bool braked_position = false, braked_tension = false;
  run(false, least_position, end_position, braked_position);
  run(true, least_tension, end_tension, braked_tension);
  // Pushed with 0.2 N*m, the finger runs away from tendon 0 faster than any
  // drive reels in; against a hold of position it goes slack and stays
  // below the floor, the tension hold catches it near 3 N and brings it
  // back to the floor, where it holds it.
  EXPECT_LT(least_position, 0.5);
  EXPECT_LT(end_position, 8.9 - 1.0);
  EXPECT_GT(least_tension, 2.5);
  EXPECT_GT(end_tension, 8.9 - 0.5);
  EXPECT_TRUE(braked_position);
  EXPECT_TRUE(braked_tension) << "the taut tendons stay held";
}

// What the late-tick scenarios promise beyond FaultScenario.KeepsItsPromises
// (which holds every scenario, jitter and the stalls among them, to no slack
// and no request outside the limits): under jitter the controller saw the
// intervals the histogram gives; a stall shorter than the watchdog's 50 ms
// runs on the last command; a longer one trips it once. Where a held
// command would overload the tendons (a 1 s stall 50 ms into the step),
// the watchdog keeps them within [f_min, f_max]; without it they go slack
// and pass f_max.
TEST(LateTicks, StallsRunOnTheLastCommandUntilTheWatchdogHolds) {
  FaultSettings st;
  st.baseline = false;
  const auto runs = tendon::experiments::run_fault_runs({"jitter", "stall_20ms", "stall_100ms"}, st, false);
  EXPECT_GT(runs[0].result.max_interval_ms, 2.0) << "the built-in histogram reaches 13.6 ms";
  EXPECT_EQ(runs[0].result.watchdog_trips, 0);
  EXPECT_NEAR(runs[1].result.max_interval_ms, 21.0, 1e-9);
  EXPECT_EQ(runs[1].result.watchdog_trips, 0);
  EXPECT_NEAR(runs[2].result.max_interval_ms, 101.0, 1e-9);
  EXPECT_EQ(runs[2].result.watchdog_trips, 1);

  st.stall_at = 0.05;
  const FaultRun held = tendon::experiments::run_fault_scenario("stall_1000ms", st);
  EXPECT_EQ(held.result.watchdog_trips, 1);
  EXPECT_EQ(held.result.slack_ms, 0);
  EXPECT_LE(held.result.tension_max, st.f_max);
  EXPECT_GE(held.result.tension_min, st.f_min);
  st.watchdog = 0;
  const FaultRun ran_on = tendon::experiments::run_fault_scenario("stall_1000ms", st);
  EXPECT_EQ(ran_on.result.watchdog_trips, 0);
  EXPECT_GT(ran_on.result.slack_ms, 100);
  EXPECT_GT(ran_on.result.tension_max, st.f_max);
}

// With two load cells lost the tension loop cannot run; releasing the
// actuators lets the preload back-drive them and the tendons go slack,
// locking them keeps the tensions.
TEST(FaultHold, TheActuatorLockKeepsTwoLostLoadCellsTaut) {
  FaultSettings st;
  st.baseline = false;
  EXPECT_EQ(tendon::experiments::run_fault_scenario("tension_dropout_two", st).result.slack_ms, 0);
  st.lock_pole = 0;
  EXPECT_GT(tendon::experiments::run_fault_scenario("tension_dropout_two", st).result.slack_ms, 100);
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

tendon::experiments::FingerSpec example_finger(const std::string& name) {
  return tendon::experiments::load_finger(TENDON_SOURCE_DIR "/fingers/examples/" + name + ".json");
}

TEST_P(FaultsOnAFile, KeepsTheFingerIndependentPromises) {
  const FaultSettings st = tendon::experiments::fault_settings(example_finger(GetParam()));
  const auto names = tendon::experiments::fault_scenario_names();
  const std::vector<FaultRun> runs = tendon::experiments::run_fault_runs(names, st, true);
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
