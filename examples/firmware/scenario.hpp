#pragma once
/// \file
/// The fixed scenario of the firmware self-test: the R2 index finger map,
/// and what is computed from it. The host generator and the target both run
/// run_scenario() and hand every result to an observer: the host's writes
/// the values into a header, the target's checks invariants and compares
/// with that header. Host and target code; no I/O, no heap.

#include <tendon/tendon.hpp>

#include "values.hpp"

namespace fw {

/// Runs the scenario in Scalar S and reports to `observer`:
///   observer.map(map)
/// Returns false if a configuration step was refused (then the observer saw
/// only what came before).
template <class S, class Observer>
bool run_scenario(Observer& observer) {
  const auto map = tendon::presets::r2_index<S>();
  if (!map) return false;
  observer.map(*map);
  return true;
}

}  // namespace fw
