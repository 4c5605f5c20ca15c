// Cost of the simulated plant, both integrators side by side: one 1 ms
// controller period of the R2 default and the sensor update, for the fast
// integrator (two exact 500 us segments where the plant is linear) and the
// reference (40 Runge-Kutta sub-steps of 25 us). The counter
// sim_s_per_wall_s is simulated seconds per wall-clock second for the plant
// alone (1 ms of simulated time per iteration), by wall-clock time: on a
// busy machine compare the CPU column too. exact_fraction is the share of
// segments the fast plant solved exactly (the rest ran as Runge-Kutta
// sub-steps).
#include <cmath>

#include <benchmark/benchmark.h>
#include <tendon/sim.hpp>

namespace {

using tendon::sim::PlantIntegrator;

// The counters of a benchmark whose iterations are 1 ms steps of `plant`.
template <int N>
void count_1ms_steps(benchmark::State& state, const tendon::sim::Plant<N>& plant) {
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(1e-3 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  const auto& s = plant.state();
  const double segments = static_cast<double>(s.exact_segments + s.rk4_segments);
  state.counters["exact_fraction"] = segments > 0 ? static_cast<double>(s.exact_segments) / segments : 0.0;
}

void plant_step_r2(benchmark::State& state, PlantIntegrator integrator, bool noisy) {
  auto config = tendon::sim::r2_index_plant_config();
  if (!noisy) config.sensors = tendon::sim::ideal_sensors<3>();
  config.integrator = integrator;
  tendon::sim::Plant<3> plant(config);
  // Every motor pulling, mostly along R2's null space w (tensions that
  // give no joint torque) and a little across it: the internal tension
  // swings between about 40 and 60 N, the finger moves by a few tenths of a
  // degree, every tendon stays taut, no limit is reached (the plant starts
  // over every 20 simulated seconds).
  const Eigen::Vector4d w(0.347, 0.632, 0.490, 0.490);
  const Eigen::Vector4d high = 0.4 * w / 0.632 + Eigen::Vector4d(0.01, 0.0, -0.01, 0.0);
  const Eigen::Vector4d low = 0.27 * w / 0.632 - Eigen::Vector4d(0.01, 0.0, -0.01, 0.0);
  plant.set_actuator_position(50.0 * w / 7.0e4);
  Eigen::Vector4d u = high;
  int n = 0, since_reset = 0;
  for (auto _ : state) {
    if (++n == 200) {
      u = u == high ? low : high;
      n = 0;
    }
    if (++since_reset == 20000) {  // before the slow drift of q reaches a limit
      plant.reset();
      plant.set_actuator_position(50.0 * w / 7.0e4);
      since_reset = 0;
    }
    plant.step(u, 1e-3);
    benchmark::DoNotOptimize(plant.sensors());
  }
  count_1ms_steps(state, plant);
}
BENCHMARK_CAPTURE(plant_step_r2, native, PlantIntegrator::fast, true)
    ->Name("plant/step_1ms/r2-index/native")
    ->UseRealTime();
BENCHMARK_CAPTURE(plant_step_r2, reference, PlantIntegrator::reference, true)
    ->Name("plant/step_1ms/r2-index/reference")
    ->UseRealTime();
BENCHMARK_CAPTURE(plant_step_r2, native_ideal, PlantIntegrator::fast, false)
    ->Name("plant/step_1ms/r2-index/ideal-sensors/native")
    ->UseRealTime();
BENCHMARK_CAPTURE(plant_step_r2, reference_ideal, PlantIntegrator::reference, false)
    ->Name("plant/step_1ms/r2-index/ideal-sensors/reference")
    ->UseRealTime();

// The two-joint finger of fingers/examples/pose-dependent.json (its
// moment-arm polynomials, inertia, damping and range; R2's actuators and
// tendons, ideal sensors) swept through its range: voltages from the pose
// error through R(0)^T towards a target that sweeps both joints, damped
// on the actuators' speed, so that the finger crosses the fast
// integrator's bins of pose all the time. `constant` runs the same with
// the arms held at q = 0 (the constant-arm fast plant), for the ratio.
tendon::sim::PlantConfig<2> pose_dependent_config(bool arms_change) {
  tendon::sim::PlantConfig<2> c;
  c.R << 0.007, -0.006, -0.006, 0.005, 0.004, -0.006;
  if (arms_change) {
    c.arm_terms[0] << 0.0015, 0.0, 0.0, 0.0, -0.001, 0.0012;
    c.arm_terms[1] << 0.0, 0.0, 0.0008, 0.0, 0.0, -0.0004;
  }
  c.joint_inertia << 1.2e-4, 3.0e-5;
  c.joint_damping << 4.0e-3, 1.0e-3;
  c.q_min << -10.0 * M_PI / 180.0, -5.0 * M_PI / 180.0;
  c.q_max << 95.0 * M_PI / 180.0, 100.0 * M_PI / 180.0;
  c.sensors = tendon::sim::ideal_sensors<2>();
  return c;
}

void plant_step_pose(benchmark::State& state, PlantIntegrator integrator, bool arms_change) {
  auto config = pose_dependent_config(arms_change);
  config.integrator = integrator;
  tendon::sim::Plant<2> plant(config);
  const Eigen::Vector3d x0 = Eigen::Vector3d::Constant(8e-4);
  plant.set_actuator_position(x0);
  int k = 0;
  for (auto _ : state) {
    const double t = 1e-3 * static_cast<double>(k++ % 16000);  // the sweep's period
    const Eigen::Vector2d target(0.8 + 0.6 * std::sin(2.0 * M_PI * t / 1.6),
                                 0.8 + 0.6 * std::sin(2.0 * M_PI * t / 1.1 + 1.0));
    const auto& s = plant.state();
    const Eigen::Vector3d u =
        Eigen::Vector3d::Constant(0.4) + 150.0 * config.R.transpose() * (target - s.q) - 50.0 * s.xdot;
    plant.step(u, 1e-3);
    benchmark::DoNotOptimize(plant.sensors());
  }
  count_1ms_steps(state, plant);
}
BENCHMARK_CAPTURE(plant_step_pose, native, PlantIntegrator::fast, true)
    ->Name("plant/step_1ms/pose-dependent/native")
    ->UseRealTime();
BENCHMARK_CAPTURE(plant_step_pose, reference, PlantIntegrator::reference, true)
    ->Name("plant/step_1ms/pose-dependent/reference")
    ->UseRealTime();
BENCHMARK_CAPTURE(plant_step_pose, constant_native, PlantIntegrator::fast, false)
    ->Name("plant/step_1ms/pose-dependent/arms-at-q0/native")
    ->UseRealTime();

// Building a plant: the fast integrator computes its matrix exponentials
// here (campaigns build one per run).
void plant_construct_r2(benchmark::State& state, PlantIntegrator integrator) {
  auto config = tendon::sim::r2_index_plant_config();
  config.integrator = integrator;
  for (auto _ : state) {
    tendon::sim::Plant<3> plant(config);
    benchmark::DoNotOptimize(plant.state());
  }
}
BENCHMARK_CAPTURE(plant_construct_r2, native, PlantIntegrator::fast)->Name("plant/construct/r2-index/native");
BENCHMARK_CAPTURE(plant_construct_r2, reference, PlantIntegrator::reference)
    ->Name("plant/construct/r2-index/reference");

}  // namespace

BENCHMARK_MAIN();
