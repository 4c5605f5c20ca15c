#pragma once
// The plots of tendon-sim: the plotting script travels inside the program.

#include <string>
#include <vector>

namespace tendon_cli {

/// Runs the plotting script with /usr/bin/python3 (matplotlib); returns
/// false with a note on stderr when it cannot.
bool plot(const std::vector<std::string>& args);

}  // namespace tendon_cli
