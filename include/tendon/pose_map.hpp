#pragma once
/// \file
/// Moment arms that change with the pose: R(q) whose entry R_ji, the arm of
/// tendon i about joint j, is a polynomial in that joint's angle q_j,
///   R_ji(q_j) = sum_c C_c(j, i) q_j^c,  c = 0..Order.
/// That is the form a routing takes when each tendon's guides sit on the two
/// links either side of every joint it crosses: its length is then
/// path-independent, l_i(q) - l_i(0) = -sum_j integral_0^{q_j} R_ji, which
/// length_change() gives in closed form (for constant arms, R^T q). The map
/// at a pose (W(q), P(q), P(q)^-1, R(q)^+) is a TendonMap built by at();
/// everything here is allocation-free, noexcept and bounded. The finger
/// file's convention and the physics: docs/your-finger.md, "Moment arms
/// that change with the pose".

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "tendon/detail/numeric.hpp"
#include "tendon/status.hpp"
#include "tendon/tda_types.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon {

/// R(q) of a finger of N joints, each entry a polynomial of degree Order in
/// its joint's angle; checked over a joint range by create().
template <int N, class Scalar = double, int Order = 3>
class PoseMap {
  static_assert(Order >= 0 && Order <= 8, "a moment arm's polynomial has degree 0 to 8");

 public:
  using Map = TendonMap<N, Scalar>;
  using RMatrix = typename Map::RMatrix;
  using JointVector = typename Map::JointVector;
  using TendonVector = typename Map::TendonVector;
  /// coefficients[c](j, i) multiplies q_j^c in R_ji [m/rad^c].
  using Coefficients = std::array<RMatrix, static_cast<std::size_t>(Order) + 1>;
  static constexpr int kJoints = N;
  static constexpr int kOrder = Order;
  /// The most poses create() checks: a grid of grid_points() per joint.
  static constexpr std::int64_t kMaxCheckedPoses = 4096;

  /// What create() found over the joint range.
  struct Check {
    MapStatus status = MapStatus::ok;        ///< ok, or why the map was refused at `pose`
    JointVector pose = JointVector::Zero();  ///< the first pose refused [rad] (status != ok)
    std::int64_t poses = 0;                  ///< poses checked
    Scalar max_w_ratio = Scalar(0);  ///< the largest max w / min w over them: (15) needs f_max >= f_min times it
  };

  /// Points per joint of create()'s grid: the most, at least 3 and at most
  /// 65, whose N-th power stays within kMaxCheckedPoses (N = 1: 65, 2: 64,
  /// 3: 16, 4: 8, 5: 5, 6: 4).
  static constexpr int grid_points() noexcept {
    int g = 65;
    while (g > 3) {
      std::int64_t p = 1;
      for (int j = 0; j < N; ++j) p *= g;
      if (p <= kMaxCheckedPoses) break;
      --g;
    }
    return g;
  }

  /// The map of coefficients `c` over the joint range [q_min, q_max] [rad]:
  /// nothing if a coefficient is not finite, the range is empty, or the map
  /// at some pose of a grid of grid_points() per joint (its ends included)
  /// is refused (not tendon-controllable, rank deficient). `check`, if not
  /// null, receives the pose and the reason, and the largest w ratio. A
  /// pose between grid points can still be refused: the controller checks
  /// the map at every tick (Controller::update with a PoseMap).
  [[nodiscard]] static std::optional<PoseMap> create(const Coefficients& c, const JointVector& q_min,
                                                     const JointVector& q_max, Check* check = nullptr) noexcept {
    Check local;
    Check& out = check != nullptr ? *check : local;
    out = Check{};
    for (const RMatrix& m : c) {
      if (!detail::all_finite(m)) {
        out.status = MapStatus::not_finite;
        return std::nullopt;
      }
    }
    if (!detail::all_finite(q_min) || !detail::all_finite(q_max) || !(q_min.array() <= q_max.array()).all()) {
      out.status = MapStatus::out_of_range;
      return std::nullopt;
    }
    PoseMap pm(c, q_min, q_max);
    constexpr int g = grid_points();
    std::int64_t total = 1;
    for (int j = 0; j < N; ++j) total *= g;
    for (std::int64_t k = 0; k < total; ++k) {
      JointVector q;
      std::int64_t rest = k;
      for (int j = 0; j < N; ++j) {
        const auto step = static_cast<int>(rest % g);
        rest /= g;
        q(j) = q_min(j) + (q_max(j) - q_min(j)) * (static_cast<Scalar>(step) / static_cast<Scalar>(g - 1));
      }
      MapStatus s = MapStatus::ok;
      const std::optional<Map> m = pm.at(q, &s);
      ++out.poses;
      if (!m) {
        out.status = s;
        out.pose = q;
        return std::nullopt;
      }
      if (m->w_ratio() > out.max_w_ratio) out.max_w_ratio = m->w_ratio();
    }
    pm.max_w_ratio_ = out.max_w_ratio;
    return pm;
  }

  /// R(q) [m].
  [[nodiscard]] RMatrix R(const JointVector& q) const noexcept {
    RMatrix r = c_[static_cast<std::size_t>(Order)];
    for (int k = Order - 1; k >= 0; --k) r = q.asDiagonal() * r + c_[static_cast<std::size_t>(k)];
    return r;
  }

  /// The map at pose q [rad]; nothing (and `status`) where R(q) is refused.
  /// Built as the controller's tick builds it (TendonMap::assign), so that
  /// create() checks the range with the tick's arithmetic.
  [[nodiscard]] std::optional<Map> at(const JointVector& q, MapStatus* status = nullptr) const noexcept {
    Map m;
    const MapStatus s = m.assign(R(q));
    if (status != nullptr) *status = s;
    if (s != MapStatus::ok) return std::nullopt;
    return m;
  }

  /// sum_j integral_0^{q_j} R_ji, per tendon [m]: how much the path of each
  /// tendon over the joints shortens from q = 0 to q, so that a tendon's
  /// stretch is x_i minus it (for constant arms, R^T q).
  [[nodiscard]] TendonVector length_change(const JointVector& q) const noexcept {
    // integral_0^q sum_c C_c q^c = sum_c C_c q^(c+1) / (c+1), by Horner in q.
    RMatrix acc = c_[static_cast<std::size_t>(Order)] / static_cast<Scalar>(Order + 1);
    for (int k = Order - 1; k >= 0; --k)
      acc = q.asDiagonal() * acc + c_[static_cast<std::size_t>(k)] / static_cast<Scalar>(k + 1);
    return (q.asDiagonal() * acc).colwise().sum().transpose();
  }

  /// (15) over the range: ok if f_max >= f_min times the largest w ratio of
  /// create()'s grid (check_limits() of the TDA at each of those poses).
  [[nodiscard]] LimitsStatus check_limits(const TensionLimits<Scalar>& limits) const noexcept {
    if (!std::isfinite(limits.f_min) || !std::isfinite(limits.f_max)) return LimitsStatus::not_finite;
    if (limits.f_min < Scalar(0)) return LimitsStatus::negative_f_min;
    if (!(limits.f_min < limits.f_max)) return LimitsStatus::f_min_not_below_f_max;
    if (!(limits.f_max >= limits.f_min * max_w_ratio_)) return LimitsStatus::breaks_condition_15;
    return LimitsStatus::ok;
  }

  const Coefficients& coefficients() const noexcept { return c_; }
  const JointVector& q_min() const noexcept { return q_min_; }
  const JointVector& q_max() const noexcept { return q_max_; }
  /// The largest max w / min w over create()'s grid.
  Scalar max_w_ratio() const noexcept { return max_w_ratio_; }
  /// True when every coefficient above the constant one is zero: R does not
  /// change with the pose.
  bool constant() const noexcept {
    for (int k = 1; k <= Order; ++k)
      if (!c_[static_cast<std::size_t>(k)].isZero(Scalar(0))) return false;
    return true;
  }

 private:
  PoseMap(const Coefficients& c, const JointVector& q_min, const JointVector& q_max) noexcept
      : c_(c), q_min_(q_min), q_max_(q_max) {}

  Coefficients c_;
  JointVector q_min_, q_max_;
  Scalar max_w_ratio_ = Scalar(0);
};

}  // namespace tendon
