#pragma once
// Seeded randomness for property tests. The case count and the seed can be
// raised from the command line of any test binary:
//   test_map --tendon-cases=100000 --tendon-seed=7

#include <cstdint>
#include <random>

namespace tendon_test {

/// Cases per randomized property (default 2000; --tendon-cases=N).
int random_cases() noexcept;
/// Base seed (default 20130101; --tendon-seed=S).
std::uint64_t random_seed() noexcept;

/// A generator seeded from the base seed and a per-test salt, so that each
/// test draws its own reproducible stream.
inline std::mt19937_64 make_rng(std::uint64_t salt) {
  return std::mt19937_64(random_seed() ^ (salt * 0x9E3779B97F4A7C15ull));
}

}  // namespace tendon_test
