// Cost of the simulated plant: one 1 ms controller period (40 RK4 sub-steps
// of 25 us for the R2 default) plus the sensor update. The counter
// sim_s_per_wall_s is simulated seconds per wall-clock second for the plant
// alone (1 ms of simulated time per iteration), by wall-clock time: on a
// busy machine compare the CPU column too.
#include <cmath>

#include <benchmark/benchmark.h>
#include <tendon/sim.hpp>

namespace {

void plant_step_r2(benchmark::State& state, bool noisy) {
  auto config = tendon::sim::r2_index_plant_config();
  if (!noisy) config.sensors = tendon::sim::ideal_sensors<3>();
  tendon::sim::Plant<3> plant(config);
  plant.set_actuator_position(Eigen::Vector4d(4e-4, 6e-4, 5e-4, 5e-4));
  // A voltage pattern that keeps the finger moving with every tendon taut.
  Eigen::Vector4d u(0.3, -0.2, 0.25, -0.15);
  int n = 0;
  for (auto _ : state) {
    if (++n == 200) {
      u = -u;
      n = 0;
    }
    plant.step(u, 1e-3);
    benchmark::DoNotOptimize(plant.sensors());
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["substeps"] = std::ceil(1e-3 / plant.substep() * (1.0 - 1e-12));
}
BENCHMARK_CAPTURE(plant_step_r2, noisy_sensors, true)->Name("plant/step_1ms/r2-index")->UseRealTime();
BENCHMARK_CAPTURE(plant_step_r2, ideal_sensors, false)->Name("plant/step_1ms/r2-index/ideal-sensors")->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
