#pragma once
/// \file
/// The stiffness law (22) that wraps either torque controller, and the
/// choice between it and a direct torque reference.

#include <Eigen/Core>

namespace tendon {

/// How the desired joint torque of a tick is formed.
enum class ControlMode {
  stiffness,  ///< tau_d = -K (q - q_d) (22), plus the integrator when on
  torque,     ///< tau_d given directly
};

/// Name of a ControlMode (static storage, never null).
constexpr const char* to_string(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::stiffness: return "stiffness";
    case ControlMode::torque: return "torque";
  }
  return "unknown";
}

/// Stiffness law (22): tau_d = -K (q - q_d), K diagonal.
///
/// \param stiffness  diagonal of K [N·m/rad]
/// \param q          joint angles [rad]
/// \param q_d        reference joint angles [rad]
/// \return desired joint torques [N·m]
template <int N, class Scalar>
Eigen::Matrix<Scalar, N, 1> stiffness_torque(const Eigen::Matrix<Scalar, N, 1>& stiffness,
                                             const Eigen::Matrix<Scalar, N, 1>& q,
                                             const Eigen::Matrix<Scalar, N, 1>& q_d) noexcept {
  return -stiffness.cwiseProduct(q - q_d);
}

}  // namespace tendon
