#pragma once
/// \file
/// One tendon actuator of the simulated plant (host only): a brushless DC
/// motor driving a planetary gearhead and a ball screw that pulls the tendon
/// (section 3 of the paper), and what follows from its parameters.
///
/// Model (SI units; i current, omega motor speed, x tendon-side position,
/// f tendon tension, rho = lead / (2 pi gear_ratio) the transmission ratio):
///
///     L di/dt       = v - R i - Ke omega
///     J domega/dt   = Kt i - b omega - rho f        J = rotor + gear inertia
///     dx/dt         = rho omega
///
/// so that, unloaded (f = 0), the tendon velocity answers the voltage through
/// the second-order transfer function of (23),
///
///     s X(s) / V(s) = G(s) = rho Kt / ((L s + R)(J s + b) + Kt Ke).
///
/// The transmission is taken as lossless apart from the viscous term b (an
/// efficiency below one would make back-driving differ from driving; the
/// paper's analysis has neither).

#include <array>
#include <cmath>
#include <complex>
#include <limits>

#include "tendon/controller_types.hpp"
#include "tendon/gain_design.hpp"

namespace tendon::sim {

/// pi, for the screw lead [m/rev] to [m/rad] conversion.
inline constexpr double kPi = 3.14159265358979323846;

/// Parameters of one actuator. The defaults are the R2-like actuator of
/// `r2_index_plant_config()`; see docs/plant.md for the reasoning behind
/// each value.
struct MotorParams {
  /// Terminal (armature) resistance R [ohm]. A 16 mm-class brushless motor
  /// with a 24 V winding.
  double resistance = 2.0;
  /// Terminal inductance L [H]; L / R = 75 us, so the electrical pole is
  /// far faster than any control loop.
  double inductance = 0.15e-3;
  /// Torque constant Kt [N*m/A] (speed constant ~830 rpm/V).
  double torque_constant = 0.0115;
  /// Back-EMF constant Ke [V*s/rad]; equal to Kt in SI for an ideal machine.
  double back_emf_constant = 0.0115;
  /// Rotor inertia [kg*m^2] (1.5 g*cm^2).
  double rotor_inertia = 1.5e-7;
  /// Gearhead, screw and nut inertia referred to the motor shaft [kg*m^2].
  double gear_inertia = 0.5e-7;
  /// Viscous friction b at the motor shaft [N*m*s/rad]: bearings, gearhead
  /// and screw together (0.8 mN*m, about 70 mA, at no-load speed).
  double viscous_friction = 4.0e-7;
  /// Gearhead reduction (motor turns per screw turn); one planetary stage.
  double gear_ratio = 4.4;
  /// Ball-screw lead [m/rev] (a 6 x 1 mm miniature screw).
  double screw_lead = 1.0e-3;
  /// Supply voltage: commands saturate at +-rated_voltage [V].
  double rated_voltage = 24.0;
  /// Amplifier current limit [A]; infinity for none. The default caps the
  /// static tension at 220 N, the actuator rating of section 5.2:
  /// 220 N * rho / Kt.
  double current_limit = 220.0 * (1.0e-3 / (2.0 * kPi * 4.4)) / 0.0115;
};

/// The R2-like actuator (the defaults of MotorParams).
inline MotorParams r2_index_actuator() noexcept { return MotorParams{}; }

/// Transmission ratio rho = lead / (2 pi gear_ratio) [m/rad]: tendon travel
/// per radian of the motor shaft.
inline double transmission_ratio(const MotorParams& m) noexcept { return m.screw_lead / (2.0 * kPi * m.gear_ratio); }

/// Total inertia at the motor shaft, rotor plus gear [kg*m^2].
inline double shaft_inertia(const MotorParams& m) noexcept { return m.rotor_inertia + m.gear_inertia; }

/// Shaft inertia seen at the tendon, J / rho^2 [kg].
inline double reflected_mass(const MotorParams& m) noexcept {
  const double rho = transmission_ratio(m);
  return shaft_inertia(m) / (rho * rho);
}

/// G(0) of (23): unloaded steady tendon velocity per volt [m/(s*V)],
/// rho Kt / (R b + Kt Ke).
inline double dc_gain(const MotorParams& m) noexcept {
  return transmission_ratio(m) * m.torque_constant /
         (m.resistance * m.viscous_friction + m.torque_constant * m.back_emf_constant);
}

/// Unloaded steady tendon velocity at rated voltage [m/s].
inline double no_load_velocity(const MotorParams& m) noexcept { return dc_gain(m) * m.rated_voltage; }

/// Static tension per volt against a blocked tendon, Kt / (R rho) [N/V]:
/// how strongly tension loads the motor, which (23) neglects (in steady
/// state dx/dt = G(0) (v - f / stall_tension_per_volt)).
inline double stall_tension_per_volt(const MotorParams& m) noexcept {
  return m.torque_constant / (m.resistance * transmission_ratio(m));
}

/// Static tension against a blocked tendon at rated voltage, ignoring the
/// current limit [N].
inline double stall_tension(const MotorParams& m) noexcept { return stall_tension_per_volt(m) * m.rated_voltage; }

/// Largest static tension the actuator can hold [N]: the stall tension or
/// the current limit, whichever is lower.
inline double max_tension(const MotorParams& m) noexcept {
  const double by_current = m.torque_constant * m.current_limit / transmission_ratio(m);
  const double by_voltage = stall_tension(m);
  return by_current < by_voltage ? by_current : by_voltage;
}

/// Electrical time constant L / R [s].
inline double electrical_time_constant(const MotorParams& m) noexcept { return m.inductance / m.resistance; }

/// Mechanical time constant J R / (R b + Kt Ke) [s] (L neglected).
inline double mechanical_time_constant(const MotorParams& m) noexcept {
  return shaft_inertia(m) * m.resistance /
         (m.resistance * m.viscous_friction + m.torque_constant * m.back_emf_constant);
}

/// Denominator of G(s), a2 s^2 + a1 s + a0, and its numerator (a constant).
struct ActuatorTransfer {
  double numerator;  ///< rho Kt [m*N*m/A]
  double a2;         ///< L J
  double a1;         ///< R J + L b
  double a0;         ///< R b + Kt Ke
};

/// G(s) of (23) for these parameters (unloaded).
inline ActuatorTransfer actuator_transfer(const MotorParams& m) noexcept {
  const double j = shaft_inertia(m);
  return {transmission_ratio(m) * m.torque_constant, m.inductance * j,
          m.resistance * j + m.inductance * m.viscous_friction,
          m.resistance * m.viscous_friction + m.torque_constant * m.back_emf_constant};
}

/// The two poles of G(s) [rad/s] (real and negative for the defaults:
/// about -341 and -12994 rad/s), slowest first.
inline std::array<std::complex<double>, 2> actuator_poles(const MotorParams& m) noexcept {
  const ActuatorTransfer g = actuator_transfer(m);
  const std::complex<double> disc = std::sqrt(std::complex<double>(g.a1 * g.a1 - 4.0 * g.a2 * g.a0, 0.0));
  const std::complex<double> p1 = (-g.a1 + disc) / (2.0 * g.a2);
  const std::complex<double> p2 = (-g.a1 - disc) / (2.0 * g.a2);
  return {p1, p2};
}

/// The gain design's model of this actuator on a tendon of stiffness
/// `tendon_stiffness` [N/m] (tendon::ActuatorModel): G(0), and the poles
/// as positive rates (the magnitude of each, should the pair be complex).
inline ActuatorModel<double> actuator_model(const MotorParams& m, double tendon_stiffness) noexcept {
  const auto poles = actuator_poles(m);
  ActuatorModel<double> a;
  a.dc_gain = dc_gain(m);
  a.mechanical_pole = std::abs(poles[0]);
  a.electrical_pole = std::abs(poles[1]);
  a.tendon_stiffness = tendon_stiffness;
  return a;
}

/// The controller's tension floor for this motor (tendon::FloorSettings,
/// off by default in the core): G(0), the stall voltage per newton
/// R rho / K_t, and the floor's height `offset` above f_min [N].
inline FloorSettings<double> floor_settings(const MotorParams& m, double offset) noexcept {
  return {dc_gain(m), 1.0 / stall_tension_per_volt(m), offset};
}

}  // namespace tendon::sim
