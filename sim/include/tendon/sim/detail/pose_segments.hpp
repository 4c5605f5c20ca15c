#pragma once
/// \file
/// The fast integrator of tendon::sim::Plant where the moment arms change
/// with the pose (host only, internal). Over a segment the equations are
/// split into the linear model of the arms at the centre of the pose's bin,
/// solved exactly, and what that model leaves out, r(y) (the tensions and
/// torques the arms' change adds, PlantDynamics::residual), taken as an
/// input that changes linearly over the segment: a prediction with r held
/// at its start value, then a correction with r's slope from the predicted
/// end. The transitions are computed for the bins the finger visits and
/// kept in a table of fixed size. How and why:
/// docs/plant.md#integration-the-fast-plant-and-the-reference.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tendon/sim/detail/exact_segments.hpp"
#include "tendon/sim/detail/plant_dynamics.hpp"
#include "tendon/sim/detail/runge_kutta.hpp"

namespace tendon::sim::detail {

template <int N>
class PoseSegments {
 public:
  using Dynamics = PlantDynamics<N>;
  static constexpr int kStateSize = Dynamics::kStateSize;
  static constexpr int kInputSize = Dynamics::kInputSize;
  static constexpr int kResidualSize = Dynamics::kResidualSize;
  /// [y; u, tau_e; r; dr/dt], what a transition multiplies.
  static constexpr int kAugmentedSize = kStateSize + kInputSize + 2 * kResidualSize;
  /// Bins whose transitions are kept; the least recently used one makes
  /// room for a new one.
  static constexpr int kTableSize = 32;
  /// A bin spans at most this fraction of the largest moment arm at q = 0
  /// in each arm's change across it (its half-width times the bound on the
  /// arm's slope)...
  static constexpr double kArmChange = 0.05;
  /// ... and at most this much of each joint's angle [rad].
  static constexpr double kWidestBin = 0.25;
  /// [Phi Gamma_u Gamma_0 Gamma_1] of one segment.
  using Transition = Eigen::Matrix<double, kStateSize, kAugmentedSize>;

  bool built() const noexcept { return length_ > 0.0; }

  /// Segments of segment_length(longest, mode_bound), as ExactSegments; bins of each joint's angle from the arms'
  /// slopes over
  /// [-q_bound, q_bound] [rad]. Allocates the table (construction).
  void build(const Dynamics& d, double longest, double mode_bound, double q_bound) {
    length_ = segment_length(longest, mode_bound);
    double largest = 0.0;
    for (int k = 0; k < Dynamics::kTendons; ++k)
      for (int j = 0; j < N; ++j) largest = std::fmax(largest, std::abs(d.moment_arm(k, j)));
    for (int j = 0; j < N; ++j) {
      const double slope = d.arm_slope_bound(j, q_bound);
      double w = slope > 0.0 ? 2.0 * kArmChange * largest / slope : kWidestBin;
      width_[static_cast<std::size_t>(j)] = w < kWidestBin ? w : kWidestBin;
    }
    d.residual_model(residual_input_);
    table_.assign(static_cast<std::size_t>(kTableSize), Entry{});
    used_ = 0;
    last_ = 0;
    clock_ = 0;
  }

  /// Advances y by dt [s] under the inputs: segments of the length build() chose, then a
  /// Runge-Kutta remainder. Counts as ExactSegments::step does.
  void step(const Dynamics& d, RungeKutta4<N>& rk4, const double* input, const typename Dynamics::HoldMask& held,
            double max_substep, double dt, double* y, std::uint64_t& exact_count, std::uint64_t& rk4_count) noexcept {
    double count = std::floor(dt / length_ * (1.0 + 1e-12));
    if (count > ExactSegments<N>::kMaxSegmentsPerStep) count = ExactSegments<N>::kMaxSegmentsPerStep;
    const auto n = static_cast<std::int64_t>(count);
    bool known = false;  // y is the end of an exact segment of this step, checked
    for (std::int64_t s = 0; s < n; ++s)
      known = segment(d, rk4, input, held, max_substep, known, y, exact_count, rk4_count);
    const double rest = dt - count * length_;
    if (rest > 1e-12 * dt) {
      rk4.span(d, input, held, max_substep, rest, y);
      ++rk4_count;
    }
  }

 private:
  using Bin = std::array<long, static_cast<std::size_t>(N)>;
  struct Entry {
    Bin bin{};
    std::uint64_t used = 0;  // the clock when last used
    typename Dynamics::ArmTable arms = {};
    Transition transition = Transition::Zero();
  };

  // The bin of the pose in y, and its entry (computed if not kept).
  const Entry& entry(const Dynamics& d, const double* y) noexcept {
    Bin bin;
    for (int j = 0; j < N; ++j) {
      double b = std::floor(y[Dynamics::kFirstAngle + j] / width_[static_cast<std::size_t>(j)] + 0.5);
      b = b > 1e9 ? 1e9 : (b < -1e9 ? -1e9 : b);  // NaN never reaches here: linear() refused it
      bin[static_cast<std::size_t>(j)] = static_cast<long>(b);
    }
    ++clock_;
    if (used_ > 0 && table_[last_].bin == bin) {  // most segments stay in the bin of the one before
      table_[last_].used = clock_;
      return table_[last_];
    }
    std::size_t oldest = 0;
    for (std::size_t e = 0; e < used_; ++e) {
      if (table_[e].bin == bin) {
        table_[e].used = clock_;
        last_ = e;
        return table_[e];
      }
      if (table_[e].used < table_[oldest].used) oldest = e;
    }
    const std::size_t at = used_ < table_.size() ? used_++ : oldest;
    fill(d, bin, table_[at]);
    last_ = at;
    return table_[at];
  }

  // The transition of a segment on the linear model at the bin's centre.
  void fill(const Dynamics& d, const Bin& bin, Entry& e) noexcept {
    e.bin = bin;
    e.used = clock_;
    double q[array_size(N)];
    for (int j = 0; j < N; ++j)
      q[j] = static_cast<double>(bin[static_cast<std::size_t>(j)]) * width_[static_cast<std::size_t>(j)];
    d.arms_at(q, e.arms);
    typename Dynamics::StateMatrix a;
    typename Dynamics::InputMatrix b;
    d.linear_model(e.arms, a, b);
    using Augmented = Eigen::Matrix<double, kAugmentedSize, kAugmentedSize>;
    constexpr int kS = kStateSize, kU = kInputSize, kR = kResidualSize;
    const double h = length_;
    Augmented x = Augmented::Zero();
    x.template block<kS, kS>(0, 0) = a * h;
    x.template block<kS, kU>(0, kS) = b * h;
    x.template block<kS, kR>(0, kS + kU) = residual_input_ * h;
    x.template block<kR, kR>(kS + kU, kS + kU + kR) = Eigen::Matrix<double, kR, kR>::Identity() * h;
    e.transition = balanced_exponential(x).template topRows<kS>();
  }

  // One segment: exact on the bin's linear model with r predicted and
  // corrected if the start, the prediction and the end are linear
  // (ExactSegments::linear), else Runge-Kutta sub-steps from its start.
  // start_checked: y is known linear (the end of an exact segment of this
  // step). True if exact.
  bool segment(const Dynamics& d, RungeKutta4<N>& rk4, const double* input, const typename Dynamics::HoldMask& held,
               double max_substep, bool start_checked, double* y, std::uint64_t& exact_count,
               std::uint64_t& rk4_count) noexcept {
    constexpr int kS = kStateSize, kU = kInputSize, kR = kResidualSize;
    const double h = length_;
    if (start_checked || ExactSegments<N>::linear(d, y, input, h)) {
      const Entry& e = entry(d, y);
      // [y; u, tau_e; r(y)]: the prediction holds r (its slope 0).
      constexpr int kHeld = kS + kU + kR;
      double z[array_size(kHeld)];
      for (int i = 0; i < kS; ++i) z[i] = y[i];
      for (int i = 0; i < kU; ++i) z[kS + i] = input[i];
      d.residual(e.arms, y, z + kS + kU);
      double next[array_size(kStateSize)];
      Eigen::Map<Eigen::Matrix<double, kS, 1>> end(next);
      end.noalias() = e.transition.template leftCols<kHeld>() * Eigen::Map<const Eigen::Matrix<double, kHeld, 1>>(z);
      if (ExactSegments<N>::linear(d, next, input, h)) {
        double r1[array_size(kResidualSize)];
        d.residual(e.arms, next, r1);
        double slope[array_size(kResidualSize)];
        for (int i = 0; i < kR; ++i) slope[i] = (r1[i] - z[kS + kU + i]) / h;
        end.noalias() += e.transition.template rightCols<kR>() * Eigen::Map<const Eigen::Matrix<double, kR, 1>>(slope);
        if (ExactSegments<N>::linear(d, next, input, h)) {
          for (int i = 0; i < kS; ++i) y[i] = next[i];
          ++exact_count;
          return true;
        }
      }
    }
    rk4.span(d, input, held, max_substep, h, y);
    ++rk4_count;
    return false;
  }

  double length_ = 0.0;
  std::array<double, static_cast<std::size_t>(N)> width_{};
  typename Dynamics::ResidualMatrix residual_input_ = Dynamics::ResidualMatrix::Zero();
  std::vector<Entry> table_;
  std::size_t used_ = 0;
  std::size_t last_ = 0;  // the entry the last segment used
  std::uint64_t clock_ = 0;
};

}  // namespace tendon::sim::detail
