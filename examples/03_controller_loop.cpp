// Example 3: the whole host loop at 1 kHz for 2 s. The joint-space
// controller (30) with the stiffness law (22), built from the map, the
// tension limits and its configuration, steps the simulated R2 index finger
// to a new posture. Every joint gets the
// same closed-loop pole by its own torque gain. Exits non-zero if the
// finger misses the target or a tendon leaves its limits, so CI runs it.
#include <cmath>
#include <cstdio>

#include <tendon/sim.hpp>
#include <tendon/tendon.hpp>

int main() {
  using Controller = tendon::JointSpaceController3d;

  // The plant: motors, elastic tendons, finger, noisy sensors.
  const tendon::sim::PlantConfig<3> plant_config = tendon::sim::r2_index_plant_config();
  tendon::sim::Plant<3> plant(plant_config);
  const double g0 = tendon::sim::dc_gain(plant_config.motors[0]);  // G(0) [m/(s·V)]
  const double k_t = plant_config.tendon_stiffness(0);             // [N/m]

  // Gains: k_d = G(0)^-1; each joint's pole of (35), k_pj K_j / (G(0)^-1 + k_d),
  // at 4 rad/s; the internal tension loop (25) at 100 rad/s.
  Controller::Config config;
  config.stiffness.k << 0.3, 0.2, 0.2;  // K of Table 1 [N·m/rad]
  config.gains.kd = 1.0 / g0;
  const double lag = 1.0 / g0 + config.gains.kd;
  config.gains.kp = (4.0 * lag) * config.stiffness.k.cwiseInverse();
  config.gains.kp_internal = 100.0 * lag / k_t;
  config.safety.u_max = plant_config.motors[0].rated_voltage;
  // The tension floor (off by default: it needs the actuator's G(0) and
  // stall voltage): it keeps every tendon at or above f_min, here with
  // 0.6 N to spare for the load cells' noise.
  config.floor = tendon::sim::floor_settings(plant_config.motors[0], 0.6);

  // The map R of (18), the tension limits [N] and the configuration: the
  // controller builds its tension distribution.
  tendon::SetupStatus setup;
  auto controller = Controller::create(tendon::presets::r2_index_radii(), {8.9, 178.0}, config, setup);
  if (!controller) return std::printf("refused: %s\n", tendon::to_string(setup)), 1;

  // Start at rest with the tensions the controller asks for at rest.
  plant.set_actuator_position(controller->preload_tensions().cwiseQuotient(plant_config.tendon_stiffness));

  Controller::Input in;
  Controller::Reference ref;
  Controller::Output out;
  ref.q_d << 0.0, 0.5, 0.8;  // [rad]
  double f_lo = 1e9, f_hi = 0.0;
  int faults = 0;
  for (int k = 0; k < 2000; ++k) {  // read, update, write
    const auto& s = plant.sensors();
    in.tension = s.tension;
    in.actuator_velocity = s.actuator_velocity;
    in.joint_angle = s.joint_angle;
    const tendon::ControlStatus status = controller->update(in, ref, out);
    if (status != tendon::ControlStatus::ok && status != tendon::ControlStatus::scaled) ++faults;
    plant.step(out.u, 1e-3);
    if (k >= 500) {  // after the first tension transient
      f_lo = std::min(f_lo, plant.state().tension.minCoeff());
      f_hi = std::max(f_hi, plant.state().tension.maxCoeff());
    }
  }
  const Eigen::Vector3d q = plant.state().q;
  const double error = (q - ref.q_d).cwiseAbs().maxCoeff();
  // First order at 4 rad/s: after 2 s e^-8 = 0.03% of the step is left.
  std::printf("q after 2 s = [%.4f %.4f %.4f] rad (target [%.1f %.1f %.1f]), largest error %.4f rad\n", q(0), q(1),
              q(2), ref.q_d(0), ref.q_d(1), ref.q_d(2), error);
  std::printf("tensions after 0.5 s: %.2f .. %.2f N (limits 8.9 .. 178 N), fault ticks: %d\n", f_lo, f_hi, faults);
  const bool ok = error < 0.01 && f_lo > 8.9 - 0.3 && f_hi < 178.0 && faults == 0;
  return ok ? 0 : 1;
}
