#pragma once
/// \file
/// Small numeric helpers shared by the core headers (internal).

#include <Eigen/Core>
#include <cmath>
#include <limits>

namespace tendon::detail {

/// True when every coefficient of m is finite (no NaN, no infinity).
template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) noexcept {
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) return false;
    }
  }
  return true;
}

/// Machine epsilon of Scalar.
template <class Scalar>
constexpr Scalar eps() noexcept {
  return std::numeric_limits<Scalar>::epsilon();
}

}  // namespace tendon::detail
