#pragma once
/// \file
/// The reference integrator of tendon::sim::Plant (host only, internal):
/// classical fourth-order Runge-Kutta sub-steps of the plant's equations,
/// the inputs held over each. Its step and stability: docs/plant.md#the-reference-runge-kutta-and-why-it-is-stable.

#include <cmath>
#include <cstdint>

#include "tendon/sim/detail/plant_dynamics.hpp"

namespace tendon::sim::detail {

/// Runge-Kutta sub-steps on a state vector y (its stages are kept here so
/// that a step allocates nothing).
template <int N>
class RungeKutta4 {
 public:
  using Dynamics = PlantDynamics<N>;
  static constexpr int kStateSize = Dynamics::kStateSize;
  /// Most sub-steps one span takes, whatever its length and sub-step.
  static constexpr double kMaxSubstepsPerSpan = 1.0e7;

  /// One sub-step of h [s] on y; the currents are then held within their
  /// limits.
  void substep(const Dynamics& d, const double* input, const typename Dynamics::HoldMask& held, double h,
               double* y) noexcept {
    const double half = 0.5 * h;
    d.derivative(y, input, held, k1_);
    for (int i = 0; i < kStateSize; ++i) stage_[i] = y[i] + half * k1_[i];
    d.derivative(stage_, input, held, k2_);
    for (int i = 0; i < kStateSize; ++i) stage_[i] = y[i] + half * k2_[i];
    d.derivative(stage_, input, held, k3_);
    for (int i = 0; i < kStateSize; ++i) stage_[i] = y[i] + h * k3_[i];
    d.derivative(stage_, input, held, k4_);
    const double sixth = h / 6.0;
    for (int i = 0; i < kStateSize; ++i) y[i] += sixth * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
    d.clamp_currents(y);
  }

  /// dt [s] on y as ceil(dt / max_substep) equal sub-steps.
  void span(const Dynamics& d, const double* input, const typename Dynamics::HoldMask& held, double max_substep,
            double dt, double* y) noexcept {
    double count = std::ceil(dt / max_substep * (1.0 - 1e-12));
    if (count < 1.0) count = 1.0;
    if (count > kMaxSubstepsPerSpan) count = kMaxSubstepsPerSpan;
    const auto n = static_cast<std::int64_t>(count);
    const double h = dt / static_cast<double>(n);
    for (std::int64_t s = 0; s < n; ++s) substep(d, input, held, h, y);
  }

 private:
  double k1_[array_size(kStateSize)] = {}, k2_[array_size(kStateSize)] = {}, k3_[array_size(kStateSize)] = {},
         k4_[array_size(kStateSize)] = {};
  double stage_[array_size(kStateSize)] = {};
};

}  // namespace tendon::sim::detail
