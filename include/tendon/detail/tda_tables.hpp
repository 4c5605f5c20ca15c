#pragma once
/// \file
/// Precomputed data shared by the three tension distribution solvers, and
/// the steps they have in common (internal).
///
/// Every solver works with the rows of (16) divided by w_i > 0:
///   f_i / w_i = alpha u_i + t,   u = diag(w)^-1 R^+ tau* = diag(w)^-1 v,
/// so that f_min <= f_i <= f_max reads a_i <= alpha u_i + t <= b_i with
/// a_i = f_min / w_i and b_i = f_max / w_i. This is a row scaling of the
/// same constraints (the solutions are those of the paper's equations) that
/// costs nothing per solve, since diag(w)^-1 R^+ is precomputed, and that
/// keeps the 2 x 2 solves of Algorithm 2 free of overflow for large torques.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include "tendon/detail/numeric.hpp"
#include "tendon/tda_types.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon::detail {

template <int N, class Scalar>
struct TdaTables {
  static constexpr int kM = N + 1;  // tendons
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  using ScaledPinv = Eigen::Matrix<Scalar, N + 1, N>;
  using PairMatrix = Eigen::Matrix<Scalar, N + 1, N + 1>;

  ScaledPinv G = ScaledPinv::Zero();      // diag(w)^-1 R^+ [1/m]: u = G tau* [N]
  ScaledPinv pinv = ScaledPinv::Zero();   // R^+ [1/m]: v = R^+ tau* [N] (the simplex of Appendix B)
  TendonVector w = TendonVector::Zero();  // W^T [1]
  TendonVector a = TendonVector::Zero();  // f_min / w_i [N]
  TendonVector b = TendonVector::Zero();  // f_max / w_i [N]
  // 1 / C(i, j) [1/N] for i != j (the diagonal stays 0), C(i, j) =
  // max(0, b_j - a_i) [N] the right-hand side
  // of the pair constraint alpha (u_j - u_i) <= b_j - a_i, and +inf where
  // C(i, j) = 0: the exact solver multiplies instead of dividing. (15) makes
  // C >= 0; the max removes a rounding of -1 ulp when (15) holds with
  // equality.
  PairMatrix inv_C = PairMatrix::Zero();
  Scalar f_min = Scalar(0);      // [N]
  Scalar f_max = Scalar(0);      // [N]
  Scalar bound_tol = Scalar(0);  // [N], 16 ulps of f_max (see within())
  Scalar t_safe = Scalar(0);     // [N], max_i a_i: the least t at alpha = 0
  // Appendix B renumbers the tendons by ascending w.
  int order[static_cast<std::size_t>(N) + 1] =
      {};  // order[k]: the tendon with the k-th smallest w (ties: lowest index first)
  TendonVector ratio = TendonVector::Zero();  // w_order[k] / w_order[0] >= 1

  /// Rounding allowance of a computed tension f_i = w_i (alpha u_i + t):
  /// 16 ulps of f_max plus 16 ulps of the terms it is summed from (which
  /// cancel when f_i sits on a bound). 3.2e-12 N at f_max = 100 N in double.
  static constexpr Scalar kBoundUlps = Scalar(16);

  void build(const TendonMap<N, Scalar>& map, const TensionLimits<Scalar>& limits) noexcept {
    fill(map, limits);
    rank();
  }

  /// Everything but the simplex's renumbering (rank()); Unrolled for a
  /// pose-dependent finger, which fills the tables every tick.
  template <bool Unrolled = false>
  void fill(const TendonMap<N, Scalar>& map, const TensionLimits<Scalar>& limits) noexcept {
    f_min = limits.f_min;
    f_max = limits.f_max;
    t_safe = Scalar(0);
    repeat<kM, Unrolled>([&](auto i_) {
      const int i = i_;
      w(i) = map.W()(i);
      repeat<N, Unrolled>([&](auto j_) {
        const int j = j_;
        pinv(i, j) = map.pseudo_inverse()(i, j);
        G(i, j) = pinv(i, j) / w(i);
      });
      a(i) = f_min / w(i);
      b(i) = f_max / w(i);
      t_safe = i == 0 ? a(i) : std::max(t_safe, a(i));
    });
    // The pairs i != j only (the diagonal is never read). c is +0 where b_j
    // = a_i (std::max returns its first argument unless the second is
    // greater), and 1 / +0 = +inf in IEEE arithmetic.
    static_assert(std::numeric_limits<Scalar>::is_iec559, "the tables rely on IEEE division by +0");
    repeat<kM, Unrolled>([&](auto i_) {
      const int i = i_;
      repeat<kM, Unrolled>([&](auto j_) {
        const int j = j_;
        if (i != j) inv_C(i, j) = Scalar(1) / std::max(Scalar(0), b(j) - a(i));
      });
    });
    bound_tol = kBoundUlps * eps<Scalar>() * f_max;
  }

  /// order and ratio, for the simplex of Appendix B, from w.
  void rank() noexcept {
    // Insertion sort by ascending w: stable, bounded (kM <= 17).
    for (int i = 0; i < kM; ++i) order[i] = i;
    for (int i = 1; i < kM; ++i) {
      const int k = order[i];
      int j = i - 1;
      while (j >= 0 && w(order[j]) > w(k)) {
        order[j + 1] = order[j];
        --j;
      }
      order[j + 1] = k;
    }
    for (int k = 0; k < kM; ++k) ratio(k) = w(order[k]) / w(order[0]);
  }

  /// True when every tension f_i = w_i (alpha u_i + t) is within the
  /// limits, up to the rounding allowance.
  bool within(const TendonVector& f, Scalar alpha, const TendonVector& u, Scalar t) const noexcept {
    const Scalar rel = kBoundUlps * eps<Scalar>();
    for (int i = 0; i < kM; ++i) {
      const Scalar tol = bound_tol + rel * w(i) * (std::abs(alpha * u(i)) + std::abs(t));
      if (!(f(i) >= f_min - tol) || !(f(i) <= f_max + tol)) return false;
    }
    return true;
  }

  /// f clamped into [f_min, f_max]; for an f that within() accepts this
  /// moves each element by no more than its rounding allowance.
  TendonVector clamped(const TendonVector& f) const noexcept { return f.cwiseMax(f_min).cwiseMin(f_max); }

  /// The defined output for an input that cannot be solved: alpha = 0 and
  /// the least internal preload, f = t w with t = f_min / min w, so that
  /// min f = f_min and, by (15), max f <= f_max.
  SolveStatus invalid(TdaResult<N, Scalar>& out) const noexcept {
    out.alpha = Scalar(0);
    out.t = t_safe;
    out.f = clamped(t_safe * w);
    out.iterations = 0;
    return SolveStatus::invalid_input;
  }

  /// Stores a solution that meets the bounds up to rounding: f is
  /// clamped into the box and the status says whether alpha was reduced.
  SolveStatus accept(Scalar alpha, Scalar t, const TendonVector& f, int iterations,
                     TdaResult<N, Scalar>& out) const noexcept {
    out.alpha = alpha;
    out.t = t;
    out.f = clamped(f);
    out.iterations = iterations;
    return alpha < Scalar(1) ? SolveStatus::scaled : SolveStatus::ok;
  }

  /// Stores the last iterate of a solver stopped by its bound, unclamped:
  /// it may lie outside the limits, and the status says so.
  static SolveStatus capped(Scalar alpha, Scalar t, const TendonVector& f, int iterations,
                            TdaResult<N, Scalar>& out) noexcept {
    out.alpha = alpha;
    out.t = t;
    out.f = f;
    out.iterations = iterations;
    return SolveStatus::capped;
  }
};

}  // namespace tendon::detail
