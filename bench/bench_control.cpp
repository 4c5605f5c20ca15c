// One controller tick (TDA + law) for both laws, in double and float, the
// joint-space tick on moment arms that change with the pose, and
// the R2 step out and back in the 1 kHz loop with the simulated plant, on
// both integrators, in simulated seconds per wall second (the
// "sim_s_per_wall_s" counter).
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
  c.stiffness.k << Scalar(0.3), Scalar(0.2), Scalar(0.2);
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

// Ticks `tick(reading, ref, out)` on the pool of readings towards the step's target.
template <class Controller, class Scalar, class Tick>
void tick_loop(benchmark::State& state, Tick&& tick) {
  const auto pool = input_pool<Scalar>();
  typename Controller::Reference ref;
  ref.q_d << Scalar(0), Scalar(0.785), Scalar(1.571);
  typename Controller::Output out;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tick(pool[k], ref, out));
    benchmark::DoNotOptimize(out.u.data());
    k = (k + 1) & 4095;
  }
}

template <class Controller, class Scalar>
void controller_tick(benchmark::State& state) {
  const auto map = *tendon::presets::r2_index<Scalar>();
  const auto tda = *tendon::TensionDistribution<3, Scalar>::create(map, {Scalar(8.9), Scalar(178)});
  auto ctl = *Controller::create(tda, config<Controller>());
  tick_loop<Controller, Scalar>(state,
                                [&](const auto& in, const auto& ref, auto& out) { return ctl.update(in, ref, out); });
}

// The same tick on moment arms that change with the pose: R2's arms with a
// linear and a quadratic term of a tenth of them (Controller::update(arms,
// ...): the map at the measured pose, the TDA's tables and the floor
// rebuilt, then the law), on the same readings.
template <class Controller, class Scalar>
void controller_tick_pose(benchmark::State& state) {
  using Arms = tendon::PoseMap<3, Scalar, 2>;
  typename Arms::Coefficients c;
  c[0] = tendon::presets::r2_index_radii<Scalar>();
  c[1] = Scalar(0.1) * c[0];
  c[2] = Scalar(-0.03) * c[0];
  const auto arms = *Arms::create(c, Eigen::Matrix<Scalar, 3, 1>::Constant(Scalar(-0.3)),
                                  Eigen::Matrix<Scalar, 3, 1>::Constant(Scalar(1.7)));
  const auto tda = *tendon::TensionDistribution<3, Scalar>::create(*arms.at(Eigen::Matrix<Scalar, 3, 1>::Zero()),
                                                                   {Scalar(8.9), Scalar(178)});
  auto ctl = *Controller::create(tda, config<Controller>());
  tick_loop<Controller, Scalar>(
      state, [&](const auto& in, const auto& ref, auto& out) { return ctl.update(arms, in, ref, out); });
}
BENCHMARK_TEMPLATE(controller_tick, tendon::JointSpaceController<3, double>, double)->Name("tick/joint/double");
BENCHMARK_TEMPLATE(controller_tick_pose, tendon::JointSpaceController<3, double>, double)
    ->Name("tick/joint/double/pose");
BENCHMARK_TEMPLATE(controller_tick_pose, tendon::JointSpaceController<3, float>, float)->Name("tick/joint/float/pose");
BENCHMARK_TEMPLATE(controller_tick, tendon::TendonSpaceController<3, double>, double)->Name("tick/tendon/double");
BENCHMARK_TEMPLATE(controller_tick, tendon::JointSpaceController<3, float>, float)->Name("tick/joint/float");
BENCHMARK_TEMPLATE(controller_tick, tendon::TendonSpaceController<3, float>, float)->Name("tick/tendon/float");

// The R2 step out and back per iteration, as `tendon-sim step` runs it:
// 8 simulated seconds, the reference at (0, 45, 90) deg for the first half
// and at zero for the second, 8000 ticks of read, update, write against the
// R2 plant with its noisy sensors, on either integrator (the plant reset
// and preloaded at the start of each iteration, outside the timing).
template <class Controller>
void step_loop(benchmark::State& state, tendon::sim::PlantIntegrator integrator) {
  const auto map = *tendon::presets::r2_index<double>();
  const auto tda = *tendon::TensionDistribution<3, double>::create(map, {8.9, 178.0});
  auto cfg = tendon::sim::r2_index_plant_config();
  cfg.integrator = integrator;
  tendon::sim::Plant<3> plant(cfg);
  typename Controller::Reference out_ref, back_ref;
  out_ref.q_d << 0.0, 0.785, 1.571;
  back_ref.q_d.setZero();
  typename Controller::Input in;
  typename Controller::Output out;
  double simulated = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    plant.reset();
    plant.set_actuator_position(Eigen::Vector4d::Constant(10.0 / 7e4));
    auto ctl = *Controller::create(tda, config<Controller>());
    state.ResumeTiming();
    for (int k = 0; k < 8000; ++k) (void)tendon::sim::tick(plant, ctl, in, k < 4000 ? out_ref : back_ref, out, 1e-3);
    simulated += 8.0;
    benchmark::DoNotOptimize(plant.state().q.data());
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  const auto& s = plant.state();
  const double segments = static_cast<double>(s.exact_segments + s.rk4_segments);
  state.counters["exact_fraction"] = segments > 0 ? static_cast<double>(s.exact_segments) / segments : 0.0;
}
void step_loop_joint(benchmark::State& state, tendon::sim::PlantIntegrator integrator) {
  step_loop<tendon::JointSpaceController<3, double>>(state, integrator);
}
void step_loop_tendon(benchmark::State& state, tendon::sim::PlantIntegrator integrator) {
  step_loop<tendon::TendonSpaceController<3, double>>(state, integrator);
}
BENCHMARK_CAPTURE(step_loop_joint, native, tendon::sim::PlantIntegrator::fast)
    ->Name("loop/joint/r2-step-8s/native")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(step_loop_joint, reference, tendon::sim::PlantIntegrator::reference)
    ->Name("loop/joint/r2-step-8s/reference")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(step_loop_tendon, native, tendon::sim::PlantIntegrator::fast)
    ->Name("loop/tendon/r2-step-8s/native")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(step_loop_tendon, reference, tendon::sim::PlantIntegrator::reference)
    ->Name("loop/tendon/r2-step-8s/reference")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
