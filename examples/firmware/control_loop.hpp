#pragma once
/// \file
/// One 1 kHz control tick on the R2 index finger: the joint-space
/// controller (30) in stiffness mode (22), the exact tension distribution
/// inside, on the next reading of the fixed sensor log. It is what the
/// SysTick handler of fw_control runs, and what the self-test runs and
/// compares with the host. Host and target code; no I/O, no heap.

#include <optional>

#include <tendon/tendon.hpp>

#include "sensor_log.hpp"

namespace fw {

/// Tension limits of the paper's R2 simulation, section 5.2 [N].
template <class S>
tendon::TensionLimits<S> r2_limits() noexcept {
  return {S(8.9f), S(178.0f)};
}

/// Configuration of the joint-space law for the R2 index finger (the gains
/// of the library's controller benchmark), with the limited-range
/// integrator on.
template <class S>
typename tendon::JointSpaceController<3, S>::Config r2_joint_config() noexcept {
  typename tendon::JointSpaceController<3, S>::Config c;
  c.gains.kp.setConstant(S(8529.0f));          // [V/(N·m^2)]
  c.gains.kp_internal = S(0.27f);              // [V/N]
  c.gains.kd = S(320.0f);                      // [V·s/m]
  c.stiffness.k << S(0.3f), S(0.2f), S(0.2f);  // [N·m/rad]
  c.stiffness.ki = S(0.5f);                    // [N·m/(rad·s)]
  c.stiffness.integrator_limit = S(0.05f);     // [N·m]
  c.safety.u_max = S(24.0f);                   // [V]
  c.dt = S(0.001f);                            // [s]
  return c;
}

/// The controller of the firmware images and its place in the sensor log.
template <class S>
class ControlLoop {
 public:
  using Controller = tendon::JointSpaceController<3, S>;
  using Output = typename Controller::Output;

  /// Builds map, tension distribution and controller; false if any was
  /// refused (none is, for these constants).
  bool init() noexcept {
    sample_ = 0;
    const auto map = tendon::presets::r2_index<S>();
    if (!map) return false;
    const auto tda = tendon::TensionDistribution<3, S>::create(*map, r2_limits<S>());
    if (!tda) return false;
    controller_ = Controller::create(*tda, r2_joint_config<S>());
    reference_.mode = tendon::ControlMode::stiffness;
    reference_.q_d << S(0.0f), S(0.785f), S(1.571f);  // [rad]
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
