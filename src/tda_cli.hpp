#pragma once
// Pieces shared by the tension distribution subcommands (tda, tda-grid).

#include <map>
#include <string>

#include <tendon/tension_distribution.hpp>

#include "common.hpp"

namespace tendon_cli {

/// The names --algorithm accepts (to_string(), checked by CLI11) and their algorithms.
std::map<std::string, tendon::Algorithm> algorithms();

/// One line naming the rule that limits broke; for (15) it also gives the
/// smallest f_max the map allows at this f_min.
std::string describe_limits_fault(tendon::LimitsStatus status, double f_min, double f_max, double w_ratio);

/// Validates the limits against the map; throws UsageError (exit 2) naming the rule.
template <class Map>
void require_limits(const Map& map, double f_min, double f_max) {
  using S = typename Map::scalar_type;
  const tendon::LimitsStatus st = tendon::check_limits(map, tendon::TensionLimits<S>{S(f_min), S(f_max)});
  if (st != tendon::LimitsStatus::ok)
    throw UsageError(describe_limits_fault(st, f_min, f_max, static_cast<double>(map.w_ratio())));
}

}  // namespace tendon_cli
