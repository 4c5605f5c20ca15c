#pragma once
// What bench_tda's translation units share: the input pools and the
// per-shape registration, one object per N (bench_tda_random.cpp).
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace tendon_bench {

constexpr std::size_t kPool = 4096;  // inputs per pool, a power of two
constexpr std::size_t kMask = kPool - 1;

template <int N, class S>
using JointVectors = std::vector<Eigen::Matrix<S, N, 1>, Eigen::aligned_allocator<Eigen::Matrix<S, N, 1>>>;

/// Registers tda/N<N>/{floor,exact}/random (defined for N = 1..6, one
/// object each, compiled from bench_tda_random.cpp with TENDON_BENCH_N).
template <int N>
void register_random();

}  // namespace tendon_bench
