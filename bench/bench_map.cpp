// Cost of building a tendon map (setup, not the 1 kHz path) and of the
// per-tick space maps.
#include <benchmark/benchmark.h>
#include <tendon/tendon.hpp>

namespace {

template <class Scalar>
void map_create_r2(benchmark::State& state) {
  const auto r = tendon::presets::r2_index_radii<Scalar>();
  for (auto _ : state) {
    auto map = tendon::TendonMap<3, Scalar>::create(r);
    benchmark::DoNotOptimize(map);
  }
}
BENCHMARK_TEMPLATE(map_create_r2, double)->Name("map/create/r2-index/double");
BENCHMARK_TEMPLATE(map_create_r2, float)->Name("map/create/r2-index/float");

void map_tensions_r2(benchmark::State& state) {
  const auto map = *tendon::presets::r2_index<double>();
  Eigen::Vector4d tau_bar(0.1, 0.2, -0.1, 20.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(tau_bar);
    auto f = map.tensions(tau_bar);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(map_tensions_r2)->Name("map/tensions/r2-index/double");

}  // namespace

BENCHMARK_MAIN();
