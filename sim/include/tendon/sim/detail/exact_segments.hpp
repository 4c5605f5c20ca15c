#pragma once
/// \file
/// The fast integrator of tendon::sim::Plant (host only, internal): the
/// exact solution of the plant's linear equations over segments of fixed
/// lengths, y(h) = Phi y(0) + Gamma [u; tau_e] with [Phi Gamma; 0 I] =
/// exp([A B; 0 0] h), and the reference's Runge-Kutta sub-steps wherever
/// the equations are not linear. How and why: docs/plant.md#integration-the-fast-plant-and-the-reference.

#include <array>
#include <cmath>
#include <cstdint>

#include <Eigen/Core>
#include <unsupported/Eigen/MatrixFunctions>

#include "tendon/sim/detail/plant_dynamics.hpp"
#include "tendon/sim/detail/runge_kutta.hpp"

namespace tendon::sim::detail {

/// Powers of two d such that diag(d)^-1 x diag(d) has each row and the
/// column of the same index of comparable 1-norms off the diagonal (Parlett
/// and Reinsch's balancing, as LAPACK's gebal without permutations). The
/// similarity is exact, and it keeps a matrix exponential accurate entry by
/// entry where the entries span many orders of magnitude, as the plant's do.
template <int Size>
Eigen::Matrix<double, Size, 1> balancing_scale(Eigen::Matrix<double, Size, Size> x) noexcept {
  Eigen::Matrix<double, Size, 1> d = Eigen::Matrix<double, Size, 1>::Ones();
  bool changed = true;
  for (int sweep = 0; changed && sweep < 100; ++sweep) {
    changed = false;
    for (int i = 0; i < Size; ++i) {
      double c = 0.0, r = 0.0;
      for (int j = 0; j < Size; ++j) {
        if (j == i) continue;
        c += std::abs(x(j, i));
        r += std::abs(x(i, j));
      }
      if (!(c > 0.0) || !(r > 0.0) || !std::isfinite(c + r)) continue;
      const double total = c + r;
      double f = 1.0;
      while (c < r / 2.0) {
        f *= 2.0;
        c *= 4.0;
      }
      while (c > r * 2.0) {
        f /= 2.0;
        c /= 4.0;
      }
      if ((c + r) / f < 0.95 * total) {
        changed = true;
        d(i) *= f;
        x.col(i) *= f;
        x.row(i) /= f;
      }
    }
  }
  return d;
}

/// exp(x), through the balancing of balancing_scale(): Eigen's exponential
/// (a Pade approximant with scaling and squaring) of the balanced matrix,
/// scaled back.
template <int Size>
Eigen::Matrix<double, Size, Size> balanced_exponential(const Eigen::Matrix<double, Size, Size>& x) noexcept {
  using Square = Eigen::Matrix<double, Size, Size>;
  const Eigen::Matrix<double, Size, 1> scale = balancing_scale(x);
  const Square balanced = scale.cwiseInverse().asDiagonal() * x * scale.asDiagonal();
  return scale.asDiagonal() * balanced.exp() * scale.cwiseInverse().asDiagonal();
}

/// The longest segment: `longest` [s] halved until at most 0.3 / mode_bound
/// (mode_bound the bound on the finger's mechanical modes [rad/s]).
inline double segment_length(double longest, double mode_bound) noexcept {
  double top = longest;
  while (mode_bound > 0.0 && top * mode_bound > 0.3) top *= 0.5;
  return top;
}

/// The segments' transitions [Phi Gamma], computed once, and a step made of
/// them.
template <int N>
class ExactSegments {
 public:
  using Dynamics = PlantDynamics<N>;
  static constexpr int kStateSize = Dynamics::kStateSize;
  static constexpr int kInputSize = Dynamics::kInputSize;
  /// [y; u, tau_e], what a transition multiplies.
  static constexpr int kAugmentedSize = kStateSize + kInputSize;
  /// The longest segment and up to seven halvings.
  static constexpr int kMaxLevels = 8;
  /// Most segments of the longest length one step takes.
  static constexpr double kMaxSegmentsPerStep = 1.0e7;
  /// A segment is solved exactly only if, at both its ends, every tension
  /// is at least this [N]...
  static constexpr double kTensionMargin = 0.5;
  /// ... and every current, and the current the voltage drives, is within
  /// this fraction of the current limit.
  static constexpr double kCurrentMargin = 0.95;
  /// [Phi Gamma] of one segment: kStateSize x kAugmentedSize.
  using Transition = Eigen::Matrix<double, kStateSize, kAugmentedSize>;

  ExactSegments() noexcept {
    for (Transition& t : transition_) t.setZero();
  }

  /// Whether build() has run (a plant with sheath friction, or the
  /// reference, has no segments).
  bool built() const noexcept { return levels_ > 0; }
  /// Length of segment level l [s] (0: the longest).
  double length(int l) const noexcept { return length_[static_cast<std::size_t>(l)]; }
  /// The transition of segment level l.
  const Transition& transition(int l) const noexcept { return transition_[static_cast<std::size_t>(l)]; }
  int levels() const noexcept { return levels_; }

  /// Transitions for `longest` [s] halved until at most 0.3 / mode_bound
  /// (mode_bound the bound on the finger's mechanical modes [rad/s]), and
  /// its halvings down to `shortest` [s] (at most kMaxLevels): Eigen's
  /// exponential of the balanced matrix for the shortest, then squared
  /// upwards (exp(2 X) = exp(X)^2).
  void build(const Dynamics& d, double longest, double mode_bound, double shortest) {
    const double top = segment_length(longest, mode_bound);
    int levels = 1;
    double h_low = top;
    while (levels < kMaxLevels && h_low > shortest) {
      h_low *= 0.5;
      ++levels;
    }
    typename Dynamics::StateMatrix a;
    typename Dynamics::InputMatrix b;
    d.linear_model(a, b);
    using Augmented = Eigen::Matrix<double, kAugmentedSize, kAugmentedSize>;
    Augmented x = Augmented::Zero();
    x.template topLeftCorner<kStateSize, kStateSize>() = a * h_low;
    x.template topRightCorner<kStateSize, kInputSize>() = b * h_low;
    Augmented e = balanced_exponential(x);
    length_.fill(0.0);
    levels_ = levels;
    double h = h_low;
    for (int l = levels - 1; l >= 0; --l) {
      const auto at = static_cast<std::size_t>(l);
      length_[at] = h;
      transition_[at] = e.template topRows<kStateSize>();
      if (l > 0) {
        e = (e * e).eval();
        h *= 2.0;
      }
    }
    length_[0] = top;
  }

  /// Advances y by dt [s] under the inputs: segments of the longest length,
  /// then the halvings that fit, then a Runge-Kutta remainder of at most
  /// max_substep [s] sub-steps. Counts the segments solved exactly and the
  /// Runge-Kutta spans (segments that were not, and the remainder).
  void step(const Dynamics& d, RungeKutta4<N>& rk4, const double* input, const typename Dynamics::HoldMask& held,
            double max_substep, double dt, double* y, std::uint64_t& exact_count, std::uint64_t& rk4_count) noexcept {
    const double top = length_[0];
    double count = std::floor(dt / top * (1.0 + 1e-12));
    if (count > kMaxSegmentsPerStep) count = kMaxSegmentsPerStep;
    const auto n = static_cast<std::int64_t>(count);
    bool known = false;  // y is the end of an exact segment of this step, checked
    for (std::int64_t s = 0; s < n; ++s)
      known = segment(d, rk4, input, held, max_substep, 0, known, y, exact_count, rk4_count);
    double rest = dt - count * top;
    for (int l = 1; l < levels_; ++l) {
      const double h = length_[static_cast<std::size_t>(l)];
      if (rest >= h * (1.0 - 1e-12)) {
        known = segment(d, rk4, input, held, max_substep, l, known, y, exact_count, rk4_count);
        rest -= h;
      }
    }
    if (rest > 1e-12 * dt) {
      rk4.span(d, input, held, max_substep, rest, y);
      ++rk4_count;
    }
  }

  /// Whether the equations are linear at state y under the voltages of
  /// `input`, with the margins above, for a segment of h [s]: every tendon
  /// taut with room, every current with room, every joint farther from its
  /// limits and the surface than its speed covers in h.
  static bool linear(const Dynamics& d, const double* y, const double* input, double h) noexcept {
    for (int k = 0; k < Dynamics::kTendons; ++k) {
      const auto& a = d.actuator(k);
      const double s = d.stretch(y, k);
      if (!(s > 0.0)) return false;
      if (!(a.tendon_stiffness * s + a.tendon_damping * d.stretch_rate(y, k) >= kTensionMargin)) return false;
      const double i = y[Dynamics::kFirstCurrent + k];
      const double driven = (input[Dynamics::kFirstVoltage + k] -
                             a.back_emf_constant * y[Dynamics::kFirstVelocity + k] / a.transmission_ratio) /
                            a.resistance;
      const double room = kCurrentMargin * a.current_limit;
      if (!(std::abs(i) < room) || !(std::abs(driven) < room)) return false;
    }
    double p = -d.surface().offset;
    double pd = 0.0;
    for (int j = 0; j < N; ++j) {
      const auto& b = d.joint(j);
      const double q = y[Dynamics::kFirstAngle + j];
      const double reach = std::abs(y[Dynamics::kFirstAngleRate + j]) * h;
      if (!(q - reach > b.q_min) || !(q + reach < b.q_max)) return false;
      p += b.surface_normal * q;
      pd += b.surface_normal * y[Dynamics::kFirstAngleRate + j];
    }
    if (d.surface().enabled && !(p + std::abs(pd) * h < 0.0)) return false;
    return true;
  }

 private:
  // One segment of level l: exact if both ends are linear, else Runge-Kutta
  // sub-steps from its start. start_checked: y is known linear (the end of
  // an exact segment of this step, longer segments first). True if exact.
  bool segment(const Dynamics& d, RungeKutta4<N>& rk4, const double* input, const typename Dynamics::HoldMask& held,
               double max_substep, int l, bool start_checked, double* y, std::uint64_t& exact_count,
               std::uint64_t& rk4_count) noexcept {
    const auto at = static_cast<std::size_t>(l);
    const double h = length_[at];
    if (start_checked || linear(d, y, input, h)) {
      double z[array_size(kAugmentedSize)];
      for (int i = 0; i < kStateSize; ++i) z[i] = y[i];
      for (int i = 0; i < kInputSize; ++i) z[kStateSize + i] = input[i];
      double next[array_size(kStateSize)];
      Eigen::Map<Eigen::Matrix<double, kStateSize, 1>>(next).noalias() =
          transition_[at] * Eigen::Map<const Eigen::Matrix<double, kAugmentedSize, 1>>(z);
      if (linear(d, next, input, h)) {
        for (int i = 0; i < kStateSize; ++i) y[i] = next[i];
        ++exact_count;
        return true;
      }
    }
    rk4.span(d, input, held, max_substep, h, y);
    ++rk4_count;
    return false;
  }

  int levels_ = 0;
  std::array<double, kMaxLevels> length_{};
  std::array<Transition, kMaxLevels> transition_{};
};

}  // namespace tendon::sim::detail
