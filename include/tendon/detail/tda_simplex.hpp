#pragma once
/// \file
/// The simplex method of Appendix B (internal), the paper's baseline.
///
/// Tendons are renumbered by ascending w (order[0] has the least w_i); the
/// excess of tendon order[0] over f_min, y = v_o0 alpha + w_o0 t - f_min,
/// (40), replaces t. With r_k = w_ok / w_o0 >= 1 and P_k = v_ok - r_k v_o0 the
/// tension of tendon order[k] is f = P_k alpha + r_k y + r_k f_min, and the LP
/// in standard form (max c^T x, A x <= b, x >= 0, b >= 0) is
///   maximize alpha over (alpha, y) >= 0 subject to
///     alpha <= 1,
///     -P_k alpha - r_k y <= (r_k - 1) f_min        (f >= f_min, k = 1..m-1),
///      P_k alpha + r_k y <= f_max - r_k f_min       (f <= f_max, k = 0..m-1).
/// Every right-hand side is >= 0 by (15), so the slack basis at
/// (alpha, y) = (0, 0) is feasible and no phase 1 is needed. The solver keeps
/// the full dense tableau (2m constraint rows, 2 + 2m variable columns) in a
/// fixed-size matrix and pivots by Bland's rule (lowest entering index;
/// lowest leaving basic index among ratio ties), which cannot cycle.
///
/// No second stage is needed for the least t: the path starts at the lowest
/// feasible point of alpha = 0 and, as Appendix B notes, follows the minimum
/// tension constraints, i.e. the lower envelope t = L(alpha); it stops at
/// alpha = 1 or where a maximum tension constraint closes the polygon. The
/// point reached is (alpha*, L(alpha*)), the optimum of both stages.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "tendon/detail/tda_tables.hpp"

namespace tendon::detail {

template <int N, class Scalar>
SolveStatus solve_simplex(const TdaTables<N, Scalar>& tb, const Eigen::Matrix<Scalar, N, 1>& tau,
                          TdaResult<N, Scalar>& out) noexcept {
  constexpr int kM = N + 1;
  constexpr int kRows = 2 * kM;        // constraint rows
  constexpr int kVars = 2 + 2 * kM;    // alpha, y, one slack per row
  constexpr int kRhs = kVars;          // column of the right-hand sides
  constexpr int kObj = kRows;          // row of the objective
  // Each non-degenerate pivot moves to the next vertex of the lower
  // envelope (at most m of them); Bland's rule bounds the degenerate ones.
  constexpr int kMaxPivots = 4 * kM;
  using TendonVector = typename TdaTables<N, Scalar>::TendonVector;
  using Tableau = Eigen::Matrix<Scalar, kRows + 1, kVars + 1, Eigen::RowMajor>;

  const TendonVector v = tb.pinv * tau;
  if (!all_finite(v)) return tb.invalid(out);

  // ---- conversion to standard form
  const int o0 = tb.order[0];
  Tableau T = Tableau::Zero();
  int basis[static_cast<std::size_t>(kRows)];
  T(0, 0) = Scalar(1);
  T(0, kRhs) = Scalar(1);
  for (int k = 0; k < kM; ++k) {
    const Scalar r = tb.ratio(k);
    const Scalar p = v(tb.order[k]) - r * v(o0);
    if (k > 0) {
      T(k, 0) = -p;
      T(k, 1) = -r;
      T(k, kRhs) = std::max(Scalar(0), (r - Scalar(1)) * tb.f_min);
    }
    T(kM + k, 0) = p;
    T(kM + k, 1) = r;
    T(kM + k, kRhs) = std::max(Scalar(0), tb.f_max - r * tb.f_min);
  }
  // Row k of the minimum constraints exists for k >= 1 only; row 0 holds
  // alpha <= 1 instead, so the rows are: 0: alpha <= 1, 1..m-1: minima,
  // m..2m-1: maxima.
  for (int row = 0; row < kRows; ++row) {
    T(row, 2 + row) = Scalar(1);
    basis[row] = 2 + row;
  }
  T(kObj, 0) = Scalar(-1);  // z - alpha = 0

  // ---- pivoting
  const Scalar tol = Scalar(64) * eps<Scalar>();
  int pivots = 0;
  bool optimal = false;
  for (; pivots < kMaxPivots; ++pivots) {
    const Scalar cost_scale = T.row(kObj).template head<kVars>().cwiseAbs().maxCoeff();
    int enter = -1;
    for (int j = 0; j < kVars; ++j) {
      if (T(kObj, j) < -tol * cost_scale) {
        enter = j;
        break;
      }
    }
    if (enter < 0) {
      optimal = true;
      break;
    }
    const Scalar col_scale = T.col(enter).template head<kRows>().cwiseAbs().maxCoeff();
    int leave = -1;
    Scalar best = Scalar(0);
    for (int row = 0; row < kRows; ++row) {
      const Scalar a = T(row, enter);
      if (!(a > tol * col_scale)) continue;
      const Scalar ratio = std::max(Scalar(0), T(row, kRhs)) / a;
      if (leave < 0 || ratio < best || (ratio == best && basis[row] < basis[leave])) {
        leave = row;
        best = ratio;
      }
    }
    if (leave < 0) break;  // unbounded: impossible here (alpha <= 1, y <= f_max - f_min)
    T.row(leave) /= T(leave, enter);
    for (int row = 0; row <= kRows; ++row) {
      if (row != leave) T.row(row) -= T(row, enter) * T.row(leave);
    }
    basis[leave] = enter;
  }

  Scalar x[2] = {Scalar(0), Scalar(0)};
  for (int row = 0; row < kRows; ++row) {
    if (basis[row] < 2) x[basis[row]] = T(row, kRhs);
  }
  const Scalar alpha = std::min(std::max(x[0], Scalar(0)), Scalar(1));
  const Scalar y = std::max(x[1], Scalar(0));
  const Scalar t = (y + tb.f_min - v(o0) * alpha) / tb.w(o0);  // (40) solved for t
  const TendonVector f = alpha * v + t * tb.w;                 // (16)
  // Only a torque near the overflow threshold can make the tableau
  // non-finite; it gets the safe output rather than NaNs.
  if (!all_finite(f) || !std::isfinite(t)) return tb.invalid(out);
  if (!optimal || !tb.within(f)) {
    out.alpha = alpha;
    out.t = t;
    out.f = f;
    out.iterations = pivots;
    out.status = SolveStatus::capped;
    return out.status;
  }
  return tb.accept(alpha, t, f, pivots, out);
}

}  // namespace tendon::detail
