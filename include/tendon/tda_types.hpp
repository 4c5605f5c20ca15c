#pragma once
/// \file
/// Types of the tension distribution (Problem 1, section 5): tension
/// limits and their check, the solver settings, the solution of a solve.

#include <cmath>
#include <limits>

#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon {

/// The algorithm that solves Problem 1.
enum class Algorithm {
  exact,    ///< closed form over the (alpha, t) polygon: the LP optimum in constant time (recommended, the default)
  paper,    ///< Algorithm 2 as published, with an iteration cap (3 on R2)
  simplex,  ///< the simplex method of Appendix B, the paper's own baseline
};

/// Name of an Algorithm: "exact", "paper" or "simplex".
constexpr const char* to_string(Algorithm a) noexcept {
  switch (a) {
    case Algorithm::exact: return "exact";
    case Algorithm::paper: return "paper";
    case Algorithm::simplex: return "simplex";
  }
  return "unknown";
}

/// How a TensionDistribution solves: the algorithm and, for
/// Algorithm::paper, its iteration cap.
struct TdaSettings {
  Algorithm algorithm = Algorithm::exact;  ///< the solver solve() uses
  int max_iterations = 3;  ///< cap of Algorithm::paper, lines 1-2 the first (section 5.2: 3 for R2); below 1 acts as 1
};

/// Lower and upper tendon tension limits of (13) [N].
template <class Scalar = double>
struct TensionLimits {
  Scalar f_min;  ///< least tension [N]; keeps the tendons taut (f_min >= 0)
  Scalar f_max;  ///< greatest tension [N]; protects the tendons (f_max > f_min)
};

namespace detail {

/// check_limits() on a map whose W has least element w_min and greatest
/// w_max (internal: TensionDistribution::assign checks a W before storing it).
template <class Scalar>
LimitsStatus check_limits_on(Scalar w_min, Scalar w_max, const TensionLimits<Scalar>& limits) noexcept {
  if (!std::isfinite(limits.f_min) || !std::isfinite(limits.f_max)) return LimitsStatus::not_finite;
  // The solvers work with f_max / w_i (w_i < 1) and sums of a few such
  // terms; a limit that close to the top of the range would overflow them.
  if (!(limits.f_max <= std::numeric_limits<Scalar>::max() / Scalar(4) * w_min)) return LimitsStatus::not_finite;
  if (limits.f_min < Scalar(0)) return LimitsStatus::negative_f_min;
  if (!(limits.f_min < limits.f_max)) return LimitsStatus::f_min_not_below_f_max;
  if (limits.f_max < limits.f_min * (w_max / w_min)) return LimitsStatus::breaks_condition_15;
  return LimitsStatus::ok;
}

}  // namespace detail

/// Checks limits against a map: both finite (and f_max at most
/// max / 4 * min w, far from overflow), 0 <= f_min < f_max, and the
/// existence condition (15), f_max / f_min >= max_{i,j} w_i / w_j, tested
/// as f_max >= f_min * map.w_ratio() (so f_max = map.min_f_max(f_min) is
/// accepted). The rules are tried in the order of LimitsStatus.
template <int N, class Scalar>
LimitsStatus check_limits(const TendonMap<N, Scalar>& map, const TensionLimits<Scalar>& limits) noexcept {
  return detail::check_limits_on(map.W().minCoeff(), map.W().maxCoeff(), limits);
}

/// The solution of one solve of Problem 1, f = alpha v + t w (16); the
/// solve's SolveStatus is its return value.
template <int N, class Scalar = double>
struct TdaResult {
  using TendonVector = typename TendonMap<N, Scalar>::TendonVector;
  TendonVector f = TendonVector::Zero();  ///< tendon tensions [N]
  Scalar alpha = Scalar(0);               ///< torque scale in [0, 1]: R f = alpha tau* [1]
  Scalar t = Scalar(0);                   ///< internal tension t = W f [N]
  int iterations = 0;  ///< paper: iterations (lines 1-2 the first); simplex: pivots; exact: 1; invalid input: 0
};

}  // namespace tendon
