#pragma once
/// \file
/// The tendon-space law of section 6, (20)(21):
///   f_d = P^-1 (alpha tau_d; t_d)  (the TDA's tensions),
///   u   = -k_p (f - f_d) - k_d xdot,
/// an independent tension servo per tendon. With (22) its closed loop
/// couples the joints through R R^T (27).

#include <cmath>

#include "tendon/controller.hpp"

namespace tendon {

/// Gains of the tendon-space law (21).
template <class Scalar = double>
struct TendonSpaceGains {
  Scalar kp = Scalar(0);  ///< tension gain k_p [V/N]
  Scalar kd = Scalar(0);  ///< damping on the actuator velocity [V·s/m]

  /// The table of these fields, as JointSpaceGains::fields().
  static constexpr auto fields() noexcept {
    // clang-format off
    return std::make_tuple(
        field("gains", "kp", "V/N", FieldRule::positive, ControllerConfigStatus::kp_not_positive, [](auto& c) -> auto& { return c.gains.kp; }),
        field("gains", "kd", "V·s/m", FieldRule::non_negative, ControllerConfigStatus::negative_gain, [](auto& c) -> auto& { return c.gains.kd; }));
    // clang-format on
  }
};

/// The tendon-space law (20)(21), the part of TendonSpaceController that differs.
template <int N, class Scalar>
struct TendonSpaceLaw {
  static constexpr int kJoints = N;
  using Gains = TendonSpaceGains<Scalar>;
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;

  /// M = I / k_p, the inverse of the law's tension feedback (the tension
  /// floor's prediction, FloorSettings).
  template <bool Unrolled = false>
  static Eigen::Matrix<Scalar, N + 1, N + 1> tension_compliance(const Gains& g,
                                                                const TendonMap<N, Scalar>& /*map*/) noexcept {
    const Scalar inverse = g.kp > Scalar(0) ? Scalar(1) / g.kp : Scalar(0);
    return Eigen::Matrix<Scalar, N + 1, N + 1>::Identity() * inverse;
  }

  /// -k_p (f - f_d) of (21); (20)'s P^-1 (alpha tau_d; t_d) is the TDA's f_d.
  template <class Output>
  static TendonVector command(const Gains& g, const TendonMap<N, Scalar>& /*map*/, const TendonVector& tension,
                              const Output& out, SolveStatus /*solve*/) noexcept {
    return -g.kp * (tension - out.f_d);
  }
};

/// The tendon-space controller (20)(21), the conventional baseline.
template <int N, class Scalar = double>
using TendonSpaceController = Controller<TendonSpaceLaw<N, Scalar>>;
/// A 3-joint finger in double.
using TendonSpaceController3d = TendonSpaceController<3, double>;
/// A 3-joint finger in float, the firmware shape.
using TendonSpaceController3f = TendonSpaceController<3, float>;

}  // namespace tendon
