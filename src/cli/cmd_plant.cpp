// tendon-sim plant: prints the parameters of the default simulated plant
// (the R2 index finger with its four actuators) and what follows from them,
// G(0) of each actuator first among them.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <tendon/sim.hpp>

#include "commands.hpp"
#include "tendon/experiments/common.hpp"
#include "json.hpp"

namespace tendon_cli {

namespace {

struct PlantArgs {
  bool json = false;
};

nlohmann::json motor_json(const tendon::sim::MotorParams& m) {
  namespace ts = tendon::sim;
  const auto poles = ts::actuator_poles(m);
  nlohmann::json p = nlohmann::json::array();
  for (const auto& z : poles) p.push_back({{"re", z.real()}, {"im", z.imag()}});
  return {
      {"resistance", m.resistance},
      {"inductance", m.inductance},
      {"torque_constant", m.torque_constant},
      {"back_emf_constant", m.back_emf_constant},
      {"rotor_inertia", m.rotor_inertia},
      {"gear_inertia", m.gear_inertia},
      {"viscous_friction", m.viscous_friction},
      {"gear_ratio", m.gear_ratio},
      {"screw_lead", m.screw_lead},
      {"rated_voltage", m.rated_voltage},
      {"current_limit", m.current_limit},
      {"transmission_ratio", ts::transmission_ratio(m)},
      {"reflected_mass", ts::reflected_mass(m)},
      {"dc_gain", ts::dc_gain(m)},
      {"poles", p},
      {"electrical_time_constant", ts::electrical_time_constant(m)},
      {"mechanical_time_constant", ts::mechanical_time_constant(m)},
      {"no_load_velocity", ts::no_load_velocity(m)},
      {"stall_tension_per_volt", ts::stall_tension_per_volt(m)},
      {"stall_tension", ts::stall_tension(m)},
      {"max_tension", ts::max_tension(m)},
  };
}

template <int Size>
nlohmann::json channel_json(const tendon::sim::SensorChannelConfig<Size>& c) {
  return {{"noise_stddev", to_json(c.noise_stddev)}, {"bias", to_json(c.bias)}, {"resolution", to_json(c.resolution)}};
}

std::string line(const char* fmt, double a) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

int run_plant(const PlantArgs& args) {
  namespace ts = tendon::sim;
  const ts::PlantConfig<3> c = ts::r2_index_plant_config();
  const ts::Plant<3> plant(c);
  const double substeps_per_ms = std::ceil(1e-3 / plant.substep() * (1.0 - 1e-12));
  if (args.json) {
    nlohmann::json j;
    j["finger"] = "r2-index";
    j["n"] = 3;
    j["m"] = 4;
    j["units"] = {{"R", "m"},
                  {"resistance", "ohm"},
                  {"inductance", "H"},
                  {"torque_constant", "N*m/A"},
                  {"back_emf_constant", "V*s/rad"},
                  {"rotor_inertia", "kg*m^2"},
                  {"viscous_friction", "N*m*s/rad"},
                  {"screw_lead", "m/rev"},
                  {"transmission_ratio", "m/rad"},
                  {"reflected_mass", "kg"},
                  {"dc_gain", "m/(s*V)"},
                  {"poles", "rad/s"},
                  {"time_constants", "s"},
                  {"no_load_velocity", "m/s"},
                  {"stall_tension_per_volt", "N/V"},
                  {"tension", "N"},
                  {"tendon_stiffness", "N/m"},
                  {"tendon_damping", "N*s/m"},
                  {"joint_inertia", "kg*m^2"},
                  {"joint_damping", "N*m*s/rad"},
                  {"q", "rad"},
                  {"limit_stiffness", "N*m/rad"},
                  {"limit_damping", "N*m*s/rad"},
                  {"surface_normal", "m/rad"},
                  {"surface_stiffness", "N/m"},
                  {"substep", "s"}};
    j["R"] = to_json(c.R);
    nlohmann::json motors = nlohmann::json::array();
    for (const auto& m : c.motors) motors.push_back(motor_json(m));
    j["actuators"] = motors;
    // Per tendon, then per joint.
    for (const auto& [key, v] :
         {std::pair{"tendon_stiffness", &c.tendon_stiffness}, {"tendon_damping", &c.tendon_damping}})
      j[key] = to_json(*v);
    for (const auto& [key, v] : {std::pair{"joint_inertia", &c.joint_inertia},
                                 {"joint_damping", &c.joint_damping},
                                 {"q_min", &c.q_min},
                                 {"q_max", &c.q_max},
                                 {"limit_stiffness", &c.limit_stiffness},
                                 {"limit_damping", &c.limit_damping}})
      j[key] = to_json(*v);
    j["surface"] = {{"enabled", c.surface.enabled},
                    {"normal", to_json(c.surface.normal)},
                    {"offset", c.surface.offset},
                    {"stiffness", c.surface.stiffness},
                    {"damping", c.surface.damping}};
    j["sensors"] = {{"tension", channel_json(c.sensors.tension)},
                    {"actuator_position", channel_json(c.sensors.actuator_position)},
                    {"actuator_velocity", channel_json(c.sensors.actuator_velocity)},
                    {"joint_angle", channel_json(c.sensors.joint_angle)},
                    {"tension_full_scale", c.sensors.tension_full_scale},
                    {"velocity_from_position", c.sensors.velocity_from_position}};
    j["seed"] = c.seed;
    j["max_substep"] = c.max_substep;
    j["substep"] = plant.substep();
    j["stable_substep"] = plant.stable_substep();
    j["substeps_per_ms"] = substeps_per_ms;
    j["integrator"] =
        plant_kind_name(c.integrator == tendon::sim::PlantIntegrator::fast ? PlantKind::native : PlantKind::reference);
    j["fast_segment"] = c.fast_segment;
    j["fallback"] = "rk4";
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::cout << "simulated plant 'r2-index': 3 joints, 4 tendons, 4 actuators (SI units)\n\n"
            << format_matrix("R [m] (rows: joints, columns: tendons)", c.R, 5) << "\n";
  std::cout << "actuators (brushless DC motor + planetary gearhead + ball screw), one column each\n";
  auto row = [&](const char* name, auto value_of, const char* fmt) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "  %-34s", name);
    std::cout << buf;
    for (const auto& m : c.motors) {
      std::snprintf(buf, sizeof buf, fmt, value_of(m));
      std::cout << buf;
    }
    std::cout << "\n";
  };
  using M = ts::MotorParams;
  row(
      "G(0) [m/(s*V)]", [](const M& m) { return ts::dc_gain(m); }, " %12.5e");
  row(
      "slow pole [rad/s]", [](const M& m) { return ts::actuator_poles(m)[0].real(); }, " %12.1f");
  row(
      "fast pole [rad/s]", [](const M& m) { return ts::actuator_poles(m)[1].real(); }, " %12.1f");
  row(
      "electrical time constant [s]", [](const M& m) { return ts::electrical_time_constant(m); }, " %12.3e");
  row(
      "mechanical time constant [s]", [](const M& m) { return ts::mechanical_time_constant(m); }, " %12.3e");
  row(
      "no-load velocity [m/s]", [](const M& m) { return ts::no_load_velocity(m); }, " %12.4f");
  row(
      "max static tension [N]", [](const M& m) { return ts::max_tension(m); }, " %12.1f");
  row(
      "stall tension per volt [N/V]", [](const M& m) { return ts::stall_tension_per_volt(m); }, " %12.1f");
  row(
      "stall tension at rated V [N]", [](const M& m) { return ts::stall_tension(m); }, " %12.0f");
  row(
      "reflected mass J/rho^2 [kg]", [](const M& m) { return ts::reflected_mass(m); }, " %12.1f");
  row(
      "transmission rho [m/rad]", [](const M& m) { return ts::transmission_ratio(m); }, " %12.4e");
  row(
      "resistance [ohm]", [](const M& m) { return m.resistance; }, " %12.3f");
  row(
      "inductance [H]", [](const M& m) { return m.inductance; }, " %12.3e");
  row(
      "torque constant [N*m/A]", [](const M& m) { return m.torque_constant; }, " %12.5f");
  row(
      "back-EMF constant [V*s/rad]", [](const M& m) { return m.back_emf_constant; }, " %12.5f");
  row(
      "rotor inertia [kg*m^2]", [](const M& m) { return m.rotor_inertia; }, " %12.3e");
  row(
      "gear inertia at motor [kg*m^2]", [](const M& m) { return m.gear_inertia; }, " %12.3e");
  row(
      "viscous friction [N*m*s/rad]", [](const M& m) { return m.viscous_friction; }, " %12.3e");
  row(
      "gear ratio", [](const M& m) { return m.gear_ratio; }, " %12.2f");
  row(
      "screw lead [m/rev]", [](const M& m) { return m.screw_lead; }, " %12.3e");
  row(
      "rated voltage [V]", [](const M& m) { return m.rated_voltage; }, " %12.1f");
  row(
      "current limit [A]", [](const M& m) { return m.current_limit; }, " %12.4f");
  std::cout << "\n"
            << format_matrix("tendon stiffness [N/m]", c.tendon_stiffness.transpose(), 0)
            << format_matrix("tendon damping [N*s/m] (while taut)", c.tendon_damping.transpose(), 1) << "\n"
            << format_matrix("joint inertia [kg*m^2] (yaw, proximal, medial)", c.joint_inertia.transpose(), 7)
            << format_matrix("joint damping [N*m*s/rad]", c.joint_damping.transpose(), 4)
            << format_matrix("q_min [rad]", c.q_min.transpose(), 3)
            << format_matrix("q_max [rad]", c.q_max.transpose(), 3)
            << format_matrix("limit stiffness [N*m/rad]", c.limit_stiffness.transpose(), 1)
            << format_matrix("limit damping [N*m*s/rad]", c.limit_damping.transpose(), 3) << "\n";
  {
    char buf[240];
    std::snprintf(
        buf, sizeof buf,
        "surface: %s, normal (%.3f, %.3f, %.3f) m/rad, offset %.3f m, stiffness %.0f N/m, damping %.1f N*s/m\n\n",
        c.surface.enabled ? "enabled" : "disabled", c.surface.normal(0), c.surface.normal(1), c.surface.normal(2),
        c.surface.offset, c.surface.stiffness, c.surface.damping);
    std::cout << buf;
  }
  std::cout << "sensors: load cells noise " << c.sensors.tension.noise_stddev(0) << " N, resolution "
            << c.sensors.tension.resolution(0) << " N, full scale " << c.sensors.tension_full_scale << " N; encoders "
            << c.sensors.actuator_position.resolution(0) << " m/count; velocity "
            << (c.sensors.velocity_from_position ? "by position difference" : "true") << "; joint angles noise "
            << c.sensors.joint_angle.noise_stddev(0) << " rad, resolution " << c.sensors.joint_angle.resolution(0)
            << " rad; seed " << c.seed << "\n\n";
  std::cout << "integration (native): the linear equations solved exactly over segments of "
            << line("%.3g", c.fast_segment) << " s wherever nothing switches; elsewhere, and throughout with --plant "
            << "reference, RK4 with a sub-step of " << line("%.3g", plant.substep()) << " s (max_substep "
            << line("%.3g", c.max_substep) << " s, stability bound " << line("%.3g", plant.stable_substep()) << " s), "
            << line("%.0f", substeps_per_ms) << " sub-steps per 1 ms tick\n";
  return 0;
}

}  // namespace

void add_plant_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<PlantArgs>();
  auto* cmd =
      app.add_subcommand("plant", "Print the default simulated plant: actuators with G(0), tendons, finger, sensors");
  cmd->add_flag("--json", args->json, "Print one JSON object instead of text");
  cmd->callback([args, &exit_code] { exit_code = run_plant(*args); });
}

}  // namespace tendon_cli
