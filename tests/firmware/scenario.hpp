#pragma once
/// \file
/// The fixed scenario of the firmware self-test on the R2 index finger: its
/// map, the tension distribution (all three algorithms) on a fixed set of
/// torques, and a few control ticks. The host generator and the target both
/// run run_scenario() and hand every result to an observer: the host's
/// writes the values into a header, the target's checks invariants and
/// compares with that header. Host and target code; no I/O, no heap.

#include <limits>

#include <tendon/tendon.hpp>

#include "control_loop.hpp"
#include "values.hpp"

namespace fw {

inline constexpr tendon::Algorithm kAlgorithms[3] = {tendon::Algorithm::exact, tendon::Algorithm::paper,
                                                     tendon::Algorithm::simplex};

/// Desired torques tau* [N·m] (yaw, proximal, medial): zero, inside the
/// feasible set, outside it (scaled) in several directions, cases that take
/// Algorithm 2 two and three iterations, and invalid input (NaN, infinity,
/// and a torque so large that R^+ tau* overflows in float). Stored as float
/// so that both scalars read the same numbers.
inline constexpr int kTorqueCases = 14;
inline constexpr float kTorques[kTorqueCases][3] = {
    {0.0f, 0.0f, 0.0f},
    {0.05f, 0.20f, -0.03f},
    {-0.10f, 0.35f, 0.15f},
    {0.20f, -0.25f, 0.30f},
    {0.0f, 1.00f, 0.0f},
    {0.0f, 3.00f, 0.0f},
    {-1.20f, 0.40f, 0.0f},
    {0.30f, 0.90f, -0.70f},
    {0.60f, -1.50f, 0.80f},
    {-0.45f, -0.60f, 1.10f},
    {5.0f, 11.0f, -5.5f},
    {std::numeric_limits<float>::quiet_NaN(), 0.1f, 0.1f},
    {0.1f, std::numeric_limits<float>::infinity(), 0.1f},
    {3.0e36f, -3.0e36f, 3.0e36f},
};

/// Torque case k in Scalar S.
template <class S>
typename tendon::TendonMap<3, S>::JointVector torque_case(int k) noexcept {
  typename tendon::TendonMap<3, S>::JointVector tau;
  tau << S(kTorques[k][0]), S(kTorques[k][1]), S(kTorques[k][2]);
  return tau;
}

/// Control ticks of the scenario: the sensor log twice over, so that the
/// integrator and the fault hold carry state across its wrap.
inline constexpr int kScenarioTicks = 2 * kSensorSamples;

/// Runs the scenario in Scalar S and reports to `observer`:
///   observer.map(map)
///   observer.tda(algorithm_index, case_index, tda, tau, result, status)
///   observer.tick(tick_index, step, loop, out, status): step() runs the
///     tick (the observer calls it exactly once), which writes out and status

/// Returns false if a configuration step was refused (then the observer saw
/// only what came before).
template <class S, class Observer>
bool run_scenario(Observer& observer) {
  const auto map = tendon::presets::r2_index<S>();
  if (!map) return false;
  observer.map(*map);

  for (int a = 0; a < 3; ++a) {
    const auto tda = tendon::TensionDistribution<3, S>::create(*map, r2_limits<S>(), {kAlgorithms[a]});
    if (!tda) return false;
    for (int k = 0; k < kTorqueCases; ++k) {
      const auto tau = torque_case<S>(k);
      tendon::TdaResult<3, S> result;
      const tendon::SolveStatus status = tda->solve(tau, result);
      observer.tda(a, k, *tda, tau, result, status);
    }
  }

  ControlLoop<S> loop;
  if (!loop.init()) return false;
  for (int k = 0; k < kScenarioTicks; ++k) {
    typename ControlLoop<S>::Output out;
    tendon::ControlStatus status = tendon::ControlStatus::reference_fault;
    auto step = [&loop, &out, &status] { status = loop.tick(out); };
    observer.tick(k, step, loop, out, status);
  }
  return true;
}

}  // namespace fw
