// tendon-sim tda: tension distribution of torque rows read from stdin or a
// file, one CSV row out per row in, in order.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "tendon/experiments/csv.hpp"
#include "tendon/experiments/shapes.hpp"

namespace tendon_cli {

namespace {

struct TdaArgs {
  MapOptions map;
  double f_min = 0.0;
  double f_max = 0.0;
  std::string algorithm = tendon::to_string(tendon::Algorithm::exact);
  int max_iterations = 3;
  std::string input;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// Parses exactly n comma-separated finite numbers; false otherwise.
bool parse_row(const std::string& line, int n, double* out) {
  std::stringstream ss(line);
  std::string cell;
  int count = 0;
  while (std::getline(ss, cell, ',')) {
    if (count >= n) return false;
    const std::string c = trim(cell);
    if (c.empty()) return false;
    char* end = nullptr;
    const double v = std::strtod(c.c_str(), &end);
    if (end == nullptr || *end != '\0' || !std::isfinite(v)) return false;
    out[count++] = v;
  }
  // A trailing comma leaves an empty last cell that getline does not report.
  if (!line.empty() && trim(line).back() == ',') return false;
  return count == n;
}

int run_tda(const TdaArgs& args, const MapSource& src) {
  const auto tda = make_tda(src, args.f_min, args.f_max, {algorithms().at(args.algorithm), args.max_iterations});
  const int N = tda->n();
  std::ifstream file;
  std::istream* in = &std::cin;
  if (!args.input.empty()) {
    file.open(args.input);
    if (!file) throw UsageError(args.input + ": cannot open the torque file");
    in = &file;
  }
  CsvWriter csv(std::cout, 10);
  csv.row(indexed("f", N + 1), "alpha", "t", "iterations", "status");
  std::string line;
  std::vector<double> tau(static_cast<std::size_t>(N));
  Eigen::VectorXd f(N + 1);
  double alpha = 0.0, t = 0.0;
  int iterations = 0;
  while (std::getline(*in, line)) {
    if (!parse_row(line, N, tau.data())) {
      // Not N finite numbers: the solver's own safe output, invalid_input.
      std::fill(tau.begin(), tau.end(), std::numeric_limits<double>::quiet_NaN());
    }
    const tendon::SolveStatus status = tda->solve(tau.data(), f.data(), alpha, t, iterations);
    csv.row(f, alpha, t, iterations, tendon::to_string(status));
  }
  csv.flush();
  return 0;
}

}  // namespace

void add_tda_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<TdaArgs>();
  auto* cmd = app.add_subcommand(
      "tda",
      "Tension distribution (Problem 1): read torque rows (N comma-separated values in N*m) from stdin or\n"
      "--input and write CSV f0..fN [N], alpha, t [N], iterations, status; one row per input row. A row that\n"
      "is not N finite numbers gets status invalid_input and the safe output (alpha = 0, least preload).");
  add_map_options(*cmd, args->map);
  cmd->add_option("--fmin", args->f_min, "Lower tension limit f_min [N]")->required();
  cmd->add_option("--fmax", args->f_max, "Upper tension limit f_max [N]")->required();
  cmd->add_option("--algorithm", args->algorithm, "exact (default), paper (Algorithm 2) or simplex (Appendix B)")
      ->check(CLI::IsMember(names_of(algorithms())));
  cmd->add_option("--max-iterations", args->max_iterations,
                  "Iteration cap of the paper algorithm (default 3; lines 1-2 are the first)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--input", args->input, "Read torque rows from this file instead of stdin");
  cmd->callback([args, &exit_code] {
    const MapSource src = load_map_option(args->map.finger, args->map.file);
    exit_code = run_tda(*args, src);
  });
}

}  // namespace tendon_cli
