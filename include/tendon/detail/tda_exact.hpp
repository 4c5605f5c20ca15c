#pragma once
/// \file
/// The exact tension distribution solver (internal): the optimum of
/// Problem 1 in closed form, in constant time.
///
/// In the (alpha, t) plane the constraints f_min <= alpha v_i + t w_i <= f_max
/// are, after division by w_i > 0, a_i <= alpha u_i + t <= b_i. For a given
/// alpha the feasible t is therefore [L(alpha), U(alpha)] with
///   L(alpha) = max_i (a_i - alpha u_i)   (convex, piecewise linear),
///   U(alpha) = min_j (b_j - alpha u_j)   (concave, piecewise linear),
/// and alpha is feasible iff L(alpha) <= U(alpha), i.e. iff for every pair
///   a_i - alpha u_i <= b_j - alpha u_j  <=>  alpha (u_j - u_i) <= b_j - a_i.
/// (15) makes every right-hand side c_ij = b_j - a_i non-negative, so alpha = 0
/// is feasible and each pair with d = u_j - u_i > 0 bounds alpha by c_ij / d;
/// pairs with d <= 0 never bind. Hence
///   alpha* = min(1, min_{i,j: u_j > u_i} c_ij / (u_j - u_i)),   t* = L(alpha*).
/// For alpha* = 1 this t* is the least internal tension (the second stage
/// of Problem 1); for alpha* < 1 the feasible t at alpha* is the single
/// point L = U, as the paper notes. The (n+1) n ordered pairs are visited by
/// a fixed double loop with no data-dependent trip count and no branch, so
/// the solve takes the same time for every finite input.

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
