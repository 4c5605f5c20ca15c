#pragma once
/// \file
/// Gain design from the closed-loop analysis of sections 6.2 and 7.2: the
/// gains of the joint-space law (30) that put each joint's pole of (35)
/// where asked, the tendon-space gain (21) that puts the fastest pole of
/// (27) at the fastest of them, the poles both laws then have, and which
/// assumption of the analysis the design breaks. Meant for start-up, also
/// on a target: allocation-free, noexcept, bounded loops. The derivations
/// and the default thresholds: docs/api.md, "Gain design".

#include <Eigen/Core>
#include <cmath>

#include "tendon/controller_types.hpp"
#include "tendon/detail/numeric.hpp"
#include "tendon/joint_space_controller.hpp"
#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"
#include "tendon/tendon_space_controller.hpp"

namespace tendon {

/// The actuator as (23) models it, sX = G(s) U, every tendon alike.
template <class Scalar = double>
struct ActuatorModel {
  Scalar dc_gain = Scalar(0);           ///< G(0) [m/(s·V)]
  Scalar mechanical_pole = Scalar(0);   ///< slow pole of G(s), as a positive rate [rad/s]
  Scalar electrical_pole = Scalar(0);   ///< fast pole of G(s) [rad/s]; 0 if unknown
  Scalar tendon_stiffness = Scalar(0);  ///< k_t of (11) [N/m]
};

/// What the design asks for, and the thresholds of its checks.
template <int N, class Scalar = double>
struct GainTargets {
  Eigen::Matrix<Scalar, N, 1> joint_poles = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< each joint's pole in (35) [rad/s]
  Scalar internal_pole = Scalar(0);      ///< internal-tension loop [rad/s]; 0: k_pi = the tendon-space k_p
  Scalar kd = Scalar(0);                 ///< k_d [V·s/m]; 0: G(0)^-1
  Scalar sample_rate = Scalar(1000);     ///< controller rate [Hz]
  Scalar loop_separation = Scalar(3);    ///< slowest torque (tension) pole >= this x fastest position pole
  Scalar mechanical_margin = Scalar(2);  ///< fastest force-loop pole <= an actuator pole / this
  Scalar max_pole_dt = Scalar(0.25);     ///< every pole x dt <= this [rad per tick]
  /// The torque error the stiffness law's integrator must be able to cancel
  /// at any joint [N·m]: what the finger's sensor and model tolerances imply
  /// (its integrator_limit). 0: no integrator (ki = 0).
  Scalar integrator_torque = Scalar(0);
  /// Every joint's integrator zero ki / K_j at most its pole of (35) / this;
  /// 4 makes the closed loop of the joint with the least p_j K_j critically
  /// damped (a double pole at p_j / 2), the others' poles real.
  Scalar integrator_separation = Scalar(4);
};

/// A design: both laws' gains and the poles they give. Rates are positive
/// [rad/s]; every force-loop pole divides by G(0)^-1 + k_d.
template <int N, class Scalar = double>
struct GainDesign {
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  JointSpaceGains<N, Scalar> joint{};                    ///< (30): k_pj = p_j (G(0)^-1 + k_d) / K_j, k_pi, k_d
  TendonSpaceGains<Scalar> tendon{};                     ///< (21): k_p puts the fastest pole of (27) at max_j p_j, k_d
  JointVector joint_space_poles = JointVector::Zero();   ///< (35): k_pj K_j / (G(0)^-1 + k_d), per joint
  JointVector tendon_space_poles = JointVector::Zero();  ///< (27): eigenvalues of (R R^T)^-1 K~, ascending
  /// (33) with K_p's joint block diag(k_pj): eigenvalues of k_t R R^T diag(k_pj) / (G(0)^-1 + k_d), ascending
  JointVector torque_loop_poles = JointVector::Zero();
  Scalar internal_pole = Scalar(0);  ///< joint law's internal-tension loop: k_t k_pi / (G(0)^-1 + k_d)
  Scalar tension_pole = Scalar(0);   ///< (25), tendon law: k_t k_p / (G(0)^-1 + k_d)
  /// The fastest force loop (torque loop, internal tension, (25)): what the actuator checks compare [rad/s].
  Scalar fastest_force_pole = Scalar(0);
  /// The fastest pole of all: what the sampling check compares [rad/s].
  Scalar fastest_pole = Scalar(0);
  /// The stiffness law (22) with its integrator: k = K; with
  /// GainTargets::integrator_torque > 0, ki = min_j p_j K_j / integrator_separation,
  /// integrator_limit = integrator_torque and response_pole = the poles of (35),
  /// so the integrator removes only what model error adds to the designed
  /// response; otherwise ki = 0.
  StiffnessSettings<N, Scalar> stiffness{};
  /// Per joint, how fast the integrator removes a constant torque error: the
  /// slower root of s^2 + p_j s + p_j ki / K_j (p_j of (35); its real part
  /// when the roots are complex) [rad/s]; 0 without an integrator.
  JointVector integrator_poles = JointVector::Zero();
  unsigned warnings = 0u;  ///< bitwise OR of GainWarning; 0: every assumption of the analysis holds
};

/// An assumption of the analysis that a design breaks, named by what fails
/// (bits of GainDesign::warnings).
enum class GainWarning : unsigned {
  /// joint law: slowest torque-loop pole < loop_separation x fastest pole of (35); or tendon law: the tension
  /// pole < loop_separation x fastest pole of (27)
  torque_loop_not_faster = 1u,
  /// some force-loop pole (torque loop, internal, tension) > mechanical_pole / mechanical_margin
  near_mechanical_pole = 2u,
  /// the same against electrical_pole, when it is given
  near_electrical_pole = 4u,
  /// some pole (position or force) x dt > max_pole_dt
  too_fast_for_sampling = 8u,
};

/// Every GainWarning, lowest bit first.
inline constexpr GainWarning kGainWarnings[] = {GainWarning::torque_loop_not_faster, GainWarning::near_mechanical_pole,
                                                GainWarning::near_electrical_pole, GainWarning::too_fast_for_sampling};

/// True when w is set in warnings.
constexpr bool has_warning(unsigned warnings, GainWarning w) noexcept {
  return (warnings & static_cast<unsigned>(w)) != 0u;
}

/// What a warning says (static storage, never null).
constexpr const char* to_string(GainWarning w) noexcept {
  switch (w) {
    case GainWarning::torque_loop_not_faster: return "torque loop not faster than the position loop";
    case GainWarning::near_mechanical_pole: return "force loop near the actuator's mechanical pole";
    case GainWarning::near_electrical_pole: return "force loop near the actuator's electrical pole";
    case GainWarning::too_fast_for_sampling: return "pole too fast for the sample rate";
  }
  return "unknown";
}

/// Targets with every joint's pole of (35) at `pole` [rad/s], the rest at
/// their defaults.
template <int N, class Scalar>
GainTargets<N, Scalar> every_joint_at(Scalar pole) noexcept {
  GainTargets<N, Scalar> t;
  t.joint_poles.setConstant(pole);
  return t;
}

namespace detail {

/// Eigenvalues of the symmetric matrix a, ascending, by cyclic Jacobi
/// rotations: fixed-size, allocation-free, at most kMaxSweeps sweeps (a
/// handful suffice: convergence is quadratic). An element is dropped once
/// it is below eps times the geometric mean of its two diagonal entries,
/// which keeps every eigenvalue of a definite matrix to a few eps relative,
/// the small ones included (Demmel and Veselic 1992).
template <int N, class Scalar>
Eigen::Matrix<Scalar, N, 1> symmetric_eigenvalues(const Eigen::Matrix<Scalar, N, N>& m) noexcept {
  constexpr int kMaxSweeps = 64;
  Eigen::Matrix<Scalar, N, N> a = m;
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    bool rotated = false;
    for (int p = 0; p < N - 1; ++p) {
      for (int q = p + 1; q < N; ++q) {
        const Scalar apq = a(p, q);
        if (!(std::abs(apq) > eps<Scalar>() * std::sqrt(std::abs(a(p, p))) * std::sqrt(std::abs(a(q, q))))) {
          a(p, q) = a(q, p) = Scalar(0);
          continue;
        }
        rotated = true;
        // tan of the rotation angle, the smaller root, without overflow.
        const Scalar theta = (a(q, q) - a(p, p)) / (Scalar(2) * apq);
        const Scalar at = std::abs(theta);
        Scalar t = at > Scalar(1) ? Scalar(1) / (at * (Scalar(1) + std::sqrt(Scalar(1) + Scalar(1) / (at * at))))
                                  : Scalar(1) / (at + std::sqrt(Scalar(1) + at * at));
        if (theta < Scalar(0)) t = -t;
        const Scalar c = Scalar(1) / std::sqrt(Scalar(1) + t * t);
        const Scalar s = t * c;
        for (int r = 0; r < N; ++r) {
          if (r == p || r == q) continue;
          const Scalar arp = a(r, p);
          const Scalar arq = a(r, q);
          a(r, p) = a(p, r) = c * arp - s * arq;
          a(r, q) = a(q, r) = c * arq + s * arp;
        }
        a(p, p) -= t * apq;
        a(q, q) += t * apq;
        a(p, q) = a(q, p) = Scalar(0);
      }
    }
    if (!rotated) break;
  }
  Eigen::Matrix<Scalar, N, 1> d = a.diagonal();
  for (int i = 1; i < N; ++i) {  // insertion sort, ascending
    const Scalar v = d(i);
    int j = i - 1;
    while (j >= 0 && d(j) > v) {
      d(j + 1) = d(j);
      --j;
    }
    d(j + 1) = v;
  }
  return d;
}

template <int N, class Scalar>
GainDesignStatus check_gain_inputs(const ActuatorModel<Scalar>& a, const Eigen::Matrix<Scalar, N, 1>& k,
                                   const GainTargets<N, Scalar>& t) noexcept {
  using std::isfinite;
  if (!isfinite(a.dc_gain) || !isfinite(a.mechanical_pole) || !isfinite(a.electrical_pole) ||
      !isfinite(a.tendon_stiffness) || !all_finite(k) || !all_finite(t.joint_poles) || !isfinite(t.internal_pole) ||
      !isfinite(t.kd) || !isfinite(t.sample_rate) || !isfinite(t.loop_separation) || !isfinite(t.mechanical_margin) ||
      !isfinite(t.max_pole_dt) || !isfinite(t.integrator_torque) || !isfinite(t.integrator_separation))
    return GainDesignStatus::not_finite;
  if (!(a.dc_gain > Scalar(0))) return GainDesignStatus::dc_gain_not_positive;
  if (!(a.tendon_stiffness > Scalar(0))) return GainDesignStatus::tendon_stiffness_not_positive;
  if (!(a.mechanical_pole > Scalar(0))) return GainDesignStatus::mechanical_pole_not_positive;
  if (a.electrical_pole < Scalar(0)) return GainDesignStatus::electrical_pole_negative;
  if (!(k.minCoeff() > Scalar(0))) return GainDesignStatus::stiffness_not_positive;
  if (!(t.joint_poles.minCoeff() > Scalar(0))) return GainDesignStatus::pole_not_positive;
  if (t.internal_pole < Scalar(0)) return GainDesignStatus::internal_pole_negative;
  if (t.kd < Scalar(0)) return GainDesignStatus::kd_negative;
  if (!(t.sample_rate > Scalar(0))) return GainDesignStatus::sample_rate_not_positive;
  if (t.integrator_torque < Scalar(0)) return GainDesignStatus::integrator_torque_negative;
  if (!(t.loop_separation > Scalar(0)) || !(t.mechanical_margin > Scalar(0)) || !(t.max_pole_dt > Scalar(0)) ||
      !(t.integrator_separation > Scalar(0)))
    return GainDesignStatus::margin_not_positive;
  return GainDesignStatus::ok;
}

template <class Derived>
bool all_finite_positive(const Eigen::MatrixBase<Derived>& m) noexcept {
  return all_finite(m) && m.minCoeff() > typename Derived::Scalar(0);
}

/// The integrator of the stiffness law (22) for joint poles p of (35) and
/// stiffness K (GainDesign::stiffness and integrator_poles).
template <int N, class Scalar>
void design_integrator(const Eigen::Matrix<Scalar, N, 1>& p, const Eigen::Matrix<Scalar, N, 1>& k, Scalar torque,
                       Scalar separation, StiffnessSettings<N, Scalar>& out,
                       Eigen::Matrix<Scalar, N, 1>& poles) noexcept {
  out.k = k;
  out.ki = Scalar(0);
  out.integrator_limit = Scalar(0);
  out.response_pole.setZero();
  poles.setZero();
  if (!(torque > Scalar(0))) return;
  out.ki = p.cwiseProduct(k).minCoeff() / separation;
  out.integrator_limit = torque;
  out.response_pole = p;
  for (int j = 0; j < N; ++j) {
    // The roots of s^2 + p s + p z: the constant error decays as the slower.
    const Scalar z = out.ki / k(j);
    const Scalar disc = p(j) * p(j) - Scalar(4) * p(j) * z;
    poles(j) = disc > Scalar(0) ? Scalar(2) * p(j) * z / (p(j) + std::sqrt(disc)) : p(j) / Scalar(2);
  }
}

}  // namespace detail

/// Designs both laws' gains for a finger (map), its actuators and the
/// stiffness K of (22) [N·m/rad, diagonal], and checks the design against
/// the assumptions of the analysis (GainDesign::warnings). Returns ok, or
/// the first bad input and leaves `out` untouched. (N and Scalar come from
/// the map, so K may be any Eigen expression of that shape.)
template <int N, class Scalar>
[[nodiscard]] GainDesignStatus design_gains(const TendonMap<N, Scalar>& map, const ActuatorModel<Scalar>& actuator,
                                            const typename TendonMap<N, Scalar>::JointVector& stiffness,
                                            const GainTargets<N, Scalar>& targets,
                                            GainDesign<N, Scalar>& out) noexcept {
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  using JointMatrix = Eigen::Matrix<Scalar, N, N>;
  const GainDesignStatus status = detail::check_gain_inputs(actuator, stiffness, targets);
  if (status != GainDesignStatus::ok) return status;

  const Scalar g_inv = Scalar(1) / actuator.dc_gain;
  const Scalar kd = targets.kd > Scalar(0) ? targets.kd : g_inv;
  const Scalar b = g_inv + kd;  // G(0)^-1 + k_d [V·s/m], the divisor of every loop
  const Scalar kt = actuator.tendon_stiffness;
  const JointMatrix& rrt = map.RRt();
  GainDesign<N, Scalar> d;

  // Joint law (30): each pole of (35) is k_pj K_j / b.
  d.joint.kp = (targets.joint_poles * b).cwiseQuotient(stiffness);
  d.joint.kd = kd;
  d.joint_space_poles = d.joint.kp.cwiseProduct(stiffness) / b;
  // (33): k_t R R^T diag(k_pj) / b is similar to the symmetric
  // diag(k_pj)^1/2 R R^T diag(k_pj)^1/2 k_t / b.
  const JointVector h = d.joint.kp.cwiseSqrt();
  const JointMatrix torque = h.asDiagonal() * rrt * h.asDiagonal();
  d.torque_loop_poles = detail::symmetric_eigenvalues<N, Scalar>(torque) * (kt / b);

  // Tendon law (21): the poles of (27) are k_p / b times the eigenvalues of
  // (R R^T)^-1 K, the reciprocals of those of K^-1/2 R R^T K^-1/2 (no
  // inverse needed). The smallest, mu(0), gives the fastest pole.
  const JointVector g = stiffness.cwiseSqrt().cwiseInverse();
  const JointMatrix scaled = g.asDiagonal() * rrt * g.asDiagonal();
  const JointVector mu = detail::symmetric_eigenvalues<N, Scalar>(scaled);
  d.tendon.kp = targets.joint_poles.maxCoeff() * b * mu(0);
  d.tendon.kd = kd;
  for (int i = 0; i < N; ++i) d.tendon_space_poles(i) = d.tendon.kp / (b * mu(N - 1 - i));
  d.tension_pole = kt * d.tendon.kp / b;  // (25)

  // The internal-tension loop of (30): W P^T = (0, 1), so t answers k_pi alone.
  d.joint.kp_internal = targets.internal_pole > Scalar(0) ? targets.internal_pole * b / kt : d.tendon.kp;
  d.internal_pole = kt * d.joint.kp_internal / b;

  if (!detail::all_finite_positive(d.joint.kp) || !detail::all_finite_positive(d.joint_space_poles) ||
      !detail::all_finite_positive(d.torque_loop_poles) || !detail::all_finite_positive(mu) ||
      !detail::all_finite_positive(d.tendon_space_poles) || !(std::isfinite(b) && b > Scalar(0)) ||
      !(std::isfinite(d.tendon.kp) && d.tendon.kp > Scalar(0)) ||
      !(std::isfinite(d.tension_pole) && d.tension_pole > Scalar(0)) ||
      !(std::isfinite(d.joint.kp_internal) && d.joint.kp_internal > Scalar(0)) ||
      !(std::isfinite(d.internal_pole) && d.internal_pole > Scalar(0)))
    return GainDesignStatus::out_of_range;

  const Scalar fastest_joint = d.joint_space_poles.maxCoeff();
  const Scalar fastest_tendon = d.tendon_space_poles(N - 1);
  Scalar fastest_force = d.torque_loop_poles(N - 1);
  if (d.internal_pole > fastest_force) fastest_force = d.internal_pole;
  if (d.tension_pole > fastest_force) fastest_force = d.tension_pole;
  Scalar fastest = fastest_force;
  if (fastest_joint > fastest) fastest = fastest_joint;
  if (fastest_tendon > fastest) fastest = fastest_tendon;

  unsigned w = 0u;
  if (d.torque_loop_poles(0) < targets.loop_separation * fastest_joint ||
      d.tension_pole < targets.loop_separation * fastest_tendon)
    w |= static_cast<unsigned>(GainWarning::torque_loop_not_faster);
  if (fastest_force > actuator.mechanical_pole / targets.mechanical_margin)
    w |= static_cast<unsigned>(GainWarning::near_mechanical_pole);
  if (actuator.electrical_pole > Scalar(0) && fastest_force > actuator.electrical_pole / targets.mechanical_margin)
    w |= static_cast<unsigned>(GainWarning::near_electrical_pole);
  if (fastest / targets.sample_rate > targets.max_pole_dt)
    w |= static_cast<unsigned>(GainWarning::too_fast_for_sampling);
  d.warnings = w;
  d.fastest_force_pole = fastest_force;
  d.fastest_pole = fastest;

  detail::design_integrator<N, Scalar>(d.joint_space_poles, stiffness, targets.integrator_torque,
                                       targets.integrator_separation, d.stiffness, d.integrator_poles);
  if (!detail::all_finite(d.integrator_poles) || !std::isfinite(d.stiffness.ki)) return GainDesignStatus::out_of_range;
  out = d;
  return GainDesignStatus::ok;
}

/// Targets and designs of a 3-joint finger in double and in float.
using GainTargets3d = GainTargets<3, double>;
using GainTargets3f = GainTargets<3, float>;
using GainDesign3d = GainDesign<3, double>;
using GainDesign3f = GainDesign<3, float>;

}  // namespace tendon
