#pragma once
/// \file
/// Small numeric helpers shared by the core headers (internal).

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

/// Keeps a function out of line where the compiler supports it (the
/// real-time core's rarely taken or per-pose paths, so that they do not
/// change how the hot path inlines).
#if defined(__GNUC__) || defined(__clang__)
#define TENDON_NOINLINE __attribute__((noinline))
#else
#define TENDON_NOINLINE
#endif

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

template <class F, int... I>
void repeat_each(const F& f, std::integer_sequence<int, I...> /*indices*/) noexcept {
  (f(std::integral_constant<int, I>{}), ...);
}

/// f(i) for i = 0 .. M-1 (f takes `auto`; convert it to int before
/// indexing): a plain loop, or, Unrolled, one call per i with i a
/// compile-time constant (std::integral_constant<int, i>), which unrolls
/// the loop on any compiler. The per-pose rebuild of a finger whose arms
/// change with the pose runs its small loops every tick unrolled; the
/// constant arms' construction runs the same body once, as a loop, and
/// keeps its flash.
template <int M, bool Unrolled, class F>
void repeat(const F& f) noexcept {
  if constexpr (Unrolled) {
    repeat_each(f, std::make_integer_sequence<int, M>{});
  } else {
    for (int i = 0; i < M; ++i) f(i);
  }
}

/// Machine epsilon of Scalar.
template <class Scalar>
constexpr Scalar eps() noexcept {
  return std::numeric_limits<Scalar>::epsilon();
}

/// 2^-e for x = m 2^e with m in [1/2, 1) (std::frexp's e), that is the
/// power of two that brings x into [1/2, 1); x positive and normal, and
/// below 2^(max_exponent - 2) (2^126 in float, 2^1022 in double), where
/// 2^-e is still normal. From the bits of float and double (std::frexp and
/// std::ldexp are library calls on a microcontroller).
template <class Scalar>
Scalar inverse_binade(Scalar x) noexcept {
  if constexpr (std::numeric_limits<Scalar>::is_iec559 && (sizeof(Scalar) == 4 || sizeof(Scalar) == 8)) {
    using Bits = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;
    constexpr int kMantissa = std::numeric_limits<Scalar>::digits - 1;  // 23, 52
    constexpr Bits kExponentMask = (Bits(1) << (8 * sizeof(Scalar) - 1 - kMantissa)) - 1;
    constexpr Bits kBias = Bits(std::numeric_limits<Scalar>::max_exponent - 1);  // 127, 1023
    // Biased exponent b: x in [2^(b - bias), 2^(b - bias + 1)), so e = b -
    // bias + 1, and 2^-e has the biased exponent 2 bias - 1 - b.
    Bits bits = 0;
    std::memcpy(&bits, &x, sizeof bits);
    const Bits out = (2 * kBias - 1 - ((bits >> kMantissa) & kExponentMask)) << kMantissa;
    Scalar r = Scalar(0);
    std::memcpy(&r, &out, sizeof r);
    return r;
  } else {
    int e = 0;
    static_cast<void>(std::frexp(x, &e));
    return std::ldexp(Scalar(1), -e);
  }
}

}  // namespace tendon::detail
