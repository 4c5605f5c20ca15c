#include "plot.hpp"

#include <cstdio>
#include <iostream>

#include "plot_script.hpp"

namespace tendon_cli {

bool plot(const std::vector<std::string>& args) {
  std::string cmd = "/usr/bin/python3 - 2>&1";
  for (const std::string& a : args) cmd += " '" + a + "'";
  // The script comes in on stdin, so the program needs no installed files.
  std::FILE* py = popen(cmd.c_str(), "w");
  if (py == nullptr) {
    std::cerr << "tendon-sim: cannot start /usr/bin/python3; no plots\n";
    return false;
  }
  std::fputs(kPlotScript, py);
  const int rc = pclose(py);
  if (rc != 0) {
    std::cerr << "tendon-sim: plotting failed (is python3-matplotlib installed? scripts/setup.sh installs it); "
                 "the CSV files are written\n";
    return false;
  }
  return true;
}

}  // namespace tendon_cli
