#pragma once
// Definitions of the free functions of tda_reference.hpp: inline through
// that header, or compiled once in tda_reference.cpp.

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SVD>

#include "tda_reference.hpp"

namespace tendon_test {

TENDON_TEST_INLINE RangeAndNull range_and_null(const Eigen::MatrixXd& r, const Eigen::VectorXd& tau) {
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Index n = r.rows();
  RangeAndNull out;
  const Eigen::VectorXd s = svd.singularValues();
  out.v = svd.matrixV().leftCols(n) * (s.cwiseInverse().asDiagonal() * (svd.matrixU().transpose() * tau));
  out.w = svd.matrixV().col(n);
  if (out.w.sum() < 0) out.w = -out.w;
  return out;
}

/// Brute force: every vertex of the polygon
///   { (alpha, t) : 0 <= alpha <= 1, f_min <= alpha v_i + t w_i <= f_max }
/// is the intersection of two of its 2m + 2 boundary lines. The feasible
/// vertex of greatest alpha, and among those of (numerically) equal alpha
/// the least t, is the optimum of both stages of Problem 1 (an LP attains its
/// optimum at a vertex, and the polygon is bounded because w > 0).
/// feas_tol [N] is the slack allowed when testing a computed vertex.
TENDON_TEST_INLINE ReferenceSolution reference_by_vertices(const Eigen::MatrixXd& r, const Eigen::VectorXd& tau,
                                                           double f_min, double f_max, double feas_tol) {
  const RangeAndNull vw = range_and_null(r, tau);
  const Eigen::Index m = vw.v.size();
  // Lines a * alpha + b * t = c.
  struct Line {
    double a, b, c;
  };
  std::vector<Line> lines;
  lines.push_back({1.0, 0.0, 0.0});
  lines.push_back({1.0, 0.0, 1.0});
  for (Eigen::Index i = 0; i < m; ++i) {
    lines.push_back({vw.v(i), vw.w(i), f_min});
    lines.push_back({vw.v(i), vw.w(i), f_max});
  }
  struct Vertex {
    double alpha, t;
  };
  std::vector<Vertex> feasible;
  const auto is_feasible = [&](double alpha, double t) {
    if (alpha < -1e-13 || alpha > 1.0 + 1e-13) return false;
    for (Eigen::Index i = 0; i < m; ++i) {
      const double fi = alpha * vw.v(i) + t * vw.w(i);
      if (fi < f_min - feas_tol || fi > f_max + feas_tol) return false;
    }
    return true;
  };
  for (std::size_t p = 0; p < lines.size(); ++p) {
    for (std::size_t q = p + 1; q < lines.size(); ++q) {
      const Line& l1 = lines[p];
      const Line& l2 = lines[q];
      const double det = l1.a * l2.b - l2.a * l1.b;
      const double scale = (std::abs(l1.a) + std::abs(l1.b)) * (std::abs(l2.a) + std::abs(l2.b));
      if (!(std::abs(det) > 1e-13 * scale)) continue;  // parallel lines
      const double alpha = (l1.c * l2.b - l2.c * l1.b) / det;
      const double t = (l1.a * l2.c - l2.a * l1.c) / det;
      if (is_feasible(alpha, t)) feasible.push_back({alpha, t});
    }
  }
  ReferenceSolution out;
  if (feasible.empty()) return out;
  double best_alpha = -1.0;
  for (const Vertex& v : feasible) best_alpha = std::max(best_alpha, v.alpha);
  double best_t = std::numeric_limits<double>::infinity();
  for (const Vertex& v : feasible) {
    if (v.alpha >= best_alpha - 1e-12) best_t = std::min(best_t, v.t);
  }
  out.alpha = std::min(1.0, std::max(0.0, best_alpha));
  out.t = best_t;
  out.f = out.alpha * vw.v + out.t * vw.w;
  out.ok = true;
  return out;
}

/// The lower and upper bounds on t at a given alpha, L(alpha) and U(alpha),
/// from the raw constraints: alpha is feasible iff L <= U.
TENDON_TEST_INLINE std::pair<double, double> t_interval(const RangeAndNull& vw, double alpha, double f_min,
                                                        double f_max) {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < vw.v.size(); ++i) {
    lo = std::max(lo, (f_min - alpha * vw.v(i)) / vw.w(i));
    hi = std::min(hi, (f_max - alpha * vw.v(i)) / vw.w(i));
  }
  return {lo, hi};
}

}  // namespace tendon_test
