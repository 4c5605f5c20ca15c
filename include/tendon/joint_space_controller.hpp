#pragma once
/// \file
/// The joint-space law of section 7, (30):
///   u = -P^T K_p (tau_bar - tau_bar_d) - k_d xdot,
/// with K_p = diag(k_p1 .. k_pN, k_pi), tau_bar = P f from the measured
/// tensions (4) and tau_bar_d = (alpha tau_d; t_d) from the TDA. With (22)
/// its closed loop is decoupled and first order, one pole per joint (35).

#include <cmath>

#include "tendon/controller.hpp"

namespace tendon {

/// Gains of the joint-space law (30).
template <int N, class Scalar = double>
struct JointSpaceGains {
  /// Torque gain of each joint, the joint block of K_p [V/(N·m^2)]; joint j's
  /// pole in (35) is kp_j K_j / (G(0)^-1 + k_d).
  Eigen::Matrix<Scalar, N, 1> kp = Eigen::Matrix<Scalar, N, 1>::Zero();
  Scalar kp_internal = Scalar(0);  ///< internal-tension gain k_pi of K_p [V/N]
  Scalar kd = Scalar(0);           ///< damping on the actuator velocity [V·s/m]

  /// The table of these fields (settings_schema.hpp): a gain added above
  /// gets its row here, and the law uses it.
  static constexpr auto fields() noexcept {
    // clang-format off
    return std::make_tuple(
        field("gains", "kp", "V/(N·m^2)", FieldRule::positive, ControllerConfigStatus::kp_not_positive, [](auto& c) -> auto& { return c.gains.kp; }),
        field("gains", "kp_internal", "V/N", FieldRule::positive, ControllerConfigStatus::kp_internal_not_positive, [](auto& c) -> auto& { return c.gains.kp_internal; }),
        field("gains", "kd", "V·s/m", FieldRule::non_negative, ControllerConfigStatus::negative_gain, [](auto& c) -> auto& { return c.gains.kd; }));
    // clang-format on
  }
};

/// The joint-space law (30), the part of JointSpaceController that differs.
template <int N, class Scalar>
struct JointSpaceLaw {
  static constexpr int kJoints = N;
  using Gains = JointSpaceGains<N, Scalar>;
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;

  /// M = (P^T K_p P)^-1 = P^-1 K_p^-1 P^-T, the inverse of the law's
  /// tension feedback (the tension floor's prediction, FloorSettings);
  /// Unrolled for a pose-dependent finger, which forms it every tick.
  template <bool Unrolled = false>
  static Eigen::Matrix<Scalar, N + 1, N + 1> tension_compliance(const Gains& g,
                                                                const TendonMap<N, Scalar>& map) noexcept {
    TendonVector inverse_gain;
    for (int j = 0; j < N; ++j) inverse_gain(j) = g.kp(j) > Scalar(0) ? Scalar(1) / g.kp(j) : Scalar(0);
    inverse_gain(N) = g.kp_internal > Scalar(0) ? Scalar(1) / g.kp_internal : Scalar(0);
    const auto& pinv = map.P_inverse();
    // scaled(i, k) = P^-1(i, k) / kp_k, formed once; M is symmetric, so
    // its upper triangle is summed and mirrored. Element by element, not
    // Eigen's products (see TensionFloor).
    Eigen::Matrix<Scalar, N + 1, N + 1> scaled, m;
    detail::repeat<N + 1, Unrolled>([&](auto i_) {
      const int i = i_;
      detail::repeat<N + 1, Unrolled>([&](auto k_) {
        const int k = k_;
        scaled(i, k) = pinv(i, k) * inverse_gain(k);
      });
    });
    detail::repeat<N + 1, Unrolled>([&](auto i_) {
      const int i = i_;
      detail::repeat<N + 1, Unrolled>([&](auto j_) {
        const int j = j_;
        if (j < i) return;
        Scalar sum = Scalar(0);
        detail::repeat<N + 1, Unrolled>([&](auto k_) {
          const int k = k_;
          sum += scaled(i, k) * pinv(j, k);
        });
        m(i, j) = m(j, i) = sum;
      });
    });
    return m;
  }

  /// -P^T K_p (tau_bar - tau_bar_d) of (30); the damping term is shared.
  template <class Output>
  static TendonVector command(const Gains& g, const TendonMap<N, Scalar>& map, const TendonVector& tension,
                              const Output& out, SolveStatus solve) noexcept {
    // tau_bar - tau_bar_d = P f - (alpha tau_d; t_d); for a capped paper
    // iterate, whose tensions leave the limits, P f - P f_d with f_d clamped.
    typename TendonMap<N, Scalar>::AugmentedVector e = map.augmented_torques(tension);
    if (solve == SolveStatus::capped) {
      e -= map.augmented_torques(out.f_d);
    } else {
      e.template head<N>() -= out.tda.alpha * out.tau_d;
      e(N) -= out.tda.t + out.margin;
    }
    e.template head<N>() = e.template head<N>().cwiseProduct(g.kp);
    e(N) *= g.kp_internal;
    return -(map.P().transpose() * e);
  }
};

/// The joint-space controller (30), the recommended law.
template <int N, class Scalar = double>
using JointSpaceController = Controller<JointSpaceLaw<N, Scalar>>;
/// A 3-joint finger in double.
using JointSpaceController3d = JointSpaceController<3, double>;
/// A 3-joint finger in float, the firmware shape.
using JointSpaceController3f = JointSpaceController<3, float>;

}  // namespace tendon
