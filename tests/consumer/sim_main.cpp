// Runs the simulated R2 index finger under the joint-space law for 0.5 s
// through the installed (or added) tendon::sim, a host program with
// exceptions and the standard library; the exit status tells the runner.
#include <cmath>
#include <cstdint>

#include <tendon/sim.hpp>  // the loop runner too
#include <tendon/tendon.hpp>

int main() {
  using Controller = tendon::JointSpaceController3d;
  const auto map = tendon::presets::r2_index<double>();
  if (!map) return 1;
  const auto tda = tendon::TensionDistribution3d::create(*map, {8.9, 178.0});
  if (!tda) return 1;
  Controller::Config c;
  c.gains.kp.setConstant(8529.0);
  c.gains.kp_internal = 0.27;
  c.gains.kd = 320.0;
  c.stiffness.k << 0.3, 0.2, 0.2;
  c.safety.u_max = 24.0;
  auto ctl = Controller::create(*tda, c);
  if (!ctl) return 1;

  const auto config = tendon::sim::r2_index_plant_config();
  tendon::sim::Plant<3> plant(config);
  plant.set_actuator_position(ctl->preload_tensions().cwiseQuotient(config.tendon_stiffness));

  tendon::sim::LoopConfig loop;
  loop.duration = 0.5;
  std::int64_t bad = 0;
  auto reference = [](std::int64_t, double) {
    Controller::Reference ref;
    ref.q_d << 0.0, 0.2, 0.2;
    return ref;
  };
  auto log = [&](std::int64_t, double, const tendon::sim::Plant<3>&, const Controller::Input&,
                 const Controller::Output& out, tendon::ControlStatus status) {
    if (status != tendon::ControlStatus::ok || !out.u.allFinite()) ++bad;
  };
  const std::int64_t ticks = tendon::sim::run_simulated(plant, *ctl, loop, reference, log);
  const auto& s = plant.state();
  const bool moved = s.q(1) > 0.05 && s.q.allFinite() && s.tension.minCoeff() > 0.0;
  return ticks == 500 && bad == 0 && moved ? 0 : 1;
}
