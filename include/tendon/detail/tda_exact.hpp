#pragma once
/// \file
/// The exact solver (internal): the optimum of Problem 1 in closed form over
/// the (alpha, t) polygon, a fixed loop over the (n+1) n tendon pairs with no
/// branch, so constant time. Derivation: docs/tda.md.

#include <cmath>
#include <limits>

#include "tendon/detail/tda_tables.hpp"

namespace tendon::detail {

template <int N, class Scalar>
SolveStatus solve_exact(const TdaTables<N, Scalar>& tb, const Eigen::Matrix<Scalar, N, 1>& tau,
                        TdaResult<N, Scalar>& out) noexcept {
  constexpr int kM = N + 1;
  using TendonVector = typename TdaTables<N, Scalar>::TendonVector;
  const TendonVector u = tb.G * tau;
  // A non-finite tau* makes every u_i non-finite (each u_i mixes all of
  // tau*); a finite tau* so large that R^+ tau* overflows is treated alike.
  // u_i - u_i is 0 for a finite u_i and NaN otherwise: one test for all.
  if (!((u - u).sum() == Scalar(0))) return tb.invalid(out);

  // alpha* = min(1, min_{d > 0} C / d) = 1 / max(1, max d / C) over both
  // orientations of each pair: no division but the last, no branch (a
  // negative d / C never wins against 1). C = 0, where (15) holds with
  // equality, has 1 / C = +inf: a positive d then gives alpha = 0, a
  // negative one -inf, and d = 0 a NaN that the comparison below ignores.
  // An overflowed d = +-inf behaves the same way.
  Scalar m = Scalar(1);
  Scalar m2 = Scalar(1);  // two accumulators halve the dependency chain
  for (int i = 0; i < kM; ++i) {
    for (int j = i + 1; j < kM; ++j) {
      const Scalar d = u(j) - u(i);
      const Scalar g_ij = d * tb.inv_C(i, j);   // alpha (u_j - u_i) <= C(i, j)
      const Scalar g_ji = -d * tb.inv_C(j, i);  // alpha (u_i - u_j) <= C(j, i)
      m = g_ij > m ? g_ij : m;
      m2 = g_ji > m2 ? g_ji : m2;
    }
  }
  Scalar alpha = Scalar(1) / (m2 > m ? m2 : m);
  // A subnormal alpha (tau* beyond f_max / the smallest normal number)
  // keeps too few bits to meet the pair bound it came from: flush it to
  // zero, which is feasible by (15) and physically the same answer.
  alpha = alpha < std::numeric_limits<Scalar>::min() ? Scalar(0) : alpha;
  const Scalar t = (tb.a - alpha * u).maxCoeff();  // L(alpha*)
  const TendonVector f = (tb.w.array() * ((alpha * u).array() + t)).matrix();
  // f meets the bounds up to rounding (a few ulps of f_max): accept() clamps.
  return tb.accept(alpha, t, f, 1, out);
}

}  // namespace tendon::detail
