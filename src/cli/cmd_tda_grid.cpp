// tendon-sim tda-grid: the numerical study of section 5.2. Every torque of
// a regular grid (by default [-50, 100] in-lb in steps of 1 in-lb on each
// joint of the R2 index finger: 151^3 = 3,442,951 points) through the paper
// algorithm with caps 1-4 and through the exact solver.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "json.hpp"
#include "tendon/experiments/shapes.hpp"

namespace tendon_cli {

namespace {

constexpr double kNmPerInLb = 0.1129848;  // 1 in-lb = 0.1129848 N·m
constexpr double kMaxPoints = 2e9;

struct GridArgs {
  MapOptions map;
  double f_min = 8.9;
  double f_max = 178.0;
  double from = -50.0;
  double to = 100.0;
  double step = 1.0;
  std::string unit = "in-lb";
  double tolerance = 1e-9;  // [N] a tension beyond a limit by more than this counts as outside
  bool json = false;
};

int run_tda_grid(const GridArgs& args, const MapSource& src) {
  require_map_and_limits(src, args.f_min, args.f_max);
  const int N = src.n();
  if (!(args.step > 0.0) || !std::isfinite(args.step)) throw UsageError("--step must be a positive number");
  if (!(args.tolerance >= 0.0) || !std::isfinite(args.tolerance)) throw UsageError("--tolerance must be >= 0 N");
  if (!std::isfinite(args.from) || !std::isfinite(args.to) || args.to < args.from)
    throw UsageError("--from and --to must be finite with --from <= --to");
  const double unit = args.unit == "in-lb" ? kNmPerInLb : 1.0;
  // Grid values from the integer index, so that no rounding accumulates.
  const long long k = static_cast<long long>(std::floor((args.to - args.from) / args.step + 1e-9)) + 1;
  const double points_d = std::pow(static_cast<double>(k), N);
  if (points_d > kMaxPoints) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "the grid has %.3g points (%lld per joint, %d joints); at most %.0e allowed",
                  points_d, k, N, kMaxPoints);
    throw UsageError(buf);
  }
  std::vector<double> values;
  for (long long i = 0; i < k; ++i) values.push_back((args.from + static_cast<double>(i) * args.step) * unit);
  const long long points = static_cast<long long>(points_d + 0.5);
  const bool tty = isatty(2) != 0;

  std::vector<GridStats> runs;
  for (int cap = 1; cap <= 4; ++cap)
    runs.push_back(run_grid(src, args.f_min, args.f_max, {tendon::Algorithm::paper, cap}, values, points,
                            args.tolerance, "paper, cap " + std::to_string(cap), tty));
  runs.push_back(
      run_grid(src, args.f_min, args.f_max, {tendon::Algorithm::exact}, values, points, args.tolerance, "exact", tty));

  if (args.json) {
    nlohmann::json j;
    j["points"] = points;
    j["source"] = src.name;
    j["f_min"] = args.f_min;
    j["f_max"] = args.f_max;
    j["grid"] = {{"from", args.from}, {"to", args.to},  {"step", args.step},
                 {"unit", args.unit}, {"per_joint", k}, {"joints", N}};
    j["outside_tolerance"] = args.tolerance;
    j["runs"] = nlohmann::json::array();
    for (const GridStats& s : runs) {
      nlohmann::json r;
      r["algorithm"] = s.algorithm;
      if (s.cap > 0) {
        r["max_iterations"] = s.cap;
      } else {
        r["max_iterations"] = nullptr;
      }
      r["outside_fraction"] = static_cast<double>(s.outside) / static_cast<double>(s.points);
      r["outside_points"] = s.outside;
      r["max_tension"] = s.max_tension;
      r["min_tension"] = s.min_tension;
      r["scaled_fraction"] = static_cast<double>(s.scaled) / static_cast<double>(s.points);
      r["mean_iterations"] = static_cast<double>(s.iterations) / static_cast<double>(s.points);
      r["max_iterations_used"] = s.max_iterations_used;
      r["seconds"] = s.seconds;
      j["runs"].push_back(r);
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  char buf[300];
  std::snprintf(buf, sizeof buf,
                "tension distribution over a torque grid: map '%s' (%d joints), f_min = %g N, f_max = %g N\n"
                "torques [%g, %g] %s in steps of %g %s on each joint: %lld points\n"
                "(outside: a tension beyond a limit by more than %g N)\n\n",
                src.name.c_str(), N, args.f_min, args.f_max, args.from, args.to, args.unit.c_str(), args.step,
                args.unit.c_str(), points, args.tolerance);
  std::cout << buf;
  std::snprintf(buf, sizeof buf, "%-9s %4s %12s %11s %11s %10s %8s %7s %9s\n", "algorithm", "cap", "outside[%]",
                "max f [N]", "min f [N]", "scaled[%]", "mean it", "max it", "seconds");
  std::cout << buf;
  for (const GridStats& s : runs) {
    const std::string cap = s.cap > 0 ? std::to_string(s.cap) : "-";
    std::snprintf(buf, sizeof buf, "%-9s %4s %12.5f %11.3f %11.3f %10.4f %8.4f %7d %9.3f\n", s.algorithm.c_str(),
                  cap.c_str(), 100.0 * static_cast<double>(s.outside) / static_cast<double>(s.points), s.max_tension,
                  s.min_tension, 100.0 * static_cast<double>(s.scaled) / static_cast<double>(s.points),
                  static_cast<double>(s.iterations) / static_cast<double>(s.points), s.max_iterations_used, s.seconds);
    std::cout << buf;
  }
  return 0;
}

}  // namespace

void add_tda_grid_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<GridArgs>();
  auto* cmd = app.add_subcommand(
      "tda-grid",
      "The study of section 5.2: every torque of a grid through the paper algorithm (caps 1-4) and the exact\n"
      "solver; reports the fraction of points outside the limits, extreme tensions, the fraction scaled\n"
      "(alpha < 1), iterations and run time. Defaults are the paper's (R2 index finger, 8.9 N, 178 N,\n"
      "[-50, 100] in-lb in steps of 1 in-lb). Progress goes to stderr.");
  add_map_options(*cmd, args->map);
  cmd->add_option("--fmin", args->f_min, "Lower tension limit f_min [N] (default 8.9)");
  cmd->add_option("--fmax", args->f_max, "Upper tension limit f_max [N] (default 178)");
  cmd->add_option("--from", args->from, "Lowest torque on each joint, in --unit (default -50)");
  cmd->add_option("--to", args->to, "Highest torque on each joint, in --unit (default 100)");
  cmd->add_option("--step", args->step, "Grid step, in --unit (default 1)");
  cmd->add_option("--unit", args->unit, "Unit of --from/--to/--step: in-lb (default) or Nm")
      ->check(CLI::IsMember({"in-lb", "Nm"}));
  cmd->add_option("--tolerance", args->tolerance,
                  "A tension beyond a limit by more than this counts as outside [N] (default 1e-9)");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of the table");
  cmd->callback([args, &exit_code] {
    const MapSource src = load_map_option(args->map.finger, args->map.file);
    exit_code = run_tda_grid(*args, src);
  });
}

}  // namespace tendon_cli
