#include "tendon/experiments/experiments.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/csv.hpp"
#include "experiment_joints.hpp"  // generated

namespace tendon::experiments {

Setup make_setup(double f_min, double f_max, GainRule rule, double rule_value, bool ideal_sensors) {
  return make_setup<3>(builtin_finger(), f_min, f_max, rule, rule_value, ideal_sensors);
}

void resolve_step_settings(StepSettings& st, const std::string& command) {
  const FingerSpec& f = st.finger;
  const int n = f.n();
  if (st.target.size() == 0) st.target = f.step_deg * (M_PI / 180.0);
  if (st.target.size() != n)
    throw Error(command + ": " + std::to_string(st.target.size()) + " target angles for " + std::to_string(n) +
                " joints");
  if (st.f_min < 0.0) st.f_min = f.f_min;
  if (st.f_max < 0.0) st.f_max = f.f_max;
}

StepRun run_step(const StepSettings& settings) {
  StepSettings st = settings;
  const FingerSpec& f = st.finger;
  const int n = f.n();
  resolve_step_settings(st, "step");
  if (st.realtime) require_constant_arms(f, "step --realtime");
  return with_joints(n, [&](auto k) -> StepRun {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_step_n<kN>(st);
    } else {
      throw Error("step: '" + f.name + "' has " + std::to_string(kN) + " joints; this build compiles the step for " +
                  kExperimentJointList + " joints only (CMake option TENDON_EXPERIMENT_JOINTS)");
    }
  });
}

HandRun run_hand(const HandSettings& settings) {
  if (settings.fingers.empty()) throw Error("hand: no fingers");
  std::vector<std::unique_ptr<HandFinger>> fingers;
  const StepSettings& first = settings.fingers.front();
  for (StepSettings st : settings.fingers) {
    if (st.rate_hz != first.rate_hz || st.duration != first.duration)
      throw Error("hand: every finger runs at one rate for one duration (" + st.finger.name + ": " +
                  std::to_string(st.rate_hz) + " Hz, " + std::to_string(st.duration) + " s)");
    if (st.realtime) throw Error("hand: runs in simulated time only");
    resolve_step_settings(st, "hand");
    st.progress = nullptr;
    const int n = st.finger.n();
    fingers.push_back(with_joints(n, [&](auto k) -> std::unique_ptr<HandFinger> {
      constexpr int kN = decltype(k)::value;
      if constexpr (kExperimentJoints[kN]) {
        return hand_finger_n<kN>(st);
      } else {
        throw Error("hand: '" + st.finger.name + "' has " + std::to_string(kN) +
                    " joints; this build compiles the step for " + kExperimentJointList + " joints only");
      }
    }));
  }
  HandRun run;
  run.ticks = fingers.front()->ticks();
  run.fault_ticks.assign(fingers.size(), 0);
  std::vector<double> cost(static_cast<std::size_t>(run.ticks));
  for (std::int64_t k = 0; k < run.ticks; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      const tendon::ControlStatus st = fingers[i]->tick(k);
      if (st != tendon::ControlStatus::ok && st != tendon::ControlStatus::scaled) ++run.fault_ticks[i];
    }
    cost[static_cast<std::size_t>(k)] =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    if (settings.progress && k % 100 == 0) settings.progress(static_cast<double>(k) / first.rate_hz, first.duration);
  }
  for (auto& f : fingers) run.fingers.push_back(f->finish());
  if (!cost.empty()) {
    run.tick_max_us = *std::max_element(cost.begin(), cost.end());
    std::nth_element(cost.begin(), cost.begin() + static_cast<std::ptrdiff_t>(cost.size() / 2), cost.end());
    run.tick_p50_us = cost[cost.size() / 2];
  }
  return run;
}

void write_step_csv(const StepRun& run, const std::string& path) {
  const int n = static_cast<int>(run.settings.target.size());
  CsvWriter csv(path, 9);
  csv.row("t", indexed("q", n), indexed("qref", n), indexed("f", n + 1), indexed("u", n + 1), "alpha",
          indexed("x", n + 1));
  for (const StepRow& r : run.rows) csv.row(r.t, r.q, r.q_ref, r.f, r.u, r.alpha, r.x);
}

RampRun run_torque_ramp(const RampSettings& settings) {
  RampSettings st = settings;
  const FingerSpec& f = st.finger;
  const RampSpec& spec = f.torque_ramp;
  const int n = f.n();
  if (st.joint < 0 && !spec.joint.empty())
    st.joint = static_cast<int>(std::find(f.joints.begin(), f.joints.end(), spec.joint) - f.joints.begin());
  if (st.joint < 0) {
    // The joint that presses hardest into the surface per radian.
    Eigen::Index j = 0;
    f.surface_normal.cwiseAbs().maxCoeff(&j);
    st.joint = static_cast<int>(j);
  }
  if (st.joint >= n)
    throw Error("torque-ramp: joint " + std::to_string(st.joint) + " of a finger with " + std::to_string(n) +
                " joints");
  if (st.peak < 0.0) st.peak = spec.peak;  // still negative: run_torque_ramp_n derives it
  if (st.f_min < 0.0) st.f_min = spec.f_min < 0.0 ? f.f_min : spec.f_min;
  if (st.f_max < 0.0) st.f_max = spec.f_max < 0.0 ? f.f_max : spec.f_max;
  if (st.kd < 0.0) st.kd = f.gains.explicit_gains ? f.gains.joint_kd : f.gains.given ? f.gains.kd : 0.0;
  return with_joints(n, [&](auto k) -> RampRun {
    constexpr int kN = decltype(k)::value;
    if constexpr (kExperimentJoints[kN]) {
      return run_torque_ramp_n<kN>(st);
    } else {
      throw Error("torque-ramp: '" + f.name + "' has " + std::to_string(kN) +
                  " joints; this build compiles the experiments for " + kExperimentJointList +
                  " joints only (CMake option TENDON_EXPERIMENT_JOINTS)");
    }
  });
}

void write_ramp_csv(const RampRun& run, const std::string& path) {
  const int n = run.settings.finger.n();
  CsvWriter csv(path, 9);
  csv.row("t", indexed("tauref", n), indexed("tau", n), indexed("f", n + 1), "alpha", indexed("fd", n + 1),
          indexed("ffinger", n + 1), indexed("x", n + 1), indexed("q", n), indexed("ftrue", n + 1));
  for (const RampRow& r : run.rows) csv.row(r.t, r.tau_ref, r.tau, r.f, r.alpha, r.f_d, r.f_finger, r.x, r.q, r.f_true);
}

PlantComparison compare_plants(const StepSettings& s, const std::function<void(PlantKind)>& on_plant) {
  if (!have_mujoco()) throw Error(without_mujoco("the plant comparison"));
  PlantComparison c;
  const PlantKind kinds[] = {PlantKind::native, PlantKind::mujoco, PlantKind::mujoco_serial};
  for (std::size_t i = 0; i < 3; ++i) {
    const PlantKind k = kinds[i];
    if (on_plant) on_plant(k);
    StepSettings st = s;
    st.plant.kind = k;
    if (s.progress)  // the three runs as one
      st.progress = [&s, i](double done, double total) {
        s.progress(static_cast<double>(i) * total + done, 3.0 * total);
      };
    PlantComparisonRow row;
    row.run = run_step(st);
    if (!c.plants.empty()) {
      const std::vector<StepRow>& native = c.plants.front().run.rows;
      const std::vector<StepRow>& rows = row.run.rows;
      for (std::size_t t = 0; t < std::min(rows.size(), native.size()); ++t) {
        row.max_angle_diff_deg =
            std::max(row.max_angle_diff_deg, (rows[t].q - native[t].q).cwiseAbs().maxCoeff() * 180.0 / M_PI);
        row.max_tension_diff_N = std::max(row.max_tension_diff_N, (rows[t].f - native[t].f).cwiseAbs().maxCoeff());
      }
    }
    c.plants.push_back(std::move(row));
  }
  return c;
}

}  // namespace tendon::experiments
