#pragma once
/// \file
/// The R2 index finger's controller (examples/firmware/r2_finger.hpp) on a
/// canned sensor log (sensor_log.hpp, with its NaN): what the self-test
/// runs and compares with the host, tick by tick, and counts. Host and
/// target code; no I/O, no heap.

#include <optional>

#include <tendon/tendon.hpp>

#include "r2_finger.hpp"
#include "sensor_log.hpp"

namespace fw {

/// The controller of the images and its place in the sensor log.
template <class S>
class ControlLoop {
 public:
  using Controller = tendon::JointSpaceController<3, S>;
  using Output = typename Controller::Output;

  /// Builds map, tension distribution and controller; false if any was
  /// refused (none is, for these constants).
  bool init() noexcept {
    sample_ = 0;
    controller_ = r2_controller<S>();
    reference_ = r2_reference<S>();
    return controller_.has_value();
  }

  /// One tick: reads the next sensor sample, runs the controller, writes
  /// everything it produced (motor voltages in out.u) and returns its status.
  tendon::ControlStatus tick(Output& out) noexcept {
    if (!controller_) {
      out = Output{};
      return tendon::ControlStatus::reference_fault;
    }
    const auto in = sensor_sample<S>(sample_);
    sample_ = sample_ + 1 == kSensorSamples ? 0 : sample_ + 1;
    return controller_->update(in, reference_, out);
  }

  const Controller& controller() const noexcept { return *controller_; }
  const tendon::ControllerReference<3, S>& reference() const noexcept { return reference_; }
  int next_sample() const noexcept { return sample_; }

 private:
  std::optional<Controller> controller_;
  tendon::ControllerReference<3, S> reference_;
  int sample_ = 0;
};

}  // namespace fw
