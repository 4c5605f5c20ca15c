// tda/N<n>/{floor,exact}/random of bench_tda for n = TENDON_BENCH_N: one
// object per shape, so that the shapes compile in parallel.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <tendon/tendon.hpp>

#include "bench_tda_pool.hpp"
#include "random_maps.hpp"

namespace {

using tendon_bench::JointVectors;
using tendon_bench::kMask;
using tendon_bench::kPool;

// Random maps with N joints; torques far outside (Gaussian, 0.1 to 10 times
// the finger's strength), cycling through 16 maps.
template <int N>
struct RandomSetup {
  std::vector<tendon::TensionDistribution<N, double>> tdas;
  JointVectors<N, double> pool;
  RandomSetup() {
    std::mt19937_64 rng(100 + N);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < 16; ++k) {
      const auto rm = tendon_test::random_map<N, double>(rng);
      const auto map = *tendon::TendonMap<N, double>::create(rm.R);
      tdas.push_back(*tendon::TensionDistribution<N, double>::create(map, {5.0, map.min_f_max(5.0) * 4.0}));
    }
    for (std::size_t i = 0; i < kPool; ++i) {
      Eigen::Matrix<double, N, 1> d;
      for (int j = 0; j < N; ++j) d(j) = g(rng);
      pool.push_back(d.normalized() * 0.006 * 100.0 * std::pow(10.0, u(rng)));
    }
  }
};

template <int N>
void random_exact_bench(benchmark::State& state) {
  const RandomSetup<N> s;
  std::size_t i = 0;
  typename tendon::TensionDistribution<N, double>::Result r;
  for (auto _ : state) {
    const std::size_t k = i++;
    static_cast<void>(s.tdas[k & 15].solve(s.pool[k & kMask], r));
    benchmark::DoNotOptimize(r);
  }
}

template <int N>
void random_floor_bench(benchmark::State& state) {
  const RandomSetup<N> s;
  std::size_t i = 0;
  Eigen::Matrix<double, N + 1, 1> v;
  for (auto _ : state) {
    const std::size_t k = i++;
    v.noalias() = s.tdas[k & 15].map().pseudo_inverse() * s.pool[k & kMask];
    benchmark::DoNotOptimize(v);
  }
}

}  // namespace

namespace tendon_bench {

template <int N>
void register_random() {
  const std::string n = "tda/N" + std::to_string(N);
  benchmark::RegisterBenchmark((n + "/floor/random").c_str(), random_floor_bench<N>);
  benchmark::RegisterBenchmark((n + "/exact/random").c_str(), random_exact_bench<N>);
}

template void register_random<TENDON_BENCH_N>();

}  // namespace tendon_bench
