// One controller tick (TDA + law) for both laws, in double and float, and
// the full 1 kHz loop with the simulated plant in simulated seconds per
// wall second (the "sim_s_per_wall_s" counter).
#include <random>
#include <type_traits>
#include <vector>

#include <benchmark/benchmark.h>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>
#include <tendon/tendon.hpp>

namespace {

// Gains of the magnitude the step experiment uses: joint space k_p
// 8529 V/(N*m^2) on every joint and k_pi 0.27 V/N, tendon space k_p 0.27 V/N.
template <class Controller>
typename Controller::Config config() {
  using Scalar = typename Controller::Scalar;
  typename Controller::Config c;
  if constexpr (std::is_same_v<typename Controller::Gains, tendon::JointSpaceGains<3, Scalar>>) {
    c.gains.kp.setConstant(Scalar(8529));
    c.gains.kp_internal = Scalar(0.27);
  } else {
    c.gains.kp = Scalar(0.27);
  }
  c.gains.kd = Scalar(320);
  c.stiffness.stiffness << Scalar(0.3), Scalar(0.2), Scalar(0.2);
  c.safety.u_max = Scalar(24);
  return c;
}

// Readings spread over what the step experiment sees.
template <class Scalar>
std::vector<tendon::ControllerInput<3, Scalar>> input_pool() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uf(5.0, 60.0), uv(-0.01, 0.01), uq(-0.3, 1.7);
  std::vector<tendon::ControllerInput<3, Scalar>> pool(4096);
  for (auto& in : pool) {
    for (int i = 0; i < 4; ++i) {
      in.tension(i) = static_cast<Scalar>(uf(rng));
      in.actuator_velocity(i) = static_cast<Scalar>(uv(rng));
    }
    for (int i = 0; i < 3; ++i) in.joint_angle(i) = static_cast<Scalar>(uq(rng));
  }
  return pool;
}

template <class Controller, class Scalar>
void controller_tick(benchmark::State& state) {
  const auto map = *tendon::presets::r2_index<Scalar>();
  const auto tda = *tendon::TensionDistribution<3, Scalar>::create(map, {Scalar(8.9), Scalar(178)});
  auto ctl = *Controller::create(tda, config<Controller>());
  const auto pool = input_pool<Scalar>();
  typename Controller::Reference ref;
  ref.q_d << Scalar(0), Scalar(0.785), Scalar(1.571);
  typename Controller::Output out;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctl.update(pool[k], ref, out));
    benchmark::DoNotOptimize(out.u.data());
    k = (k + 1) & 4095;
  }
}
BENCHMARK_TEMPLATE(controller_tick, tendon::JointSpaceController<3, double>, double)->Name("tick/joint/double");
BENCHMARK_TEMPLATE(controller_tick, tendon::TendonSpaceController<3, double>, double)->Name("tick/tendon/double");
BENCHMARK_TEMPLATE(controller_tick, tendon::JointSpaceController<3, float>, float)->Name("tick/joint/float");
BENCHMARK_TEMPLATE(controller_tick, tendon::TendonSpaceController<3, float>, float)->Name("tick/tendon/float");

// One simulated second of the step experiment per iteration: 1000 ticks of
// read, update, write with the R2 plant.
template <class Controller>
void full_loop(benchmark::State& state) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution<3, double>::create(map, {8.9, 178.0});
  auto ctl = *Controller::create(tda, config<Controller>());
  const auto cfg = tendon::sim::r2_index_plant_config();
  tendon::sim::Plant<3> plant(cfg);
  plant.set_actuator_position(Eigen::Vector4d::Constant(10.0 / 7e4));
  typename Controller::Reference ref;
  ref.q_d << 0.0, 0.785, 1.571;
  typename Controller::Input in;
  typename Controller::Output out;
  double simulated = 0.0;
  for (auto _ : state) {
    for (int k = 0; k < 1000; ++k) (void)tendon::sim::tick(plant, ctl, in, ref, out, 1e-3);
    simulated += 1.0;
    benchmark::DoNotOptimize(plant.state().q.data());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK_TEMPLATE(full_loop, tendon::JointSpaceController<3, double>)
    ->Name("loop/joint/1s")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(full_loop, tendon::TendonSpaceController<3, double>)
    ->Name("loop/tendon/1s")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
