#pragma once
/// \file
/// The stiffness law (22) that wraps either torque controller.

#include <Eigen/Core>

namespace tendon {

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
