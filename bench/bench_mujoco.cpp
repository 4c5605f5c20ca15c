// The same 1 kHz loop on the native plant and on MuJoCo, side by side in one
// run: the R2 step out and back under the joint-space law, as `tendon-sim
// step --ideal-sensors --plant P` runs it (the setup of the experiments:
// the finger file's gains and preload), 8 simulated seconds per iteration.
// The counter sim_s_per_cpu_s is simulated seconds per CPU second of the
// whole loop (plant and controller). Built when MuJoCo is found.
#include <benchmark/benchmark.h>
#include <tendon/sim/loop.hpp>
#include <tendon/sim/plant.hpp>

#include <tendon/experiments/experiments.hpp>
#include <tendon/experiments/finger_file.hpp>
#include <tendon/experiments/plants.hpp>

namespace {

using tendon::experiments::PlantKind;

void r2_step(benchmark::State& state, PlantKind kind) {
  tendon::experiments::SetupT<3> s = tendon::experiments::make_setup<3>(
      tendon::experiments::builtin_finger(), 8.9, 178.0, tendon::experiments::GainRule::fastest_pole, 4.0, true);
  tendon::experiments::PlantChoice choice;
  choice.kind = kind;
  tendon::experiments::apply_plant<3>(choice, tendon::experiments::builtin_finger(), s.plant);
  using Controller = tendon::JointSpaceController<3, double>;
  tendon::sim::Plant<3> plant(s.plant);
  Controller::Reference out_ref, back_ref;
  out_ref.q_d = tendon::experiments::builtin_finger().step_deg * (M_PI / 180.0);
  back_ref.q_d.setZero();
  Controller::Input in;
  Controller::Output out;
  double simulated = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    plant.reset();
    auto ctl = *Controller::create(s.tda, s.joint_config);
    tendon::experiments::preload(plant, s, ctl);
    state.ResumeTiming();
    for (int k = 0; k < 8000; ++k) (void)tendon::sim::tick(plant, ctl, in, k < 4000 ? out_ref : back_ref, out, 1e-3);
    simulated += 8.0;
    benchmark::DoNotOptimize(plant.state().q.data());
  }
  // A rate over the CPU time of the timed part.
  state.counters["sim_s_per_cpu_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(r2_step, native, PlantKind::native)
    ->Name("loop/joint/r2-step-8s/native")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(r2_step, mujoco, PlantKind::mujoco)
    ->Name("loop/joint/r2-step-8s/mujoco")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(r2_step, mujoco_serial, PlantKind::mujoco_serial)
    ->Name("loop/joint/r2-step-8s/mujoco-serial")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
