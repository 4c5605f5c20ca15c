#pragma once
/// \file
/// The simplex method of Appendix B (internal), the paper's baseline: a dense
/// fixed-size tableau over (alpha, y = f_o0 - f_min), Bland's rule, the
/// second stage at alpha = 1, the closed form when rounding loses the
/// problem. Formulation and why: docs/tda.md.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "tendon/detail/tda_exact.hpp"
#include "tendon/detail/tda_tables.hpp"

namespace tendon::detail {

template <int N, class Scalar>
SolveStatus solve_simplex(const TdaTables<N, Scalar>& tb, const Eigen::Matrix<Scalar, N, 1>& tau,
                          TdaResult<N, Scalar>& out) noexcept {
  constexpr int kM = N + 1;
  constexpr int kRows = 2 * kM;      // constraint rows
  constexpr int kVars = 2 + 2 * kM;  // alpha, y, one slack per row
  constexpr int kRhs = kVars;        // column of the right-hand sides
  constexpr int kObj = kRows;        // row of the objective
  // Each non-degenerate pivot of stage 1 moves to the next vertex of the
  // lower envelope (at most m of them), stage 2 adds a few; Bland's rule
  // bounds the degenerate ones.
  constexpr int kMaxPivots = 6 * kM;
  using TendonVector = typename TdaTables<N, Scalar>::TendonVector;
  using Tableau = Eigen::Matrix<Scalar, kRows + 1, kVars + 1, Eigen::RowMajor>;

  const TendonVector v = tb.pinv * tau;
  if (!all_finite(v)) return tb.invalid(out);

  // ---- conversion to standard form
  const int o0 = tb.order[0];
  TendonVector p;
  for (int k = 0; k < kM; ++k) p(k) = v(tb.order[k]) - tb.ratio(k) * v(o0);
  // Column scaling: alpha = a / s with s = max |P_k| / f_max, so that the
  // column of a is of the order of f_max like the right-hand sides and that
  // of y is of the order of 1. Without it a tiny (or huge) torque makes the
  // tableau span many orders of magnitude, and the rounding noise of
  // cancelling pivots can pass for a reduced cost and walk the solution
  // away from the least t along the alpha = 1 edge.
  Scalar s = p.cwiseAbs().maxCoeff() / tb.f_max;
  if (!(s > Scalar(0)) || !std::isfinite(s)) s = Scalar(1);
  Tableau T = Tableau::Zero();
  int basis[static_cast<std::size_t>(kRows)];
  T(0, 0) = Scalar(1);
  T(0, kRhs) = s;  // alpha <= 1, i.e. a <= s
  for (int k = 0; k < kM; ++k) {
    const Scalar r = tb.ratio(k);
    const Scalar pk = p(k) / s;
    if (k > 0) {
      T(k, 0) = -pk;
      T(k, 1) = -r;
      T(k, kRhs) = std::max(Scalar(0), (r - Scalar(1)) * tb.f_min);
    }
    T(kM + k, 0) = pk;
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
  T(kObj, 0) = Scalar(-1);  // z - a = 0: maximize a, i.e. alpha

  // ---- pivoting (Bland's rule); a column may be barred from entering
  const Scalar tol = Scalar(64) * eps<Scalar>();
  int pivots = 0;
  const auto pivot = [&](int row, int col) {
    T.row(row) /= T(row, col);
    for (int q = 0; q <= kRows; ++q) {
      if (q != row) T.row(q) -= T(q, col) * T.row(row);
    }
    basis[row] = col;
    ++pivots;
  };
  // Runs the simplex on the current objective row; false if the pivot
  // bound was reached first.
  const auto optimize = [&](int barred) {
    while (pivots < kMaxPivots) {
      const Scalar cost_scale = T.row(kObj).template head<kVars>().cwiseAbs().maxCoeff();
      int enter = -1;
      for (int j = 0; j < kVars; ++j) {
        if (j != barred && T(kObj, j) < -tol * cost_scale) {
          enter = j;
          break;
        }
      }
      if (enter < 0) return true;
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
      if (leave < 0) return true;  // unbounded: impossible here (a <= s, y <= f_max - f_min)
      pivot(leave, enter);
    }
    return false;
  };
  const auto row_of = [&](int var) {
    for (int row = 0; row < kRows; ++row) {
      if (basis[row] == var) return row;
    }
    return -1;
  };

  // Stage 1: maximize alpha.
  bool optimal = optimize(-1);
  // Stage 2, if alpha = 1: minimize y (i.e. t) with alpha held at 1 by
  // keeping the slack of a <= s (variable 2) at zero. In exact arithmetic
  // stage 1 already ends at the least t (see above) and this stage finds
  // nothing to do; in floating point the alpha = 1 edge has alternative
  // optima of zero reduced cost, and a rounding of -1e-15 can make stage 1
  // step onto one of them.
  const int a_row = row_of(0);
  const bool at_one = optimal && a_row >= 0 && T(a_row, kRhs) >= s * (Scalar(1) - tol);
  if (at_one) {
    const int s0_row = row_of(2);
    if (s0_row >= 0) {
      // The slack is basic at zero (degenerate): exchange it for any
      // nonbasic column with a usable element, so that it can be barred.
      int col = -1;
      for (int j = 0; j < kVars && col < 0; ++j) {
        if (j != 2 && row_of(j) < 0 && std::abs(T(s0_row, j)) > tol) col = j;
      }
      if (col >= 0) pivot(s0_row, col);
    }
    const int y_row = row_of(1);
    if (y_row >= 0) {
      // Objective z = -y, expressed in the nonbasic variables.
      T.row(kObj) = -T.row(y_row);
      T(kObj, 1) = Scalar(0);
      optimal = optimize(2);
    }
  }

  Scalar x[2] = {Scalar(0), Scalar(0)};
  for (int row = 0; row < kRows; ++row) {
    if (basis[row] < 2) x[basis[row]] = T(row, kRhs);
  }
  // On the alpha = 1 edge alpha is 1, not the rounding of s / s.
  const Scalar alpha = at_one ? Scalar(1) : std::min(std::max(x[0] / s, Scalar(0)), Scalar(1));
  const Scalar y = std::max(x[1], Scalar(0));
  const Scalar t = (y + tb.f_min - v(o0) * alpha) / tb.w(o0);  // (40) solved for t
  const TendonVector f = alpha * v + t * tb.w;                 // (16)
  // Only a torque near the overflow threshold can make the tableau
  // non-finite; it gets the safe output rather than NaNs.
  if (!all_finite(f) || !std::isfinite(t)) return tb.invalid(out);
  // A tableau can lose the problem to rounding altogether: in float, with
  // limits many orders of magnitude below |R^+ tau*| (f_max = 1e-8 N
  // against 2 N·m, found by fuzzing), it ends at a vertex that is not
  // one, far outside the box; or, with f_max far above the tensions in
  // play (1e14 N against 20 N), it keeps too few bits of them. The closed
  // form answers instead; pivots still counts the simplex's work. The
  // allowance is relative to the terms that form f, not to f_max; ordinary
  // pivot rounding (tens of ulps of them) stays far below it.
  const Scalar gross =
      Scalar(1024) * eps<Scalar>() * ((alpha * v).cwiseAbs().maxCoeff() + std::abs(t) * tb.w.maxCoeff());
  if (optimal && (f.minCoeff() < tb.f_min - gross || f.maxCoeff() > tb.f_max + gross)) {
    // (invalid_input keeps its iterations = 0: that torque is one whose
    // u = v / w overflows, which exact refuses.)
    const SolveStatus st = solve_exact(tb, tau, out);
    if (st != SolveStatus::invalid_input) out.iterations = pivots;
    return st;
  }
  // At the optimum f meets the bounds up to the rounding of the pivots
  // (which, unlike the closed forms, can reach tens of ulps of |alpha v|):
  // accept() clamps it. Only the pivot bound, never reached in the tests,
  // leaves a solve unfinished.
  if (!optimal) return tb.capped(alpha, t, f, pivots, out);
  return tb.accept(alpha, t, f, pivots, out);
}

}  // namespace tendon::detail
