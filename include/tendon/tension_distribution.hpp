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
#include "tendon/status.hpp"
#include "tendon/tda_types.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon {

/// Tension distribution for a finger with N joints and N+1 tendons.
/// Obtained only through create(), which checks the limits against the map,
/// so every finite torque has a solution. solve() is the real-time call:
/// allocation-free, noexcept, bounded. Its guarantees per status, and the
/// rounding allowance of the clamp into the bounds: docs/tda.md.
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
  /// No run of Algorithm 2 needs more iterations than this (section 5.1:
  /// alpha decreases strictly, so no pair (h, l) recurs); a larger cap acts
  /// as this one.
  static constexpr int kMaxUsefulIterations = 1 + (N + 1) * N;

  /// Builds a tension distribution for a map (copied), limits [N] checked
  /// by check_limits(), and the solver settings. Nothing if the limits are
  /// refused; `status`, if not null, receives why.
  [[nodiscard]] static std::optional<TensionDistribution> create(const Map& map, const TensionLimits<Scalar>& limits,
                                                                 const TdaSettings& settings = {},
                                                                 LimitsStatus* status = nullptr) noexcept {
    const LimitsStatus s = check_limits(map, limits);
    if (status != nullptr) *status = s;
    if (s != LimitsStatus::ok) return std::nullopt;
    return TensionDistribution(map, limits, settings);
  }

  /// Solves Problem 1 for tau* [N·m] into out (f, alpha, t, iterations) and
  /// returns the outcome. The 1 kHz call.
  [[nodiscard]] SolveStatus solve(const JointVector& tau_star, Result& out) const noexcept {
    switch (settings_.algorithm) {
      case Algorithm::paper: return detail::solve_paper(tables_, tau_star, settings_.max_iterations, out);
      case Algorithm::simplex: return detail::solve_simplex(tables_, tau_star, out);
      case Algorithm::exact: break;
    }
    return detail::solve_exact(tables_, tau_star, out);
  }

  /// Moves the distribution onto moment arms R [m] in place
  /// (TendonMap::assign, then its tables), its limits and settings kept:
  /// the per-tick call of a finger whose arms change with the pose. Where
  /// the map or the limits ((15) at these arms) are refused it stays as it
  /// was, and the status names the stage and why (its `config` stays ok).
  /// Allocation-free, noexcept, constant time.
  [[nodiscard]] SetupStatus assign(const typename Map::RMatrix& radii) noexcept {
    SetupStatus status;
    if constexpr (N <= Map::kMaxClosedForm) {
      status.map = Map::solve(radii, map_, [this, &status](Scalar w_min, Scalar w_max) noexcept {
        status.limits = detail::check_limits_on(w_min, w_max, limits_);
        return status.limits == LimitsStatus::ok;
      });
      if (!status.ok()) return status;
    } else {
      Map fresh;
      status.map = fresh.build(radii);
      if (status.map != MapStatus::ok) return status;
      status.limits = check_limits(fresh, limits_);
      if (status.limits != LimitsStatus::ok) return status;
      map_ = fresh;
    }
    tables_.template fill<true>(map_, limits_);
    if (settings_.algorithm == Algorithm::simplex) tables_.rank();  // only the simplex renumbers the tendons
    return status;
  }

  /// The tendon map.
  const Map& map() const noexcept { return map_; }
  /// The tension limits [N].
  const TensionLimits<Scalar>& limits() const noexcept { return limits_; }
  /// The solver settings (max_iterations >= 1).
  const TdaSettings& settings() const noexcept { return settings_; }
  /// w = W^T of (16) [1].
  const TendonVector& w() const noexcept { return tables_.w; }
  /// v = R^+ tau* of (16) [N].
  TendonVector v(const JointVector& tau_star) const noexcept { return tables_.pinv * tau_star; }

 private:
  TensionDistribution(const Map& map, const TensionLimits<Scalar>& limits, const TdaSettings& settings) noexcept
      : map_(map), limits_(limits), settings_(settings) {
    if (settings_.max_iterations < 1) settings_.max_iterations = 1;
    tables_.build(map, limits);
  }

  Map map_;
  TensionLimits<Scalar> limits_;
  TdaSettings settings_;
  detail::TdaTables<N, Scalar> tables_;
};

/// A 3-joint finger (the R2 index finger) in double.
using TensionDistribution3d = TensionDistribution<3, double>;
/// A 3-joint finger in float, the firmware shape.
using TensionDistribution3f = TensionDistribution<3, float>;

}  // namespace tendon
