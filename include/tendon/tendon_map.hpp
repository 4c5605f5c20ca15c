#pragma once
/// \file
/// The tendon map of an "n+1" tendon-driven finger (section 4 of Abdallah,
/// Platt and Wampler, IJRR 2013): R, its null-space row W, P = [R; W],
/// P^-1 = [R^+ W^T] and the existence ratio of condition (15).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <optional>

#include "tendon/detail/numeric.hpp"
#include "tendon/status.hpp"

namespace tendon {

/// Fixed-size tendon map of a finger with N joints and N+1 tendons.
///
/// A TendonMap is obtained only through create(), which validates R; an
/// object of this type therefore always holds a tendon-controllable map.
/// Construction and every member are allocation-free and noexcept.
///
/// \tparam N      number of joints (the finger has N+1 tendons)
/// \tparam Scalar float or double
template <int N, class Scalar = double>
class TendonMap {
  static_assert(N >= 1, "a finger needs at least one joint");
  static_assert(N <= 16, "TendonMap is meant for small fixed-size fingers");

 public:
  static constexpr int kJoints = N;
  static constexpr int kTendons = N + 1;

  using scalar_type = Scalar;
  using JointVector = Eigen::Matrix<Scalar, N, 1>;           ///< tau, q [N·m, rad]
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;      ///< f, x [N, m]
  using AugmentedVector = Eigen::Matrix<Scalar, N + 1, 1>;   ///< tau_bar = (tau; t), q_bar = (q; theta)
  using RMatrix = Eigen::Matrix<Scalar, N, N + 1>;           ///< R [m]
  using WRow = Eigen::Matrix<Scalar, 1, N + 1>;              ///< W [1]
  using SquareMatrix = Eigen::Matrix<Scalar, N + 1, N + 1>;  ///< P, P^-1
  using PseudoInverse = Eigen::Matrix<Scalar, N + 1, N>;     ///< R^+ [1/m]
  using JointMatrix = Eigen::Matrix<Scalar, N, N>;           ///< R R^T [m^2]

  /// Checks R without building a map. See create() for the rules.
  [[nodiscard]] static MapStatus check(const RMatrix& radii) noexcept {
    TendonMap scratch;
    return scratch.build(radii);
  }

  /// Builds the map from R, the signed pulley radii [m] (N x N+1). Refuses R
  /// (status, if not null, says why) when it is not finite, leaves the normal
  /// range, is not full row rank or not tendon-controllable (section 4; the
  /// numerical thresholds: docs/map.md).
  [[nodiscard]] static std::optional<TendonMap> create(const RMatrix& radii, MapStatus* status = nullptr) noexcept {
    TendonMap map;
    const MapStatus s = map.build(radii);
    if (status != nullptr) *status = s;
    if (s != MapStatus::ok) return std::nullopt;
    return map;
  }

  /// R, signed pulley radii [m].
  const RMatrix& R() const noexcept { return R_; }
  /// W: unit length, every element positive; R W^T = 0.
  const WRow& W() const noexcept { return W_; }
  /// w = W^T, the internal tension direction of (16).
  TendonVector w() const noexcept { return W_.transpose(); }
  /// P = [R; W] of (2).
  const SquareMatrix& P() const noexcept { return P_; }
  /// P^-1 = [R^+ W^T] (holds because W W^T = 1 and R W^T = 0).
  const SquareMatrix& P_inverse() const noexcept { return P_inv_; }
  /// R^+ = R^T (R R^T)^-1 [1/m].
  const PseudoInverse& pseudo_inverse() const noexcept { return R_pinv_; }
  /// R R^T [m^2]; it couples the joints in the tendon-space law, (27).
  const JointMatrix& RRt() const noexcept { return RRt_; }
  /// Existence ratio of (15): max_{i,j} w_i / w_j = max w / min w (>= 1).
  Scalar w_ratio() const noexcept { return W_.maxCoeff() / W_.minCoeff(); }

  /// Smallest upper tension limit [N] that (15) allows with lower limit f_min [N].
  Scalar min_f_max(Scalar f_min) const noexcept { return f_min * w_ratio(); }

  /// Joint torques from tensions, (1): tau = R f [N·m].
  JointVector joint_torques(const TendonVector& f) const noexcept { return R_ * f; }
  /// Internal tension, t = W f [N].
  Scalar internal_tension(const TendonVector& f) const noexcept { return W_.dot(f.transpose()); }
  /// Augmented torques, (4): tau_bar = P f = (R f; W f).
  AugmentedVector augmented_torques(const TendonVector& f) const noexcept { return P_ * f; }
  /// Tensions from augmented torques, inverse of (4): f = P^-1 tau_bar [N].
  TendonVector tensions(const AugmentedVector& tau_bar) const noexcept { return P_inv_ * tau_bar; }
  /// Tensions from joint torques and internal tension, (5): f = R^+ tau + W^T t [N].
  TendonVector tensions(const JointVector& tau, Scalar t) const noexcept { return R_pinv_ * tau + W_.transpose() * t; }
  /// Actuator velocity from joint and internal velocity, (8): xdot = P^T q_bar_dot [m/s].
  TendonVector actuator_velocity(const AugmentedVector& q_bar_dot) const noexcept { return P_.transpose() * q_bar_dot; }
  /// Actuator velocity from joint velocity qdot [rad/s] and internal velocity theta_dot [m/s], (6)-(8).
  TendonVector actuator_velocity(const JointVector& qdot, Scalar theta_dot) const noexcept {
    return R_.transpose() * qdot + W_.transpose() * theta_dot;
  }

 private:
  TendonMap() noexcept = default;

  MapStatus build(const RMatrix& radii) noexcept {
    if (!detail::all_finite(radii)) return MapStatus::not_finite;
    const JointMatrix rrt = radii * radii.transpose();
    // R R^T must be a finite, normal number (its largest entry at least the
    // smallest normal Scalar): beyond that the map's own R R^T and R^+ are
    // infinities or subnormals that have lost their precision.
    const Scalar r_max = radii.cwiseAbs().maxCoeff();
    if (!(r_max > Scalar(0))) return MapStatus::rank_deficient;  // R = 0
    if (!detail::all_finite(rrt)) return MapStatus::out_of_range;
    if (!(rrt.diagonal().maxCoeff() >= std::numeric_limits<Scalar>::min())) return MapStatus::out_of_range;
    // The rank test, the null space and R^+ are computed on R scaled by a
    // power of two (exact) so that its largest entry lies in [1/2, 1): the
    // products and pivots then stay far from underflow and overflow for
    // every accepted magnitude. W is scale-free; R^+ scales back by the same
    // factor (R = Rs / scale, so R^+ = scale Rs^+).
    int exponent = 0;
    static_cast<void>(std::frexp(r_max, &exponent));
    const Scalar scale = std::ldexp(Scalar(1), -exponent);
    const RMatrix rs = radii * scale;
    // One pivoted LDL^T factorisation serves as the rank test and as the
    // solver for R^+. (An eigenvalue solver would be exact here but costs
    // seconds of compile time per N; the pivots bound the conditioning.)
    const Eigen::LDLT<JointMatrix> ldlt(rs * rs.transpose());
    if (ldlt.info() != Eigen::Success) return MapStatus::rank_deficient;
    const Scalar dmin = ldlt.vectorD().minCoeff();
    const Scalar dmax = ldlt.vectorD().maxCoeff();
    const Scalar rank_tol = Scalar(64) * detail::eps<Scalar>();
    if (!(dmax > Scalar(0)) || !(dmin > rank_tol * dmax)) return MapStatus::rank_deficient;

    // R^+ = R^T (R R^T)^-1, one column of R at a time: Eigen solves a small
    // fixed-size vector right-hand side fully unrolled, whereas a matrix
    // right-hand side goes through its blocked solver, whose code references
    // malloc (never called at these sizes, but linked into firmware images).
    PseudoInverse pinv;
    for (int j = 0; j < N + 1; ++j) pinv.row(j) = ldlt.solve(rs.col(j)).transpose();
    // I - R^+ R projects onto the null space of R, which is one-dimensional:
    // it equals w w^T. Its column with the largest diagonal is the best
    // conditioned multiple of w.
    const SquareMatrix proj = SquareMatrix::Identity() - pinv * rs;
    Eigen::Index j = 0;
    proj.diagonal().maxCoeff(&j);
    TendonVector w = proj.col(j);
    const Scalar norm = w.norm();
    if (!(norm > Scalar(0))) return MapStatus::rank_deficient;
    w /= norm;
    if (w.sum() < Scalar(0)) w = -w;  // fix the sign: the all-positive choice
    // One refinement step against the rounding of the projector.
    w -= pinv * (rs * w);
    w.normalize();

    // w is known to within about eps * cond(R)^2 (unit length), and
    // dmax / dmin bounds cond(R)^2 from below: an element smaller than that
    // cannot be trusted to be positive.
    const Scalar cond2 = dmax / dmin;
    const Scalar positive_tol = Scalar(16) * detail::eps<Scalar>() * cond2;
    if (!(w.minCoeff() > positive_tol)) return MapStatus::not_tendon_controllable;

    pinv *= scale;  // R^+ of R itself

    R_ = radii;
    W_ = w.transpose();
    RRt_ = rrt;
    R_pinv_ = pinv;
    P_.template topRows<N>() = radii;
    P_.template bottomRows<1>() = W_;
    P_inv_.template leftCols<N>() = pinv;
    P_inv_.template rightCols<1>() = w;
    return MapStatus::ok;
  }

  RMatrix R_ = RMatrix::Zero();
  WRow W_ = WRow::Zero();
  SquareMatrix P_ = SquareMatrix::Zero();
  SquareMatrix P_inv_ = SquareMatrix::Zero();
  PseudoInverse R_pinv_ = PseudoInverse::Zero();
  JointMatrix RRt_ = JointMatrix::Zero();
};

/// A 3-joint finger (the R2 index and middle fingers) in double.
using TendonMap3d = TendonMap<3, double>;
/// A 3-joint finger in float, the firmware shape.
using TendonMap3f = TendonMap<3, float>;

}  // namespace tendon
