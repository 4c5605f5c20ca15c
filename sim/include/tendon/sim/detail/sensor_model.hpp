#pragma once
/// \file
/// The sensor model of tendon::sim::Plant (host only, internal): gain, bias,
/// Gaussian noise, quantisation, the load cells' full scale, the velocity by
/// position difference, and the injected faults. The model: docs/plant.md#model.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/plant_config.hpp"
#include "tendon/sim/sensors.hpp"

namespace tendon::sim {
template <int N>
struct PlantState;
}  // namespace tendon::sim

namespace tendon::sim::detail {

/// The readings, the noise generator and the faults of one plant's sensors.
template <int N>
class SensorModel {
 public:
  static constexpr int kTendons = N + 1;
  static constexpr std::size_t kChannels = 4;  // the enumerators of SensorChannel

  /// Reseeds the noise (a reset plant repeats its noise) and heals every
  /// sensor.
  void reset(std::uint64_t seed) noexcept {
    generator_.seed(seed);
    has_spare_normal_ = false;
    clear_faults();
  }

  /// The readings of the last refresh().
  const SensorReadings<N>& readings() const noexcept { return readings_; }

  /// Makes sensor `index` of `channel` faulty from the next refresh on (a
  /// stuck sensor repeats its present reading). False, and nothing changed,
  /// if index is out of range.
  bool set_fault(SensorChannel channel, int index, const SensorFault& fault) noexcept {
    if (!in_range(channel, index)) return false;
    const auto c = static_cast<std::size_t>(channel);
    const auto i = static_cast<std::size_t>(index);
    faults_[c][i] = fault;
    stuck_[c][i] = reading(channel, index);
    return true;
  }
  /// Heals every sensor.
  void clear_faults() noexcept {
    for (auto& channel : faults_) channel.fill(SensorFault{});
  }
  /// The fault of one sensor (a healthy one if index is out of range).
  SensorFault fault(SensorChannel channel, int index) const noexcept {
    if (!in_range(channel, index)) return SensorFault{};
    return faults_[static_cast<std::size_t>(channel)][static_cast<std::size_t>(index)];
  }

  /// New readings of the true state `truth`; dt [s] is the time since the
  /// last readings (0 after a reset or a set_* call: the velocity reading is
  /// then the true velocity's, not a difference).
  void refresh(const SensorConfig<N>& config, const PlantState<N>& truth, double dt) noexcept {
    const double full_scale = config.tension_full_scale;
    for (int k = 0; k < kTendons; ++k) {
      double f = imperfect(truth.tension(k), config.tension, k);
      f = f > full_scale ? full_scale : (f < -full_scale ? -full_scale : f);
      readings_.tension(k) = apply_fault(SensorChannel::tension, k, quantize(f, config.tension.resolution(k)));
      const double previous_position = readings_.actuator_position(k);
      const double x = imperfect(truth.x(k), config.actuator_position, k);
      readings_.actuator_position(k) =
          apply_fault(SensorChannel::actuator_position, k, quantize(x, config.actuator_position.resolution(k)));
      double velocity = truth.xdot(k);
      if (config.velocity_from_position && dt > 0.0)
        velocity = (readings_.actuator_position(k) - previous_position) / dt;
      const double v = imperfect(velocity, config.actuator_velocity, k);
      readings_.actuator_velocity(k) =
          apply_fault(SensorChannel::actuator_velocity, k, quantize(v, config.actuator_velocity.resolution(k)));
    }
    for (int j = 0; j < N; ++j) {
      const double q = imperfect(truth.q(j), config.joint_angle, j);
      readings_.joint_angle(j) =
          apply_fault(SensorChannel::joint_angle, j, quantize(q, config.joint_angle.resolution(j)));
    }
    readings_.time = truth.time;
  }

 private:
  static bool in_range(SensorChannel channel, int index) noexcept {
    const int size = channel == SensorChannel::joint_angle ? N : kTendons;
    return index >= 0 && index < size;
  }

  // Standard normal deviate (Box-Muller; the generator's output is fixed by
  // the standard, so traces repeat across platforms up to libm).
  double normal() noexcept {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    constexpr double kTwoToMinus53 = 1.0 / 9007199254740992.0;
    const double u1 = 1.0 - static_cast<double>(generator_() >> 11) * kTwoToMinus53;  // (0, 1]
    const double u2 = static_cast<double>(generator_() >> 11) * kTwoToMinus53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_normal_ = r * std::sin(2.0 * kPi * u2);
    has_spare_normal_ = true;
    return r * std::cos(2.0 * kPi * u2);
  }

  static double quantize(double v, double step) noexcept { return step > 0.0 ? step * std::round(v / step) : v; }

  // gain * truth + bias + noise.
  template <int Size>
  double imperfect(double truth, const SensorChannelConfig<Size>& c, int i) noexcept {
    double v = c.gain(i) * truth + c.bias(i);
    if (c.noise_stddev(i) > 0.0) v += c.noise_stddev(i) * normal();
    return v;
  }

  double apply_fault(SensorChannel channel, int index, double healthy) const noexcept {
    const auto c = static_cast<std::size_t>(channel);
    const auto i = static_cast<std::size_t>(index);
    switch (faults_[c][i].kind) {
      case SensorFaultKind::none: return healthy;
      case SensorFaultKind::stuck: return stuck_[c][i];
      case SensorFaultKind::not_a_number: return std::numeric_limits<double>::quiet_NaN();
      case SensorFaultKind::offset: return healthy + faults_[c][i].offset;
    }
    return healthy;
  }

  double reading(SensorChannel channel, int index) const noexcept {
    switch (channel) {
      case SensorChannel::tension: return readings_.tension(index);
      case SensorChannel::actuator_position: return readings_.actuator_position(index);
      case SensorChannel::actuator_velocity: return readings_.actuator_velocity(index);
      case SensorChannel::joint_angle: return readings_.joint_angle(index);
    }
    return 0.0;
  }

  SensorReadings<N> readings_;
  // Per channel, per sensor (joint_angle uses the first N).
  std::array<std::array<SensorFault, static_cast<std::size_t>(kTendons)>, kChannels> faults_{};
  std::array<std::array<double, static_cast<std::size_t>(kTendons)>, kChannels> stuck_{};
  std::mt19937_64 generator_;
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
};

}  // namespace tendon::sim::detail
