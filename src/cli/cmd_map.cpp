// tendon-sim map: prints a tendon map and what follows from it.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/SVD>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "tendon/experiments/finger_file.hpp"
#include "json.hpp"
#include "tendon/experiments/shapes.hpp"
#include "tendon/experiments/workspace.hpp"
#include "plot.hpp"

namespace tendon_cli {

namespace {

double condition_number(const Eigen::MatrixXd& r) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r);
  const auto& s = svd.singularValues();
  return s(0) / s(s.size() - 1);
}

struct MapArgs {
  MapOptions map;
  MjcfBinding mjcf;
  bool json = false;
  double f_min = -1.0;
  std::vector<double> pose_deg;  // --pose-deg: the pose of a finger whose arms change with it
};

// The map of a finger file at a pose [deg] (its arms as the file gives
// them: a polynomial per entry, or constant).
MapSource map_at_pose(const FingerSpec& f, const std::vector<double>& pose_deg) {
  if (static_cast<int>(pose_deg.size()) != f.n())
    throw UsageError("map: --pose-deg takes " + std::to_string(f.n()) + " angles (one per joint of " + f.source +
                     "), got " + std::to_string(pose_deg.size()));
  Eigen::VectorXd q(f.n());
  for (int j = 0; j < f.n(); ++j) q(j) = pose_deg[static_cast<std::size_t>(j)] * M_PI / 180.0;
  const Eigen::MatrixXd r = f.R_at(q);
  MapSource src = map_source(f);
  src.name = f.source + " at q = " + degrees(q) + " deg";
  for (int i = 0; i < f.n(); ++i)
    for (int k = 0; k < f.n() + 1; ++k) src.rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = r(i, k);
  return src;
}

int run_map(const MapArgs& args, const MapSource& src, const nlohmann::json& fit = nullptr) {
  const MapFacts map = map_facts(src);
  const int N = map.n;
  const double min_f_max = args.f_min * map.w_ratio;  // TendonMap::min_f_max
  if (args.json) {
    nlohmann::json j;
    j["source"] = src.name;
    j["n"] = N;
    j["m"] = N + 1;
    j["units"] = {{"R", "m"}, {"pseudo_inverse", "1/m"}};
    j["R"] = to_json(map.R);
    j["W"] = to_json(map.W);
    j["P"] = to_json(map.P);
    j["P_inverse"] = to_json(map.P_inverse);
    j["pseudo_inverse"] = to_json(map.pseudo_inverse);
    j["RRt"] = to_json(map.RRt);
    j["condition_number"] = condition_number(map.R);
    j["w_ratio"] = map.w_ratio;
    if (args.f_min >= 0.0) j["min_f_max"] = {{"f_min", args.f_min}, {"f_max", min_f_max}};
    j["controllable"] = true;
    j["status"] = tendon::to_string(tendon::MapStatus::ok);
    if (!args.pose_deg.empty()) j["pose_deg"] = args.pose_deg;
    if (!fit.is_null()) j["fit"] = fit;
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::cout << "tendon map '" << src.name << "': " << N << " joints, " << N + 1 << " tendons\n\n"
            << format_matrix("R [m] (rows: joints, columns: tendons)", map.R, 5) << "\n"
            << format_matrix("W (unit, all-positive null space of R)", map.W, 5) << "\n"
            << format_matrix("P^-1 = [R^+ W^T]", map.P_inverse, 3) << "\n"
            << format_matrix("R^+ [1/m]", map.pseudo_inverse, 3) << "\n";
  char buf[200];
  std::snprintf(buf, sizeof buf, "existence ratio of (15), max w_i / w_j: %.4f\n", map.w_ratio);
  std::cout << buf;
  if (args.f_min >= 0.0) {
    std::snprintf(buf, sizeof buf, "smallest f_max for f_min = %.3f N: %.3f N\n", args.f_min, min_f_max);
    std::cout << buf;
  }
  std::snprintf(buf, sizeof buf, "condition number of R: %.3f\n", condition_number(map.R));
  std::cout << buf << "tendon-controllable: yes (status ok)\n";
  return 0;
}

}  // namespace

void add_map_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MapArgs>();
  auto* cmd = app.add_subcommand("map", "Print a tendon map: R, W, P^-1, R^+, the ratio of (15), controllability");
  add_map_options(*cmd, args->map);
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->add_option("--fmin", args->f_min, "Also print the smallest f_max that (15) allows for this f_min [N]")
      ->check(CLI::NonNegativeNumber);
  add_mjcf_options(*cmd, args->mjcf);
  cmd->add_option("--pose-deg", args->pose_deg,
                  "The map at this pose, one angle per joint [deg], for a finger whose moment arms change with the "
                  "pose (docs/your-finger.md, section 7; default: q = 0)")
      ->delimiter(',');
  cmd->callback([args, cmd, &exit_code] {
    if (!args->mjcf.file.empty() && (cmd->count("--finger") || cmd->count("--map")))
      throw UsageError("map: --mjcf reads the map from the model; --finger and --map are not taken with it");
    MapSource src;
    nlohmann::json fit_json;  // --mjcf with spatial tendons: the fit beside MuJoCo's arms
    std::string fit_text;
    if (!args->mjcf.file.empty()) {
      // MuJoCo's moment arms at the pose (q = 0 without --pose-deg) and,
      // for spatial tendons, the fitted polynomials' beside them.
      const int n = static_cast<int>(args->mjcf.joints.size());
      Eigen::VectorXd q = Eigen::VectorXd::Zero(n);
      if (!args->pose_deg.empty()) {
        if (static_cast<int>(args->pose_deg.size()) != n)
          throw UsageError("map: --pose-deg takes " + std::to_string(n) +
                           " angles (one per --mjcf-joints joint), got " + std::to_string(args->pose_deg.size()));
        for (int j = 0; j < n; ++j) q(j) = args->pose_deg[static_cast<std::size_t>(j)] * M_PI / 180.0;
      }
      const MjcfArms arms = mjcf_arms(args->mjcf, q);
      const Eigen::MatrixXd& r = arms.mujoco;
      src.name = args->mjcf.file + (args->pose_deg.empty() ? "" : " at q = " + degrees(q) + " deg");
      if (arms.spatial) {
        const double rel =
            (arms.fitted - arms.mujoco).cwiseAbs().maxCoeff() / std::max(1e-300, arms.mujoco.cwiseAbs().maxCoeff());
        if (args->json) {
          nlohmann::json fit;
          fit["R_fitted"] = to_json(arms.fitted);
          fit["largest_difference_relative"] = rel;
          fit["fit_error_m"] = arms.fit_error;
          fit["dependence_m"] = arms.dependence;
          fit_json = fit;
        } else {
          std::ostringstream text;
          text << "\n"
               << format_matrix("R fitted [m] (the finger file's polynomials in each joint's angle)", arms.fitted, 5)
               << "largest difference from MuJoCo's at this pose: " << rel * 100.0
               << "% of the largest arm; over the joint ranges the fit is within " << arms.fit_error * 1e3
               << " mm, and no entry changes with another joint by more than " << arms.dependence * 1e3 << " mm\n";
          fit_text = text.str();
        }
      }
      for (Eigen::Index i = 0; i < r.rows(); ++i) {
        std::vector<double> row;
        for (Eigen::Index k = 0; k < r.cols(); ++k) row.push_back(r(i, k));
        src.rows.push_back(row);
        src.lines.push_back(0);
      }
    } else if (!args->pose_deg.empty()) {
      if (args->map.finger.empty()) throw UsageError("map: --pose-deg needs --finger (the file's moment arms)");
      src = map_at_pose(finger_of(args->map.finger), args->pose_deg);
    } else {
      src = load_map_option(args->map.finger, args->map.file);
      if (!args->map.finger.empty() && load_finger(args->map.finger).pose_dependent())
        std::cerr << "map: " << args->map.finger
                  << "'s moment arms change with the pose; this is the map at q = 0 (--pose-deg A,B,... for "
                     "another)\n";
    }
    exit_code = run_map(*args, src, fit_json);
    std::cout << fit_text;
  });
}

namespace {

struct WorkspaceArgs {
  std::string finger = "r2-index";
  double grid_deg = 0.0;  // 0: default_workspace_grid
  bool json = false;
  bool no_plots = false;
  std::string out = "out/workspace";
};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

int run_workspace(const WorkspaceArgs& a) {
  const FingerSpec f = finger_of(a.finger);
  const double grid = a.grid_deg > 0.0 ? a.grid_deg : default_workspace_grid(f.n());
  const WorkspaceReport r = workspace(f, grid);
  std::filesystem::create_directories(a.out);
  const std::string csv = a.out + "/workspace.csv";
  write_workspace_csv(r, csv);
  const bool plotted = !a.no_plots && plot({"workspace", csv, a.out, joined(r.joints), r.finger});
  const auto total = static_cast<long long>(r.poses.size());
  if (a.json) {
    nlohmann::json j;
    j["finger"] = {{"name", r.finger}, {"source", r.source}, {"joints", r.joints}};
    j["limits"] = {{"f_min", r.f_min}, {"f_max", r.f_max}};
    j["grid_deg"] = r.grid_deg;
    j["points"] = r.points;
    j["poses"] = total;
    j["controllable"] = r.controllable;
    j["condition_15"] = r.condition_15;
    j["weakest_positive"] = to_json(r.weakest_positive);
    j["weakest_negative"] = to_json(r.weakest_negative);
    j["strongest_positive"] = to_json(r.strongest_positive);
    j["strongest_negative"] = to_json(r.strongest_negative);
    j["units"] = {{"grid_deg", "deg"}, {"torques", "N*m, each joint alone, every tension in [f_min, f_max]"}};
    j["csv"] = csv;
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("workspace of '%s' (%s): %lld poses, a %.3g deg grid over the joint range\n", r.finger.c_str(),
                r.source.c_str(), total, r.grid_deg);
    std::printf("  tendon-controllable at %lld, (15) holds at %lld (f in [%g, %g] N)\n", r.controllable, r.condition_15,
                r.f_min, r.f_max);
    std::printf("  the largest torque of each joint alone [N*m], weakest .. strongest pose:\n");
    for (std::size_t j = 0; j < r.joints.size(); ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      std::printf("    %-10s +%.4f .. +%.4f   -%.4f .. -%.4f\n", r.joints[j].c_str(), r.weakest_positive(i),
                  r.strongest_positive(i), r.weakest_negative(i), r.strongest_negative(i));
    }
  }
  std::cerr << "tendon-sim: wrote " << csv << (plotted ? ", " + a.out + "/workspace.png" : std::string()) << "\n";
  return r.condition_15 == total ? 0 : 1;
}

}  // namespace

void add_workspace_command(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<WorkspaceArgs>();
  auto* cmd = app.add_subcommand(
      "workspace",
      "Over a grid of poses of the finger's joint range: whether the map is tendon-controllable and (15) holds, and "
      "the largest torque each joint can get in each direction with every tension in [f_min, f_max]; a CSV row per "
      "pose and a plot (a heat map for two joints, slices for more). Exit 1 if (15) fails at some pose");
  add_finger_option(*cmd, a->finger, "its moment arms (constant, or changing with the pose) and joint range");
  cmd->add_option("--grid-deg", a->grid_deg,
                  "The grid's step [deg] (default: 2 for one joint, 5 for two, 10 for three, 15 beyond)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->add_option("--out", a->out, "Folder for workspace.csv and workspace.png")->capture_default_str();
  cmd->add_flag("--no-plots", a->no_plots, "Skip the PNG plot");
  cmd->callback([a, &exit_code] { exit_code = run_workspace(*a); });
}

}  // namespace tendon_cli
