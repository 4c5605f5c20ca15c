#pragma once
// The subcommands of tendon-sim. Each adds itself to the app; its callback
// sets exit_code, and throws UsageError for bad input (exit status 2).

#include <CLI/CLI.hpp>

namespace tendon_cli {
void add_map_command(CLI::App& app, int& exit_code);
void add_experiment_commands(CLI::App& app, int& exit_code);
void add_plant_command(CLI::App& app, int& exit_code);
void add_tda_command(CLI::App& app, int& exit_code);
void add_tda_grid_command(CLI::App& app, int& exit_code);
void add_faults_command(CLI::App& app, int& exit_code);
}  // namespace tendon_cli
