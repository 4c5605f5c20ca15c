#pragma once
// Pieces shared by the tension distribution subcommands (tda, tda-grid).

#include <map>
#include <string>

#include <tendon/status.hpp>
#include <tendon/tda_types.hpp>

namespace tendon_cli {

/// The names --algorithm accepts (to_string(), checked by CLI11) and their algorithms.
std::map<std::string, tendon::Algorithm> algorithms();

/// One line naming the rule that limits broke; for (15) it also gives the
/// smallest f_max the map allows at this f_min.
std::string describe_limits_fault(tendon::LimitsStatus status, double f_min, double f_max, double w_ratio);

}  // namespace tendon_cli
