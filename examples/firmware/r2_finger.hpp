#pragma once
/// \file
/// The R2 index finger of the paper's simulation, as fw_control and
/// fw_hand run it: the map (18), the tension limits of section 5.2, and the
/// joint-space law (30) in stiffness mode (22) with the limited-range
/// integrator and the exact tension distribution inside. Host and target
/// code; no I/O, no heap.

#include <optional>

#include <tendon/tendon.hpp>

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

/// The R2 index finger's controller: map, tension distribution and
/// joint-space law; nothing if any was refused (none is, for these constants).
template <class S>
std::optional<tendon::JointSpaceController<3, S>> r2_controller() noexcept {
  const auto map = tendon::presets::r2_index<S>();
  if (!map) return std::nullopt;
  const auto tda = tendon::TensionDistribution<3, S>::create(*map, r2_limits<S>());
  if (!tda) return std::nullopt;
  return tendon::JointSpaceController<3, S>::create(*tda, r2_joint_config<S>());
}

/// The pose the images hold: stiffness mode towards q_d [rad].
template <class S>
tendon::ControllerReference<3, S> r2_reference() noexcept {
  tendon::ControllerReference<3, S> ref;
  ref.mode = tendon::ControlMode::stiffness;
  ref.q_d << S(0.0f), S(0.785f), S(1.571f);
  return ref;
}

}  // namespace fw
