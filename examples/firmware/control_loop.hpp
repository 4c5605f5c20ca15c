#pragma once
/// \file
/// One 1 kHz control tick on the R2 index finger: what the SysTick handler
/// of fw_control runs, and what the self-test runs and compares with the
/// host. Host and target code; no I/O, no heap.

#include <optional>

#include <tendon/tendon.hpp>

#include "sensor_log.hpp"

namespace fw {

/// The controller of the firmware images and its fixed sensor log.
template <class S>
class ControlLoop {
 public:
  using Map = tendon::TendonMap<3, S>;
  using JointVector = typename Map::JointVector;
  using TendonVector = typename Map::TendonVector;

  /// Builds the map; false if it was refused (it never is for (18)).
  bool init() noexcept {
    map_ = tendon::presets::r2_index<S>();
    sample_ = 0;
    return map_.has_value();
  }

  /// One tick: reads the next sensor sample, writes the motor commands
  /// into u. Returns false for a tick that could not run.
  bool tick(TendonVector& u) noexcept {
    if (!map_) return false;
    const SensorSample<S> s = sensor_sample<S>(sample_);
    sample_ = (sample_ + 1) % kSensorSamples;
    JointVector q_d;
    q_d << S(0.1), S(0.4), S(0.3);
    const JointVector tau = S(2) * (q_d - s.joint_angle);
    const TendonVector f_d = map_->tensions(tau, S(30));
    u = (S(0.05) * (f_d - s.tension)).cwiseMax(S(-10)).cwiseMin(S(10));
    return true;
  }

 private:
  std::optional<Map> map_;
  int sample_ = 0;
};

}  // namespace fw
