#include "tendon/experiments/workspace.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>

#include <tendon/tendon.hpp>

#include "tendon/experiments/common.hpp"

namespace tendon::experiments {

namespace {

template <int N>
void measure(const FingerSpec& f, WorkspacePose& p) {
  using Map = tendon::TendonMap<N, double>;
  using Tda = tendon::TensionDistribution<N, double>;
  const Eigen::MatrixXd r = f.R_at(p.q);
  p.max_positive = Eigen::VectorXd::Zero(N);
  p.max_negative = Eigen::VectorXd::Zero(N);
  const std::optional<Map> map = Map::create(Eigen::Matrix<double, N, N + 1>(r));
  if (!map) return;
  p.controllable = true;
  p.w_ratio = map->w_ratio();
  const std::optional<Tda> tda = Tda::create(*map, {f.f_min, f.f_max}, {tendon::Algorithm::exact});
  if (!tda) return;
  p.condition_15 = true;
  typename Tda::Result out;
  for (int j = 0; j < N; ++j) {
    // No tension gives joint j more than f_max sum_i |R_ji|: twice that
    // makes the TDA scale, and alpha times it is the most joint j can get.
    const double beyond = 2.0 * f.f_max * r.row(j).cwiseAbs().sum();
    for (int sign : {1, -1}) {
      Eigen::Matrix<double, N, 1> tau = Eigen::Matrix<double, N, 1>::Zero();
      tau(j) = sign * beyond;
      (void)tda->solve(tau, out);
      (sign > 0 ? p.max_positive : p.max_negative)(j) = sign * out.alpha * beyond;
    }
  }
}

}  // namespace

double default_workspace_grid(int joints) {
  switch (joints) {
    case 1: return 2.0;
    case 2: return 5.0;
    case 3: return 10.0;
    default: return 15.0;
  }
}

WorkspaceReport workspace(const FingerSpec& f, double grid_deg) {
  if (!(grid_deg > 0.0) || !std::isfinite(grid_deg))
    throw Error("workspace: the grid step must be a positive number of degrees, got " + std::to_string(grid_deg));
  const int n = f.n();
  WorkspaceReport rep;
  rep.finger = f.name;
  rep.source = f.source;
  rep.joints = f.joints;
  rep.f_min = f.f_min;
  rep.f_max = f.f_max;
  rep.grid_deg = grid_deg;
  long long total = 1;
  for (int j = 0; j < n; ++j) {
    const double span = f.q_max_deg(j) - f.q_min_deg(j);
    const int points = std::max(2, static_cast<int>(std::ceil(span / grid_deg - 1e-9)) + 1);
    rep.points.push_back(points);
    total *= points;
    if (total > 200000)
      throw Error("workspace: a grid of " + std::to_string(grid_deg) + " deg over " + f.source +
                  "'s joint range holds more than 200,000 poses; give a coarser --grid-deg");
  }
  constexpr double kDeg = M_PI / 180.0;
  rep.poses.resize(static_cast<std::size_t>(total));
  for (long long k = 0; k < total; ++k) {
    WorkspacePose& p = rep.poses[static_cast<std::size_t>(k)];
    p.q.resize(n);
    long long rest = k;
    for (int j = n - 1; j >= 0; --j) {  // the last joint fastest
      const int g = rep.points[static_cast<std::size_t>(j)];
      const long long step = rest % g;
      rest /= g;
      const double lo = f.q_min_deg(j), hi = f.q_max_deg(j);
      p.q(j) = (lo + (hi - lo) * static_cast<double>(step) / (g - 1)) * kDeg;
    }
    with_joints(n, [&](auto c) { measure<decltype(c)::value>(f, p); });
    rep.controllable += p.controllable ? 1 : 0;
    rep.condition_15 += p.condition_15 ? 1 : 0;
  }
  rep.weakest_positive = rep.weakest_negative = Eigen::VectorXd::Constant(n, INFINITY);
  rep.strongest_positive = rep.strongest_negative = Eigen::VectorXd::Zero(n);
  for (const WorkspacePose& p : rep.poses) {
    rep.weakest_positive = rep.weakest_positive.cwiseMin(p.max_positive);
    rep.weakest_negative = rep.weakest_negative.cwiseMin(p.max_negative.cwiseAbs());
    rep.strongest_positive = rep.strongest_positive.cwiseMax(p.max_positive);
    rep.strongest_negative = rep.strongest_negative.cwiseMax(p.max_negative.cwiseAbs());
  }
  return rep;
}

void write_workspace_csv(const WorkspaceReport& r, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw Error(path + ": cannot write");
  const std::size_t n = r.joints.size();
  for (std::size_t j = 0; j < n; ++j) out << "q" << j << "_deg,";
  out << "controllable,condition_15,w_ratio";
  for (std::size_t j = 0; j < n; ++j) out << ",max_pos" << j;
  for (std::size_t j = 0; j < n; ++j) out << ",max_neg" << j;
  out << "\n";
  out.precision(9);
  for (const WorkspacePose& p : r.poses) {
    for (Eigen::Index j = 0; j < p.q.size(); ++j) out << p.q(j) * 180.0 / M_PI << ",";
    out << (p.controllable ? 1 : 0) << "," << (p.condition_15 ? 1 : 0) << "," << p.w_ratio;
    for (Eigen::Index j = 0; j < p.max_positive.size(); ++j) out << "," << p.max_positive(j);
    for (Eigen::Index j = 0; j < p.max_negative.size(); ++j) out << "," << p.max_negative(j);
    out << "\n";
  }
  if (!out) throw Error(path + ": write failed");
}

}  // namespace tendon::experiments
