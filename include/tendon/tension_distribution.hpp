#pragma once
/// \file
/// Tension distribution, Problem 1 of Abdallah, Platt and Wampler (IJRR
/// 2013, section 5): given desired joint torques tau*, find the largest
/// torque scale alpha in [0, 1] with R f = alpha tau* and
/// f_min <= f <= f_max, (13)-(14), and among those the least internal
/// tension t = W f. Three algorithms share one interface: an exact closed
/// form (the default), Algorithm 2 as published, and the simplex method of
/// Appendix B.

#include <optional>

#include "tendon/detail/tda_exact.hpp"
#include "tendon/detail/tda_paper.hpp"
#include "tendon/detail/tda_simplex.hpp"
#include "tendon/detail/tda_tables.hpp"
#include "tendon/tda_types.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon {

/// Tension distribution for a finger with N joints and N+1 tendons.
///
/// Obtained only through create(), which validates the limits against the
/// map; an object therefore always holds limits that satisfy (15), so that
/// alpha = 0 is always feasible and every finite torque has a solution.
/// solve() is the real-time call: allocation-free, noexcept, bounded.
///
/// Guarantees of solve(tau*, out), for every input:
/// - status ok or scaled: f_min <= f_i <= f_max exactly (the computed f is
///   clamped into the box; the clamp moves an element by at most 16 ulps of
///   f_max plus 16 ulps of the terms alpha v_i, t w_i that form it, the
///   rounding allowance, or for simplex, whose pivots round more, 1024 ulps
///   of those terms: beyond that it answers with exact's solution), 0 <= alpha <= 1, and
///   R f = alpha tau* up to rounding; with exact and simplex alpha is the
///   greatest such scale and t the least internal tension at it.
/// - status capped (paper: the cap was reached; simplex: its pivot bound,
///   which does not happen in practice): the last iterate, unclamped.
/// - status invalid_input: alpha = 0, t = f_min / min w, f = t w (so
///   min f = f_min and, by (15), max f <= f_max), iterations = 0. It is
///   returned for a torque holding a NaN or an infinity, and also for a
///   finite torque so large that v = R^+ tau* or u_i = v_i / w_i overflows (|tau*| of the
///   order of 1e306 N·m in double, 1e36 N·m in float, for centimetre
///   radii). Any smaller finite torque gets a finite, in-bounds answer from
///   exact (alpha then is tiny: the direction of tau* is kept, unless alpha
///   would be subnormal, below f_max / |v| ~ 1e-308, when it is 0).
///
/// \tparam N      number of joints (N+1 tendons)
/// \tparam Scalar float or double
template <int N, class Scalar = double>
class TensionDistribution {
 public:
  using Map = TendonMap<N, Scalar>;
  using JointVector = typename Map::JointVector;    ///< tau* [N·m]
  using TendonVector = typename Map::TendonVector;  ///< f [N]
  using Result = TdaResult<N, Scalar>;
  using Limits = TensionLimits<Scalar>;
  using scalar_type = Scalar;
  static constexpr int kJoints = N;
  static constexpr int kTendons = N + 1;
  /// The iteration cap of Algorithm 2 chosen for R2 (section 5.2).
  static constexpr int kDefaultMaxIterations = 3;
  /// No run of Algorithm 2 needs more iterations than this (section 5.1:
  /// alpha decreases strictly, so no pair (h, l) recurs); a larger cap acts
  /// as this one.
  static constexpr int kMaxUsefulIterations = 1 + (N + 1) * N;

  /// Builds a tension distribution for a map and limits.
  ///
  /// \param map             the finger's tendon map (copied)
  /// \param limits          f_min, f_max [N], checked by check_limits()
  /// \param algorithm       the solver that solve() uses
  /// \param max_iterations  iteration cap of Algorithm::paper (lines 1-2
  ///                        count as the first iteration); a value below 1
  ///                        acts as 1. The other algorithms ignore it.
  /// \param status          if not null, receives why the limits were accepted or refused
  /// \return the distribution, or nothing if the limits were refused
  [[nodiscard]] static std::optional<TensionDistribution> create(const Map& map, const TensionLimits<Scalar>& limits,
                                                                 Algorithm algorithm = Algorithm::exact,
                                                                 int max_iterations = kDefaultMaxIterations,
                                                                 LimitsStatus* status = nullptr) noexcept {
    const LimitsStatus s = check_limits(map, limits);
    if (status != nullptr) *status = s;
    if (s != LimitsStatus::ok) return std::nullopt;
    return TensionDistribution(map, limits, algorithm, max_iterations);
  }

  /// Solves Problem 1 for tau* [N·m] with the chosen algorithm and writes f,
  /// alpha, t, the iterations and the status into out. The 1 kHz call.
  [[nodiscard]] SolveStatus solve(const JointVector& tau_star, Result& out) const noexcept {
    switch (algorithm_) {
      case Algorithm::paper: return detail::solve_paper(tables_, tau_star, max_iterations_, out);
      case Algorithm::simplex: return detail::solve_simplex(tables_, tau_star, out);
      case Algorithm::exact: break;
    }
    return detail::solve_exact(tables_, tau_star, out);
  }

  /// Convenience form of solve() that returns the result (status in it).
  Result solve(const JointVector& tau_star) const noexcept {
    Result r;
    static_cast<void>(solve(tau_star, r));
    return r;
  }

  /// The tendon map.
  const Map& map() const noexcept { return map_; }
  /// The tension limits [N].
  const TensionLimits<Scalar>& limits() const noexcept { return limits_; }
  /// The algorithm solve() uses.
  Algorithm algorithm() const noexcept { return algorithm_; }
  /// The iteration cap of Algorithm::paper (>= 1).
  int max_iterations() const noexcept { return max_iterations_; }
  /// w = W^T of (16) [1].
  const TendonVector& w() const noexcept { return tables_.w; }
  /// v = R^+ tau* of (16) [N].
  TendonVector v(const JointVector& tau_star) const noexcept { return tables_.pinv * tau_star; }

 private:
  TensionDistribution(const Map& map, const TensionLimits<Scalar>& limits, Algorithm algorithm,
                      int max_iterations) noexcept
      : map_(map), limits_(limits), algorithm_(algorithm), max_iterations_(max_iterations < 1 ? 1 : max_iterations) {
    tables_.build(map, limits);
  }

  Map map_;
  TensionLimits<Scalar> limits_;
  Algorithm algorithm_;
  int max_iterations_;
  detail::TdaTables<N, Scalar> tables_;
};

/// A 3-joint finger (the R2 index finger) in double.
using TensionDistribution3d = TensionDistribution<3, double>;
/// A 3-joint finger in float, the firmware shape.
using TensionDistribution3f = TensionDistribution<3, float>;

}  // namespace tendon
