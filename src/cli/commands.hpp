#pragma once
// The subcommands of tendon-sim. Each adds itself to the app; its callback
// sets exit_code, and throws UsageError (or lets the experiments library's
// Error through) for bad input: main() prints it as one line, exit status 2.

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <Eigen/Core>

#include <tendon/sim/plant_config.hpp>

#include "tendon/experiments/analysis.hpp"
#include "tendon/experiments/finger.hpp"
#include "tendon/experiments/plants.hpp"

namespace tendon_cli {
// The program is a client of the experiments library and speaks its names.
using namespace tendon::experiments;  // NOLINT(google-build-using-namespace): the program's private header

/// A bad option or argument: printed as one line on stderr, exit status 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// --finger NAME | --map FILE, mutually exclusive; --finger r2-index by
/// default (add_map_options() adds the flags).
struct MapOptions {
  std::string finger;
  std::string file;
};

/// UsageError "<path>: exists; not overwritten" unless `force` or no file is there.
void refuse_overwrite(const std::string& path, bool force);
/// Writes `text` to a new file `path` (refuse_overwrite() first); UsageError if it cannot.
void write_new_file(const std::string& path, const std::string& text, bool force);

/// Loads --finger (a name or a file) and says on stderr what it took.
FingerSpec finger_of(const std::string& name_or_path);
/// Angles [rad] as "(a, b, ...)" in degrees.
std::string degrees(const Eigen::VectorXd& q);

/// Progress of a long run on stderr, from its first report after
/// `quiet` seconds of wall time (runs shorter than that print nothing):
/// a bar redrawn in place with the time left on a terminal, a line every
/// tenth otherwise. Call it as progress(done, total) in any unit.
class ProgressLine {
 public:
  explicit ProgressLine(std::string label, std::string unit, double quiet = 2.0);
  ~ProgressLine();
  ProgressLine(const ProgressLine&) = delete;
  ProgressLine& operator=(const ProgressLine&) = delete;
  void operator()(double done, double total);

 private:
  std::string label_, unit_;
  double quiet_;
  bool tty_, shown_ = false;
  int tenth_ = -1;
  double start_;
};

/// Adds --finger NAME|FILE to a subcommand; `uses` says what of the file
/// the command takes beyond the finger (empty: nothing more).
CLI::Option* add_finger_option(CLI::App& cmd, std::string& finger, const std::string& uses = "");
/// Adds --controller joint|tendon to a subcommand.
CLI::Option* add_law_option(CLI::App& cmd, std::string& law);
/// Adds --finger NAME | --map FILE (mutually exclusive) to a subcommand.
void add_map_options(CLI::App& cmd, MapOptions& opts);
/// The --gain-rule names (rule_name()) and their rules.
std::map<std::string, GainRule> gain_rules();
/// The --controller names (law_name()) and their laws.
std::map<std::string, Law> laws();
/// Adds --plant native|reference|mujoco|mujoco-serial and --mujoco-timestep
/// to a subcommand.
void add_plant_option(CLI::App& cmd, PlantChoice& plant);
/// Adds --mjcf FILE, --mjcf-joints, --mjcf-motors, --mjcf-tendons (a user's
/// MuJoCo model bound by names).
void add_mjcf_options(CLI::App& cmd, MjcfBinding& b);

/// The names of a name -> value map, for CLI::IsMember.
template <class T>
std::vector<std::string> names_of(const std::map<std::string, T>& m) {
  std::vector<std::string> v;
  for (const auto& kv : m) v.push_back(kv.first);
  return v;
}

void add_map_command(CLI::App& app, int& exit_code);
void add_workspace_command(CLI::App& app, int& exit_code);
void add_experiment_commands(CLI::App& app, int& exit_code);
void add_plant_command(CLI::App& app, int& exit_code);
void add_tda_command(CLI::App& app, int& exit_code);
void add_tda_grid_command(CLI::App& app, int& exit_code);
void add_faults_command(CLI::App& app, int& exit_code);
void add_campaign_command(CLI::App& app, int& exit_code);
void add_finger_commands(CLI::App& app, int& exit_code);
void add_identify_command(CLI::App& app, int& exit_code);
void add_excite_command(CLI::App& app, int& exit_code);
}  // namespace tendon_cli
