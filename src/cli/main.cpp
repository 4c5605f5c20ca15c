// tendon-sim: the experiments and tools of the tendon library.
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "tendon-sim: tension distribution and torque control of n+1 tendon-driven fingers\n"
      "(after Abdallah, Platt and Wampler, IJRR 2013). Units are SI: m, N, N*m, rad, s, V."};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print the help of every subcommand");
  int exit_code = 0;
  tendon_cli::add_map_command(app, exit_code);
  tendon_cli::add_workspace_command(app, exit_code);
  tendon_cli::add_experiment_commands(app, exit_code);
  tendon_cli::add_plant_command(app, exit_code);
  tendon_cli::add_tda_command(app, exit_code);
  tendon_cli::add_tda_grid_command(app, exit_code);
  tendon_cli::add_faults_command(app, exit_code);
  tendon_cli::add_campaign_command(app, exit_code);
  tendon_cli::add_finger_commands(app, exit_code);
  tendon_cli::add_excite_command(app, exit_code);
  tendon_cli::add_identify_command(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "tendon-sim: " << e.what() << " (try --help)\n";
    return 2;
  } catch (const tendon_cli::UsageError& e) {
    std::cerr << "tendon-sim: " << e.what() << "\n";
    return 2;
  } catch (const tendon::experiments::Error& e) {
    std::cerr << "tendon-sim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tendon-sim: internal error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
