#pragma once
/// \file
/// Bounds on how fast the plant's modes are (host only, internal to
/// tendon::sim::Plant), which set the reference's Runge-Kutta sub-step and
/// the fast integrator's segment. Why they bound: docs/plant.md#the-reference-runge-kutta-and-why-it-is-stable.

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <Eigen/Core>

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/plant_config.hpp"

namespace tendon::sim::detail {

/// ||M^-1/2 D M^-1/2||_inf + sqrt(||M^-1/2 K M^-1/2||_inf) [rad/s], with M
/// the joint inertias and K, D a joint stiffness and damping: a bound on the
/// magnitude of every root of M s^2 + D s + K.
template <int N>
double joint_mode_bound(const PlantConfig<N>& c, const Eigen::Matrix<double, N, N>& stiffness,
                        const Eigen::Matrix<double, N, N>& damping) {
  const Eigen::Matrix<double, N, 1> scale = c.joint_inertia.cwiseSqrt().cwiseInverse();
  const double kn = (scale.asDiagonal() * stiffness * scale.asDiagonal()).cwiseAbs().rowwise().sum().maxCoeff();
  const double dn = (scale.asDiagonal() * damping * scale.asDiagonal()).cwiseAbs().rowwise().sum().maxCoeff();
  return dn + std::sqrt(kn);
}

/// The moment arms the bounds use: R when it is constant; else, entry by
/// entry, the largest |R_ji(q_j)| over 65 points of the joint's range (the
/// ends included), so that |R K R^T| stays below the bound's.
template <int N>
Eigen::Matrix<double, N, N + 1> bound_arms(const PlantConfig<N>& c) {
  bool constant = true;
  for (const auto& t : c.arm_terms) constant = constant && t.isZero(0.0);
  if (constant) return c.R;
  Eigen::Matrix<double, N, N + 1> e = Eigen::Matrix<double, N, N + 1>::Zero();
  for (int j = 0; j < N; ++j) {
    for (int p = 0; p <= 64; ++p) {
      const double q = c.q_min(j) + (c.q_max(j) - c.q_min(j)) * (p / 64.0);
      for (int i = 0; i < N + 1; ++i) {
        double r = 0.0;
        for (int k = static_cast<int>(c.arm_terms.size()); k >= 1; --k)
          r = (r + c.arm_terms[static_cast<std::size_t>(k - 1)](j, i)) * q;
        e(j, i) = std::max(e(j, i), std::abs(r + c.R(j, i)));
      }
    }
  }
  return e;
}

/// Bound on the finger's mechanical modes with every tendon taut and no
/// contact [rad/s] (omega_f, which sets the fast integrator's segment).
template <int N>
double finger_mode_bound(const PlantConfig<N>& c) {
  using JointMatrix = Eigen::Matrix<double, N, N>;
  const Eigen::Matrix<double, N, N + 1> r = bound_arms(c);
  const JointMatrix kq = r * c.tendon_stiffness.asDiagonal() * r.transpose();
  JointMatrix dq = r * c.tendon_damping.asDiagonal() * r.transpose();
  dq.diagonal() += c.joint_damping;
  return joint_mode_bound(c, kq, dq);
}

/// Upper bound on |eigenvalue| of the linearised plant, every tendon taut
/// and every contact engaged [rad/s] (lambda_bound; the reference's
/// sub-step is at most 1 / lambda_bound).
template <int N>
double eigenvalue_bound(const PlantConfig<N>& c) {
  double lambda = 0.0;
  for (int k = 0; k < N + 1; ++k) {
    MotorParams m = c.motors[static_cast<std::size_t>(k)];
    const double rho = transmission_ratio(m);
    const double inertia = shaft_inertia(m);
    const double wrap = c.sheath_friction(k);
    // The motor's poles with the tendon damping reflected into b.
    m.viscous_friction += c.tendon_damping(k) * rho * rho;
    const auto poles = actuator_poles(m);
    // Sheath friction loads the actuator with up to e^(mu theta) the
    // tendon's stiffness.
    const double spring = std::sqrt(c.tendon_stiffness(k) * std::exp(wrap) * rho * rho / inertia);
    // Sheath friction across its stick band acts on the actuator as a
    // damper of up to f mu theta e^(mu theta) / stick_velocity, f at most
    // the actuator's largest tension.
    const double sheath =
        wrap > 0.0 ? max_tension(m) * wrap * std::exp(wrap) / c.stick_velocity * rho * rho / inertia : 0.0;
    lambda = std::max(lambda, std::max(std::abs(poles[0]), std::abs(poles[1])) + spring + sheath);
  }
  using JointMatrix = Eigen::Matrix<double, N, N>;
  const Eigen::Matrix<double, N, N + 1> r = bound_arms(c);
  JointMatrix kq = r * c.tendon_stiffness.asDiagonal() * r.transpose();
  JointMatrix dq = r * c.tendon_damping.asDiagonal() * r.transpose();
  dq.diagonal() += c.joint_damping;
  for (int j = 0; j < N; ++j) {
    if (std::isfinite(c.q_min(j)) || std::isfinite(c.q_max(j))) {
      kq(j, j) += c.limit_stiffness(j);
      dq(j, j) += c.limit_damping(j);
    }
  }
  if (c.surface.enabled) {
    kq += c.surface.stiffness * c.surface.normal * c.surface.normal.transpose();
    dq += c.surface.damping * c.surface.normal * c.surface.normal.transpose();
  }
  return std::max(lambda, joint_mode_bound(c, kq, dq));
}

}  // namespace tendon::sim::detail
