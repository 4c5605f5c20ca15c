#pragma once
// Shared pieces of the libFuzzer harnesses: turning fuzz bytes into
// scalars that reach the interesting places (typical magnitudes, the
// special values of IEEE arithmetic, raw bit patterns), and a check that
// aborts with a message, so that libFuzzer records the input.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include <fuzzer/FuzzedDataProvider.h>

namespace tendon_fuzz {

/// Aborts (libFuzzer then saves the input as a crash) when an invariant fails.
#define TENDON_FUZZ_CHECK(cond, ...)                                                      \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "invariant failed at %s:%d: %s\n", __FILE__, __LINE__, #cond); \
      std::fprintf(stderr, __VA_ARGS__);                                                  \
      std::fprintf(stderr, "\n");                                                         \
      std::abort();                                                                       \
    }                                                                                     \
  } while (0)

/// double -> S without the undefined behaviour of an out-of-range
/// conversion: beyond the range of S it gives an infinity.
template <class S>
S narrow(double v) {
  if (std::isfinite(v) && std::abs(v) > static_cast<double>(std::numeric_limits<S>::max()))
    return v > 0 ? std::numeric_limits<S>::infinity() : -std::numeric_limits<S>::infinity();
  return static_cast<S>(v);
}

/// Reads values from the fuzz input; past its end every read gives zero.
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) : fdp_(data, size) {}

  std::uint8_t byte() { return fdp_.ConsumeIntegral<std::uint8_t>(); }
  bool flag() { return (byte() & 1u) != 0; }
  int choice(int n) { return static_cast<int>(byte() % static_cast<unsigned>(n)); }

  /// A scalar: mostly typical * [-2, 2] (a 20-bit fraction, exact zero
  /// included), sometimes a special value or a raw bit pattern.
  template <class S>
  S scalar(S typical) {
    const int kind = choice(16);
    if (kind == 0) {
      S v = S(0);
      const std::vector<std::uint8_t> bits = fdp_.ConsumeBytes<std::uint8_t>(sizeof(S));
      if (!bits.empty()) std::memcpy(&v, bits.data(), bits.size());
      return v;
    }
    if (kind == 1) {
      using L = std::numeric_limits<S>;
      const S specials[] = {L::quiet_NaN(), L::infinity(),   -L::infinity(),   L::max(), -L::max(), L::min(),
                            -L::min(),      L::denorm_min(), -L::denorm_min(), S(0),     -S(0),     L::epsilon(),
                            S(1),           -S(1),           L::max() / S(16)};
      return specials[choice(static_cast<int>(sizeof specials / sizeof specials[0]))];
    }
    if (kind == 2) {
      // A wide spread of magnitudes: typical * 10^k, k in [-40, 40].
      const int k = choice(81) - 40;
      const double sign = flag() ? 1.0 : -1.0;
      return narrow<S>(sign * static_cast<double>(typical) * std::pow(10.0, k));
    }
    const std::int32_t i = fdp_.ConsumeIntegralInRange<std::int32_t>(-(1 << 20), 1 << 20);
    return typical * static_cast<S>(static_cast<double>(i) / static_cast<double>(1 << 19));
  }

  std::size_t remaining() { return fdp_.remaining_bytes(); }

 private:
  FuzzedDataProvider fdp_;
};

}  // namespace tendon_fuzz
