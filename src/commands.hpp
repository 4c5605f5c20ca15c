#pragma once
// The subcommands of tendon-sim. Each adds itself to the app; its callback
// sets exit_code, and throws UsageError for bad input (exit status 2).

#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "analysis.hpp"

namespace tendon_cli {
/// The --gain-rule names (rule_name()) and their rules.
std::map<std::string, GainRule> gain_rules();

void add_map_command(CLI::App& app, int& exit_code);
void add_experiment_commands(CLI::App& app, int& exit_code);
void add_plant_command(CLI::App& app, int& exit_code);
void add_tda_command(CLI::App& app, int& exit_code);
void add_tda_grid_command(CLI::App& app, int& exit_code);
void add_faults_command(CLI::App& app, int& exit_code);
}  // namespace tendon_cli
