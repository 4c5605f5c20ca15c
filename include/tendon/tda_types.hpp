#pragma once
/// \file
/// Types of the tension distribution (Problem 1, section 5 of Abdallah,
/// Platt and Wampler, IJRR 2013): tension limits and their validation,
/// the choice of algorithm, the outcome of a solve and its status.
/// The solver itself is in tension_distribution.hpp.

#include <cmath>
#include <limits>

#include "tendon/tendon_map.hpp"

namespace tendon {

/// Why a pair of tension limits was accepted or refused for a map.
/// A configuration error: checked once, when a TensionDistribution is made.
enum class LimitsStatus {
  ok,                     ///< finite, 0 <= f_min < f_max, and (15) holds
  not_finite,             ///< f_min or f_max is a NaN or an infinity, or f_max so large (beyond max / 4 * min w) that the solvers' bounds f_max / w_i would overflow
  negative_f_min,         ///< f_min < 0: a tendon cannot push
  f_min_not_below_f_max,  ///< f_min >= f_max
  breaks_condition_15,    ///< f_max / f_min < max_{i,j} w_i / w_j, (15): not every torque direction has a solution at alpha = 0
};

/// Outcome of one solve (a per-cycle status, not a configuration error).
enum class SolveStatus {
  ok,             ///< alpha = 1: R f = tau*, every bound met, t least
  scaled,         ///< alpha < 1: R f = alpha tau*, every bound met, alpha greatest
  capped,         ///< the iteration cap of the paper algorithm (or the pivot bound of the simplex) was reached with a bound still violated; f is the last iterate, as computed (alpha in [0, 1])
  invalid_input,  ///< tau* (or v = R^+ tau*, or u = v / w) is not finite: the safe output alpha = 0, f = t w with min f = f_min
};

/// The algorithm that solves Problem 1.
enum class Algorithm {
  exact,    ///< closed form over the (alpha, t) polygon: the LP optimum in constant time (recommended, the default)
  paper,    ///< Algorithm 2 as published, with an iteration cap (3 on R2)
  simplex,  ///< the simplex method of Appendix B, the paper's own baseline
};

/// Name of a LimitsStatus (static storage, never null).
constexpr const char* to_string(LimitsStatus s) noexcept {
  switch (s) {
    case LimitsStatus::ok: return "ok";
    case LimitsStatus::not_finite: return "not_finite";
    case LimitsStatus::negative_f_min: return "negative_f_min";
    case LimitsStatus::f_min_not_below_f_max: return "f_min_not_below_f_max";
    case LimitsStatus::breaks_condition_15: return "breaks_condition_15";
  }
  return "unknown";
}

/// Name of a SolveStatus (static storage, never null).
constexpr const char* to_string(SolveStatus s) noexcept {
  switch (s) {
    case SolveStatus::ok: return "ok";
    case SolveStatus::scaled: return "scaled";
    case SolveStatus::capped: return "capped";
    case SolveStatus::invalid_input: return "invalid_input";
  }
  return "unknown";
}

/// Name of an Algorithm: "exact", "paper" or "simplex".
constexpr const char* to_string(Algorithm a) noexcept {
  switch (a) {
    case Algorithm::exact: return "exact";
    case Algorithm::paper: return "paper";
    case Algorithm::simplex: return "simplex";
  }
  return "unknown";
}

/// Lower and upper tendon tension limits of (13) [N].
template <class Scalar = double>
struct TensionLimits {
  Scalar f_min;  ///< least tension [N]; keeps the tendons taut (f_min >= 0)
  Scalar f_max;  ///< greatest tension [N]; protects the tendons (f_max > f_min)
};

/// Checks limits against a map: both finite (and f_max at most
/// max / 4 * min w, far from overflow), 0 <= f_min < f_max, and the
/// existence condition (15), f_max / f_min >= max_{i,j} w_i / w_j, tested
/// as f_max >= f_min * map.w_ratio() (so f_max = map.min_f_max(f_min) is
/// accepted). The rules are tried in the order of LimitsStatus.
template <int N, class Scalar>
LimitsStatus check_limits(const TendonMap<N, Scalar>& map, const TensionLimits<Scalar>& limits) noexcept {
  if (!std::isfinite(limits.f_min) || !std::isfinite(limits.f_max)) return LimitsStatus::not_finite;
  // The solvers work with f_max / w_i (w_i < 1) and sums of a few such
  // terms; a limit that close to the top of the range would overflow them.
  if (!(limits.f_max <= std::numeric_limits<Scalar>::max() / Scalar(4) * map.W().minCoeff()))
    return LimitsStatus::not_finite;
  if (limits.f_min < Scalar(0)) return LimitsStatus::negative_f_min;
  if (!(limits.f_min < limits.f_max)) return LimitsStatus::f_min_not_below_f_max;
  if (limits.f_max < map.min_f_max(limits.f_min)) return LimitsStatus::breaks_condition_15;
  return LimitsStatus::ok;
}

/// The outcome of one solve of Problem 1: f = alpha v + t w, (16).
template <int N, class Scalar = double>
struct TdaResult {
  using TendonVector = typename TendonMap<N, Scalar>::TendonVector;
  TendonVector f = TendonVector::Zero();        ///< tendon tensions [N]
  Scalar alpha = Scalar(0);                     ///< torque scale in [0, 1]: R f = alpha tau* [1]
  Scalar t = Scalar(0);                         ///< internal tension t = W f [N]
  int iterations = 0;                           ///< paper: iterations as the paper counts them (lines 1-2 are the first); simplex: pivots; exact: 1; invalid input: 0
  SolveStatus status = SolveStatus::invalid_input;  ///< what the solve achieved
};

}  // namespace tendon
