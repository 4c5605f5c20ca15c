// Command-line options more than one subcommand shares.
#include "commands.hpp"
#include "common.hpp"

namespace tendon_cli {

void add_map_options(CLI::App& cmd, MapOptions& opts) {
  auto* f = cmd.add_option("--finger", opts.finger,
                           "r2-index (the Robonaut 2 index finger, (18); the default) or a finger file (JSON; "
                           "tendon-sim finger --template N writes one)");
  auto* m = cmd.add_option("--map", opts.file,
                           "CSV file of R: N rows of N+1 signed pulley radii in metres, '#' starts a comment");
  f->excludes(m);
  m->excludes(f);
}

std::map<std::string, Law> laws() {
  std::map<std::string, Law> m;
  for (Law l : {Law::joint_space, Law::tendon_space}) m[law_name(l)] = l;
  return m;
}

std::map<std::string, GainRule> gain_rules() {
  std::map<std::string, GainRule> m;
  for (GainRule r : {GainRule::fastest_pole, GainRule::tension_gain, GainRule::every_joint_pole}) m[rule_name(r)] = r;
  return m;
}

void add_plant_option(CLI::App& cmd, tendon::sim::PlantIntegrator& plant) {
  std::map<std::string, tendon::sim::PlantIntegrator> m;
  for (auto p : {tendon::sim::PlantIntegrator::fast, tendon::sim::PlantIntegrator::reference})
    m[tendon::sim::to_string(p)] = p;
  cmd.add_option("--plant", plant,
                 "The simulated finger's integrator: native (exact where the plant is linear, Runge-Kutta "
                 "elsewhere; the default) or reference (Runge-Kutta sub-steps of 25 us throughout, about 30 "
                 "times slower; the same physics)")
      ->transform(CLI::CheckedTransformer(m))
      ->default_str("native");
}

}  // namespace tendon_cli
