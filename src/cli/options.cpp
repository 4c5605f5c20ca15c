// Command-line options more than one subcommand shares, and the progress line.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <utility>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"

namespace tendon_cli {

namespace {
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
}  // namespace

ProgressLine::ProgressLine(std::string label, std::string unit, double quiet)
    : label_(std::move(label)), unit_(std::move(unit)), quiet_(quiet), tty_(isatty(2) != 0), start_(now_s()) {}

ProgressLine::~ProgressLine() {
  if (shown_ && tty_) std::fprintf(stderr, "\n");
}

void ProgressLine::operator()(double done, double total) {
  const double s = now_s() - start_;
  if (s < quiet_ || !(total > 0.0)) return;
  const double frac = std::clamp(done / total, 0.0, 1.0);
  const double left = frac > 0.0 ? s * (1.0 - frac) / frac : 0.0;
  if (tty_) {
    const int width = 30, filled = static_cast<int>(width * frac);
    std::fprintf(stderr, "\r  %s [%s%s] %.4g/%.4g %s, %.1f s, about %.0f s left  ", label_.c_str(),
                 std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total, unit_.c_str(), s,
                 left);
    shown_ = true;
  } else if (static_cast<int>(10.0 * frac) > tenth_) {
    tenth_ = static_cast<int>(10.0 * frac);
    std::fprintf(stderr, "  %s: %.4g/%.4g %s, %.1f s, about %.0f s left\n", label_.c_str(), done, total, unit_.c_str(),
                 s, left);
  }
}

void add_map_options(CLI::App& cmd, MapOptions& opts) {
  auto* f = cmd.add_option("--finger", opts.finger,
                           "r2-index (the Robonaut 2 index finger, (18); the default) or a finger file (JSON; "
                           "tendon-sim finger --template N writes one)");
  auto* m = cmd.add_option("--map", opts.file,
                           "CSV file of R: N rows of N+1 signed pulley radii in metres, '#' starts a comment");
  f->excludes(m);
  m->excludes(f);
}

CLI::Option* add_finger_option(CLI::App& cmd, std::string& finger, const std::string& uses) {
  return cmd
      .add_option("--finger", finger,
                  "r2-index (the default, built in) or a finger file (tendon-sim finger --help)" +
                      (uses.empty() ? std::string() : "; " + uses))
      ->capture_default_str();
}

CLI::Option* add_law_option(CLI::App& cmd, std::string& law) {
  return cmd.add_option("--controller", law, "Control law: joint (30) or tendon (20)(21)")
      ->check(CLI::IsMember(names_of(laws())))
      ->capture_default_str();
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

void add_plant_option(CLI::App& cmd, PlantChoice& plant) {
  std::map<std::string, PlantKind> m;
  for (auto p : {PlantKind::native, PlantKind::reference, PlantKind::mujoco, PlantKind::mujoco_serial})
    m[plant_kind_name(p)] = p;
  cmd.add_option("--plant", plant.kind,
                 "The simulated finger: native (the project's plant, exact where it is linear, Runge-Kutta "
                 "elsewhere; the default), reference (the same physics in Runge-Kutta sub-steps of 25 us, about "
                 "30 times slower), mujoco (MuJoCo integrating the native plant's twin: independent hinges of "
                 "the same inertia) or mujoco-serial (MuJoCo, the finger as a serial chain of links whose "
                 "inertia depends on the pose; the finger file's link_mass, link_length, link_axis)" +
                     std::string(have_mujoco() ? "" : "; this build has no MuJoCo"))
      ->transform(CLI::CheckedTransformer(m))
      ->default_str("native");
  cmd.add_option("--mujoco-timestep", plant.timestep,
                 "MuJoCo's step [s]; a controller period is split into equal steps no longer than this (RK4 for "
                 "the generated models, at most 0.1 ms near a joint limit or the surface; with --mjcf the model's "
                 "own integrator)")
      ->check(CLI::Range(1e-6, 0.1))
      ->default_str("0.001, or the --mjcf model's own");
}

void add_mjcf_options(CLI::App& cmd, MjcfBinding& b) {
  auto* f = cmd.add_option("--mjcf", b.file,
                           "Your own MuJoCo model (MJCF) to run the controllers on, bound by the names below "
                           "(docs/mujoco.md)")
                ->check(CLI::ExistingFile);
  cmd.add_option("--mjcf-joints", b.joints, "Its finger hinges, in order (J1,J2,...)")->delimiter(',')->needs(f);
  cmd.add_option("--mjcf-motors", b.motors, "Its motor sliders, one per tendon, in order (M1,...,Mn+1)")
      ->delimiter(',')
      ->needs(f);
  cmd.add_option("--mjcf-tendons", b.tendons,
                 "Its fixed tendons, in order (T1,...,Tn+1): tendon i's length is x_i - (R^T q)_i, coefficient 1 "
                 "on motor slider i and -R_ji on joint j; its stiffness and damping are the pull-only spring's")
      ->delimiter(',')
      ->needs(f);
}

void refuse_overwrite(const std::string& path, bool force) {
  if (!force && std::ifstream(path)) throw UsageError(path + ": exists; not overwritten (--force overwrites it)");
}

void write_new_file(const std::string& path, const std::string& text, bool force) {
  refuse_overwrite(path, force);
  std::ofstream out(path);
  if (!out) throw UsageError(path + ": cannot write");
  out << text;
  if (!out) throw UsageError(path + ": write failed");
}

}  // namespace tendon_cli
