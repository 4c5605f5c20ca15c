#pragma once
/// \file
/// The tendon map of an "n+1" tendon-driven finger (section 4 of Abdallah,
/// Platt and Wampler, IJRR 2013): R, its null-space row W, P = [R; W],
/// P^-1 = [R^+ W^T] and the existence ratio of condition (15).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>  // the fixed-size closed-form determinant and inverse (assign(), N = 4)
#include <algorithm>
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

  /// Moves the map onto new moment arms R [m] in place: the per-tick call of
  /// a finger whose arms change with the pose (Controller::update with a
  /// PoseMap). Refuses what create() refuses, and leaves the map as it was
  /// and returns why. For N <= 4 it solves in closed form rather than by
  /// create()'s factorisation: W from the cofactors of R, R^+ from the
  /// adjugate of R R^T, the rank test on the Frobenius condition number of
  /// R R^T (a bound on cond(R)^2 from above, so at most N times stricter
  /// than create()'s pivots); the two agree to rounding (docs/map.md).
  /// Allocation-free, noexcept, constant time.
  [[nodiscard]] MapStatus assign(const RMatrix& radii) noexcept {
    if constexpr (N <= kMaxClosedForm) {
      return solve(radii, *this, [](Scalar, Scalar) noexcept { return true; });
    } else {
      TendonMap fresh;
      const MapStatus status = fresh.build(radii);
      if (status == MapStatus::ok) *this = fresh;
      return status;
    }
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
  template <int, class>
  friend class TensionDistribution;
  template <int, class, int>
  friend class PoseMap;

  // The largest N that assign() solves in closed form (Eigen's fixed-size
  // determinant and inverse are closed forms up to 4 x 4).
  static constexpr int kMaxClosedForm = 4;

  TendonMap() noexcept = default;

  // The range checks create() makes, and the power of two that brings R's
  // largest entry into [1/2, 1); ok or why R is refused.
  static MapStatus range(const RMatrix& radii, const JointMatrix& rrt, Scalar& scale) noexcept {
    if (!detail::all_finite(radii)) return MapStatus::not_finite;
    // R R^T must be a finite, normal number (its largest entry at least the
    // smallest normal Scalar): beyond that the map's own R R^T and R^+ are
    // infinities or subnormals that have lost their precision.
    const Scalar r_max = radii.cwiseAbs().maxCoeff();
    if (!(r_max > Scalar(0))) return MapStatus::rank_deficient;  // R = 0
    if (!detail::all_finite(rrt)) return MapStatus::out_of_range;
    if (!(rrt.diagonal().maxCoeff() >= std::numeric_limits<Scalar>::min())) return MapStatus::out_of_range;
    int exponent = 0;
    static_cast<void>(std::frexp(r_max, &exponent));
    scale = std::ldexp(Scalar(1), -exponent);
    return MapStatus::ok;
  }

  // (-1)^i det(R without column i), i = 0..N: each row of R times it is the
  // expansion of a determinant with a repeated row, so R w = 0, and by
  // Cauchy-Binet |w|^2 = det(R R^T). Written out up to N = 3 (the 2 x 2
  // minors of the last two rows shared), Eigen's determinants above.
  static TendonVector cofactors(const RMatrix& r) noexcept {
    TendonVector w;
    if constexpr (N == 1) {
      w << r(0, 1), -r(0, 0);
    } else if constexpr (N == 2) {
      w << r(0, 1) * r(1, 2) - r(0, 2) * r(1, 1), r(0, 2) * r(1, 0) - r(0, 0) * r(1, 2),
          r(0, 0) * r(1, 1) - r(0, 1) * r(1, 0);
    } else if constexpr (N == 3) {
      // m_kl: the minor of rows 1 and 2 on columns k and l.
      const auto m = [&r](int k, int l) { return r(1, k) * r(2, l) - r(1, l) * r(2, k); };
      const Scalar m01 = m(0, 1), m02 = m(0, 2), m03 = m(0, 3), m12 = m(1, 2), m13 = m(1, 3), m23 = m(2, 3);
      w << r(0, 1) * m23 - r(0, 2) * m13 + r(0, 3) * m12, -(r(0, 0) * m23 - r(0, 2) * m03 + r(0, 3) * m02),
          r(0, 0) * m13 - r(0, 1) * m03 + r(0, 3) * m01, -(r(0, 0) * m12 - r(0, 1) * m02 + r(0, 2) * m01);
    } else {
      for (int i = 0; i < N + 1; ++i) {
        JointMatrix minor;
        for (int c = 0; c < N; ++c) minor.col(c) = r.col(c < i ? c : c + 1);
        const Scalar d = minor.determinant();
        w(i) = i % 2 == 0 ? d : -d;
      }
    }
    return w;
  }

  // The inverse of a symmetric matrix by its adjugate, written out up to
  // 3 x 3 (Eigen's closed form above); NaN or inf where it is singular.
  static JointMatrix symmetric_inverse(const JointMatrix& a) noexcept {
    JointMatrix inv;
    if constexpr (N == 1) {
      inv(0, 0) = Scalar(1) / a(0, 0);
    } else if constexpr (N == 2) {
      const Scalar id = Scalar(1) / (a(0, 0) * a(1, 1) - a(0, 1) * a(0, 1));
      inv(0, 0) = a(1, 1) * id;
      inv(1, 1) = a(0, 0) * id;
      inv(0, 1) = inv(1, 0) = -a(0, 1) * id;
    } else if constexpr (N == 3) {
      const Scalar c00 = a(1, 1) * a(2, 2) - a(1, 2) * a(1, 2), c01 = a(0, 2) * a(1, 2) - a(0, 1) * a(2, 2),
                   c02 = a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1), c11 = a(0, 0) * a(2, 2) - a(0, 2) * a(0, 2),
                   c12 = a(0, 1) * a(0, 2) - a(0, 0) * a(1, 2), c22 = a(0, 0) * a(1, 1) - a(0, 1) * a(0, 1);
      const Scalar id = Scalar(1) / (a(0, 0) * c00 + a(0, 1) * c01 + a(0, 2) * c02);
      inv(0, 0) = c00 * id;
      inv(1, 1) = c11 * id;
      inv(2, 2) = c22 * id;
      inv(0, 1) = inv(1, 0) = c01 * id;
      inv(0, 2) = inv(2, 0) = c02 * id;
      inv(1, 2) = inv(2, 1) = c12 * id;
    } else {
      inv = a.inverse();
    }
    return inv;
  }

  // f(i) for i = 0 .. M-1, unrolled (detail::repeat): the closed form runs
  // every tick of a pose-dependent finger.
  template <int M, class F>
  static void each(const F& f) noexcept {
    detail::repeat<M, true>(f);
  }

  // assign()'s closed form (N <= kMaxClosedForm), on R scaled as build()
  // scales it, stored into `into` if R is accepted and so is its W by
  // accept(min w, max w) (TensionDistribution::assign checks (15) there);
  // `into` is untouched otherwise. Element by element rather than Eigen's
  // products: the tick's own products would then be compiled out of line
  // (TensionFloor::fill).
  template <class Accept>
  static MapStatus solve(const RMatrix& radii, TendonMap& into, const Accept& accept) noexcept {
    JointMatrix rrt;
    each<N>([&](auto i_) {
      const int i = i_;
      each<N>([&](auto j_) {
        const int j = j_;
        if (j < i) return;
        Scalar sum = Scalar(0);
        each<N + 1>([&](auto k_) {
          const int k = k_;
          sum += radii(i, k) * radii(j, k);
        });
        rrt(i, j) = rrt(j, i) = sum;
      });
    });
    // range()'s rules in two comparisons: the trace of R R^T finite (then
    // so is R, and by Cauchy-Schwarz R R^T), its largest diagonal entry
    // normal (then R is not zero). Where they fail, range() names the rule.
    Scalar trace = Scalar(0), d_max = Scalar(0);
    each<N>([&](auto i_) {
      const int i = i_;
      trace += rrt(i, i);
      d_max = std::max(d_max, rrt(i, i));
    });
    if (!(trace - trace == Scalar(0)) || !(d_max >= std::numeric_limits<Scalar>::min())) {
      Scalar unused = Scalar(1);
      const MapStatus why = range(radii, radii * radii.transpose(), unused);
      return why != MapStatus::ok ? why : MapStatus::out_of_range;
    }
    // The power of two that brings R's largest row norm into [1/2, 1)
    // (build() scales by its largest entry: any power of two gives the
    // same W and R^+ here, bit for bit, but where a product underflows).
    const Scalar scale = detail::inverse_binade(std::sqrt(d_max));
    RMatrix rs;
    JointMatrix a;  // A = Rs Rs^T = R R^T scale^2, exactly but where an entry of R R^T is subnormal
    each<N>([&](auto i_) {
      const int i = i_;
      each<N + 1>([&](auto k_) {
        const int k = k_;
        rs(i, k) = radii(i, k) * scale;
      });
      each<N>([&](auto j_) {
        const int j = j_;
        a(i, j) = rrt(i, j) * (scale * scale);
      });
    });
    TendonVector w = cofactors(rs);
    Scalar norm2 = Scalar(0), sum = Scalar(0);
    each<N + 1>([&](auto i_) {
      const int i = i_;
      norm2 += w(i) * w(i);
      sum += w(i);
    });
    if (!(norm2 > Scalar(0))) return MapStatus::rank_deficient;
    const JointMatrix a_inverse = symmetric_inverse(a);
    // ||A||_F ||A^-1||_F >= cond(A) = cond(R)^2 (NaN or inf if A is singular).
    Scalar fa = Scalar(0), fi = Scalar(0);
    each<N>([&](auto i_) {
      const int i = i_;
      each<N>([&](auto j_) {
        const int j = j_;
        fa += a(i, j) * a(i, j);
        fi += a_inverse(i, j) * a_inverse(i, j);
      });
    });
    const Scalar cond2 = std::sqrt(fa * fi);
    const Scalar rank_tol = Scalar(64) * detail::eps<Scalar>();
    if (!(cond2 * rank_tol < Scalar(1))) return MapStatus::rank_deficient;
    // Unit length, all positive (the sign of the sum), and as build(): an
    // element below what cond(R)^2 lets rounding reach cannot be trusted
    // to be positive.
    const Scalar unit = (sum < Scalar(0) ? Scalar(-1) : Scalar(1)) / std::sqrt(norm2);
    Scalar w_min = std::numeric_limits<Scalar>::infinity(), w_max = Scalar(0);
    each<N + 1>([&](auto i_) {
      const int i = i_;
      w(i) *= unit;
      w_min = std::min(w_min, w(i));
      w_max = std::max(w_max, w(i));
    });
    if (!(w_min > Scalar(16) * detail::eps<Scalar>() * cond2)) return MapStatus::not_tendon_controllable;
    if (!accept(w_min, w_max)) return MapStatus::ok;
    // R^+ = R^T (R R^T)^-1 of R itself: Rs^T A^-1 scale.
    PseudoInverse pinv;
    each<N + 1>([&](auto i_) {
      const int i = i_;
      each<N>([&](auto j_) {
        const int j = j_;
        Scalar p = Scalar(0);
        each<N>([&](auto k_) {
          const int k = k_;
          p += rs(k, i) * a_inverse(k, j);
        });
        pinv(i, j) = p * scale;
      });
    });
    into.set(radii, w, pinv, rrt);
    return MapStatus::ok;
  }

  // Stores a map whose w, R^+ and R R^T have been found for R, element by
  // element (see solve()).
  void set(const RMatrix& radii, const TendonVector& w, const PseudoInverse& pinv, const JointMatrix& rrt) noexcept {
    each<N + 1>([&](auto k_) {
      const int k = k_;
      each<N>([&](auto i_) {
        const int i = i_;
        R_(i, k) = P_(i, k) = radii(i, k);
        R_pinv_(k, i) = P_inv_(k, i) = pinv(k, i);
      });
      W_(k) = P_(N, k) = P_inv_(k, N) = w(k);
    });
    each<N>([&](auto i_) {
      const int i = i_;
      each<N>([&](auto j_) {
        const int j = j_;
        RRt_(i, j) = rrt(i, j);
      });
    });
  }

  MapStatus build(const RMatrix& radii) noexcept {
    const JointMatrix rrt = radii * radii.transpose();
    // The rank test, the null space and R^+ are computed on R scaled by a
    // power of two (exact) so that its largest entry lies in [1/2, 1): the
    // products and pivots then stay far from underflow and overflow for
    // every accepted magnitude. W is scale-free; R^+ scales back by the same
    // factor (R = Rs / scale, so R^+ = scale Rs^+).
    Scalar scale = Scalar(1);
    const MapStatus in_range = range(radii, rrt, scale);
    if (in_range != MapStatus::ok) return in_range;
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
    set(radii, w, pinv, rrt);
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
