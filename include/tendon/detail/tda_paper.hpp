#pragma once
/// \file
/// Algorithm 2 of the paper (internal), with its iteration cap (lines 1-2 are
/// iteration 1). Its two arithmetic departures (rows divided by w, a rounding
/// allowance in the test of line 3): docs/tda.md.

#include <algorithm>

#include "tendon/detail/tda_tables.hpp"

namespace tendon::detail {

template <int N, class Scalar>
SolveStatus solve_paper(const TdaTables<N, Scalar>& tb, const Eigen::Matrix<Scalar, N, 1>& tau, int max_iterations,
                        TdaResult<N, Scalar>& out) noexcept {
  constexpr int kM = N + 1;
  // Alpha decreases strictly and a pair (h, l) is never revisited (section
  // 5.1), so no run needs more than 1 + (n+1) n iterations; that also bounds
  // the loop whatever cap is asked for.
  constexpr int kUseful = 1 + kM * (kM - 1);
  using TendonVector = typename TdaTables<N, Scalar>::TendonVector;
  const TendonVector u = tb.G * tau;
  if (!all_finite(u)) return tb.invalid(out);

  const int cap = std::min(std::max(max_iterations, 1), kUseful);
  Scalar alpha = Scalar(1);  // line 1
  Scalar t = (tb.a - u).maxCoeff();
  TendonVector f = (tb.w.array() * (u.array() + t)).matrix();  // line 2
  int iterations = 1;
  bool inside = tb.within(f, alpha, u, t);  // line 3
  while (!inside && iterations < cap) {
    int h = 0;  // line 4
    int l = 0;
    for (int i = 1; i < kM; ++i) {
      if (f(i) > f(h)) h = i;
      if (f(i) < f(l)) l = i;
    }
    const Scalar den = u(h) - u(l);  // line 5
    // A violated bound implies u_h > u_l (from (15) and w > 0); the guard
    // only keeps a degenerate rounding from dividing by zero.
    if (!(den > Scalar(0))) break;
    // In exact arithmetic alpha lies in [0, 1] (b_h >= a_l by (15), and alpha
    // only decreases from 1); rounding, with (15) met with equality and a
    // small den, can carry it outside (found by fuzzing: -8.8e-5 in float),
    // which would reverse the torque. It is held in [0, 1].
    alpha = std::min(std::max((tb.b(h) - tb.a(l)) / den, Scalar(0)), Scalar(1));
    t = tb.a(l) - alpha * u(l);
    f = (tb.w.array() * ((alpha * u).array() + t)).matrix();  // line 6
    ++iterations;
    inside = tb.within(f, alpha, u, t);
  }
  // Only a torque near the overflow threshold can make an iterate
  // non-finite; it gets the safe output rather than infinities.
  if (!all_finite(f)) return tb.invalid(out);
  if (!inside) return tb.capped(alpha, t, f, iterations, out);
  return tb.accept(alpha, t, f, iterations, out);
}

}  // namespace tendon::detail
