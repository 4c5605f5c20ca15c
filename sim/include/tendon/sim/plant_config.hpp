#pragma once
/// \file
/// Configuration of the simulated finger plant (host only) and its R2-like
/// default. Every default value is explained in docs/plant.md.

#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>

#include <Eigen/Core>

#include "tendon/presets.hpp"
#include "tendon/sim/actuator.hpp"

namespace tendon::sim {

/// How the plant integrates its equations (docs/plant.md#integration-the-fast-plant-and-the-reference).
enum class PlantIntegrator {
  /// The default: wherever the equations are linear over a segment (every
  /// tendon taut, no current limit, no contact, no brake), their exact
  /// solution over it, precomputed as a matrix exponential; elsewhere the
  /// reference's Runge-Kutta sub-steps. The same physics, faster.
  fast,
  /// Classical fourth-order Runge-Kutta sub-steps of at most max_substep
  /// everywhere: the plant as it was first written, kept to check the fast
  /// one against.
  reference
};

/// Name of an integrator, as the enumerator is spelled ("fast", "reference").
inline const char* to_string(PlantIntegrator i) noexcept {
  switch (i) {
    case PlantIntegrator::fast: return "fast";
    case PlantIntegrator::reference: return "reference";
  }
  return "unknown";
}

/// Imperfections of one group of sensors (one entry per channel). A
/// reading is quantize(gain * true + bias + noise), with noise Gaussian of
/// the given standard deviation and quantize rounding to the nearest
/// multiple of resolution (0: no rounding).
template <int Size>
struct SensorChannelConfig {
  using Vector = Eigen::Matrix<double, Size, 1>;
  Vector noise_stddev = Vector::Zero();  ///< [unit of the channel]
  Vector bias = Vector::Zero();          ///< [unit of the channel]
  Vector resolution = Vector::Zero();    ///< quantisation step [unit]; 0 for none
  Vector gain = Vector::Ones();          ///< scale error of the sensor (1: none)
};

/// The plant's sensors: tendon load cells, actuator encoders and joint
/// angle sensors.
template <int N>
struct SensorConfig {
  SensorChannelConfig<N + 1> tension;            ///< load cells [N]
  SensorChannelConfig<N + 1> actuator_position;  ///< encoders, tendon side [m]
  SensorChannelConfig<N + 1> actuator_velocity;  ///< [m/s]
  SensorChannelConfig<N> joint_angle;            ///< [rad]
  /// Load-cell full scale [N]: readings are clamped to +-this.
  double tension_full_scale = std::numeric_limits<double>::infinity();
  /// True: the velocity reading is the difference of the last two position
  /// readings over the step (what a 1 kHz controller gets from an encoder),
  /// plus the velocity channel's noise and bias; a faulty position sensor
  /// therefore spoils its velocity too. False: the true velocity at the end
  /// of the step plus noise and bias. After a reset or a set_* call (no
  /// step to difference over) the true velocity is used.
  bool velocity_from_position = true;
};

/// Perfect sensors: no noise, no bias, no quantisation, true velocity.
template <int N>
SensorConfig<N> ideal_sensors() {
  SensorConfig<N> s;
  s.velocity_from_position = false;
  return s;
}

/// An optional hard surface that blocks the finger (the torque experiment
/// of section 8.3). It is a half-space in joint space: the finger touches
/// it where normal . q = offset and presses into it for normal . q > offset.
/// With normal the contact Jacobian's row along the surface normal [m/rad],
/// the penetration p = normal . q - offset is a distance [m] and the surface
/// pushes back with lambda = max(0, k p + c dp/dt) [N] while p > 0, that is
/// a joint torque -normal * lambda. Frictionless.
template <int N>
struct SurfaceConfig {
  using JointVector = Eigen::Matrix<double, N, 1>;
  bool enabled = false;
  JointVector normal = JointVector::Zero();  ///< [m/rad]
  double offset = 0.0;                       ///< [m]
  double stiffness = 2.0e4;                  ///< [N/m]
  double damping = 20.0;                     ///< [N*s/m]
};

template <int N>
struct PlantConfig;

/// Where the plant's motion comes from when another physics engine
/// integrates it in place of the plant's own integrator (the MuJoCo plants
/// of tendon::mujoco). The plant keeps what it adds to the physics: the
/// saturation of the voltages, the sensors, their faults, the derived state
/// (tensions, torques) by the laws of plant.hpp, the counters. The engine
/// gets the saturated voltages, the external torque and the brakes, and
/// returns the motion after dt.
template <int N>
class PlantEngine {
 public:
  using JointVector = Eigen::Matrix<double, N, 1>;
  using TendonVector = Eigen::Matrix<double, N + 1, 1>;
  using HoldMask = std::array<bool, static_cast<std::size_t>(N) + 1>;
  /// The plant's primary state.
  struct Motion {
    TendonVector x = TendonVector::Zero();        ///< actuator position [m]
    TendonVector xdot = TendonVector::Zero();     ///< [m/s]
    TendonVector current = TendonVector::Zero();  ///< motor current [A]
    JointVector q = JointVector::Zero();          ///< [rad]
    JointVector qdot = JointVector::Zero();       ///< [rad/s]
  };
  PlantEngine() = default;
  PlantEngine(const PlantEngine&) = default;
  PlantEngine& operator=(const PlantEngine&) = default;
  virtual ~PlantEngine() = default;
  /// Back to the engine's initial state (before set(), in Plant::reset).
  virtual void reset() noexcept {}
  /// Puts the engine at `m` (after a reset or a set_* call of the plant);
  /// what the motion does not hold is left as it is.
  virtual void set(const Motion& m) noexcept = 0;
  /// Advances dt [s] with the voltages u [V] (saturated), the external
  /// torque tau_e [N*m] and the brakes `held`; writes the motion after it.
  virtual void step(const TendonVector& u, const JointVector& tau_e, const HoldMask& held, double dt,
                    Motion& out) noexcept = 0;
  /// A copy at the same state (for a copy of the plant).
  virtual std::unique_ptr<PlantEngine> clone() const = 0;
  /// The tendons' geometry at the motion last written or set, where the
  /// engine computes it itself (MuJoCo's spatial tendons): each tendon's
  /// stretch [m] and its rate [m/s], and the moment arms R(q) [m]; false
  /// (the default): the plant's own from PlantConfig::R and arm_terms.
  virtual bool geometry(TendonVector& stretch, TendonVector& rate,
                        Eigen::Matrix<double, N, N + 1>& arms) const noexcept {
    (void)stretch;
    (void)rate;
    (void)arms;
    return false;
  }
};

/// Builds the engine of a plant from its configuration (may throw).
template <int N>
using PlantEngineFactory = std::function<std::unique_ptr<PlantEngine<N>>(const PlantConfig<N>&)>;

/// Everything that defines a plant. Units: SI.
template <int N>
struct PlantConfig {
  static_assert(N >= 1, "a finger has at least one joint");
  static constexpr int kJoints = N;
  static constexpr int kTendons = N + 1;
  using JointVector = Eigen::Matrix<double, N, 1>;
  using TendonVector = Eigen::Matrix<double, N + 1, 1>;
  using RMatrix = Eigen::Matrix<double, N, N + 1>;

  /// Tendon map R of (1) [m]: joint torques tau = R f, tendon excursion R^T q.
  /// With arm_terms, the moment arms at q = 0.
  RMatrix R = RMatrix::Zero();
  /// Moment arms that change with the pose (tendon::PoseMap's model):
  /// arm_terms[c - 1](j, i) multiplies q_j^c in R_ji(q_j) [m/rad^c], c = 1..3;
  /// all zero (the default): R is constant. The tendons then stretch by
  /// x_i - sum_j integral_0^{q_j} R_ji and pull with R(q) f; the joint
  /// limits must be finite, and the plant runs its Runge-Kutta integrator
  /// (the fast one assumes constant arms).
  std::array<RMatrix, 3> arm_terms = {RMatrix::Zero(), RMatrix::Zero(), RMatrix::Zero()};
  /// One actuator per tendon; they may differ.
  std::array<MotorParams, static_cast<std::size_t>(N) + 1> motors{};
  /// Tendon stiffness k_i of (9) [N/m]; 7e4 N/m is the 700 N/cm of section 4.
  TendonVector tendon_stiffness = TendonVector::Constant(7.0e4);
  /// Tendon damping c_i [N*s/m], acting only while the tendon is taut and
  /// never making the tension compressive.
  TendonVector tendon_damping = TendonVector::Constant(50.0);
  /// Joint inertias (diagonal, configuration independent) [kg*m^2].
  JointVector joint_inertia = JointVector::Constant(1.0e-4);
  /// Viscous joint damping [N*m*s/rad].
  JointVector joint_damping = JointVector::Constant(2.0e-3);
  /// Joint limits [rad]; +-infinity for none. They must contain q = 0.
  JointVector q_min = JointVector::Constant(-std::numeric_limits<double>::infinity());
  JointVector q_max = JointVector::Constant(std::numeric_limits<double>::infinity());
  /// Joint limits are stiff unilateral springs with dampers [N*m/rad],
  /// [N*m*s/rad], pushing only while the limit is passed.
  JointVector limit_stiffness = JointVector::Constant(300.0);
  JointVector limit_damping = JointVector::Constant(0.05);
  /// Sheath friction per tendon, mu theta (the friction coefficient times
  /// the angle the sheath wraps; 0: none). A capstan between the actuator
  /// (and its load cell) and the elastic tendon of (11): the tendon slides
  /// through the sheath at the actuator's speed xdot, and the tension on the
  /// actuator's side is the tendon's f' times exp(mu theta sigma), sigma =
  /// xdot / stick_velocity clamped to [-1, 1]. Reeling in, the load cell
  /// reads and the motor pulls up to e^(mu theta) times what reaches the
  /// finger; paying out, down to e^(-mu theta) times.
  TendonVector sheath_friction = TendonVector::Zero();
  /// Half-width of the stick band [m/s]: within it the friction factor
  /// moves smoothly between its two sliding values. 20 um/s: the tendons
  /// of the torque ramp of section 8.3 slide at about 0.1 mm/s.
  double stick_velocity = 2.0e-5;
  /// An optional hard surface (disabled by default).
  SurfaceConfig<N> surface{};
  /// External joint torque tau_e of (12) applied from the start [N*m]
  /// (Plant::set_external_torque changes it).
  JointVector external_torque = JointVector::Zero();
  /// Sensors (ideal by default; the R2 preset adds noise and quantisation).
  SensorConfig<N> sensors = ideal_sensors<N>();
  /// Seed of the sensor noise.
  std::uint64_t seed = 20130101u;
  /// Largest internal integration sub-step [s]. The plant uses the smaller
  /// of this and its stability bound (see Plant::substep()); 25 us is a
  /// third of the default actuators' 75 us electrical time constant.
  double max_substep = 25.0e-6;
  /// Integration scheme (PlantIntegrator).
  PlantIntegrator integrator = PlantIntegrator::fast;
  /// Longest segment the fast integrator solves exactly [s], halved until it
  /// is at most 0.3 over the bound on the finger's mechanical modes; the
  /// linearity of the equations is checked at both ends of each segment,
  /// with margins (Plant::kLinearTensionMargin, kLinearCurrentMargin). For
  /// R2 a 1 ms tick is two segments.
  double fast_segment = 500.0e-6;
  /// Another physics engine in place of `integrator` (PlantEngine); empty:
  /// the plant's own.
  PlantEngineFactory<N> engine;
};

/// Why a configuration is unusable, in words; empty when it is fine.
template <int N>
std::string validate(const PlantConfig<N>& c) {
  std::ostringstream why;
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonnegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!c.R.allFinite()) why << "R has a non-finite entry; ";
  bool arms_change = false;
  for (const auto& t : c.arm_terms) {
    if (!t.allFinite()) why << "arm_terms has a non-finite entry; ";
    arms_change = arms_change || !t.isZero(0.0);
  }
  if (arms_change && !(c.q_min.allFinite() && c.q_max.allFinite()))
    why << "moment arms that change with the pose need finite joint limits q_min, q_max; ";
  for (int i = 0; i < N + 1; ++i) {
    const MotorParams& m = c.motors[static_cast<std::size_t>(i)];
    const char* bad = nullptr;
    if (!positive(m.resistance))
      bad = "resistance";
    else if (!positive(m.inductance))
      bad = "inductance";
    else if (!positive(m.torque_constant))
      bad = "torque_constant";
    else if (!nonnegative(m.back_emf_constant))
      bad = "back_emf_constant";
    else if (!nonnegative(m.rotor_inertia) || !positive(shaft_inertia(m)))
      bad = "rotor_inertia + gear_inertia";
    else if (!nonnegative(m.gear_inertia))
      bad = "gear_inertia";
    else if (!nonnegative(m.viscous_friction))
      bad = "viscous_friction";
    else if (!positive(m.gear_ratio))
      bad = "gear_ratio";
    else if (!positive(m.screw_lead))
      bad = "screw_lead";
    else if (!nonnegative(m.rated_voltage))
      bad = "rated_voltage";
    else if (!(m.current_limit > 0.0))
      bad = "current_limit";
    if (bad) why << "motor " << i << ": " << bad << " must be positive and finite; ";
    if (!nonnegative(c.tendon_stiffness(i))) why << "tendon " << i << ": stiffness must be >= 0; ";
    if (!nonnegative(c.tendon_damping(i))) why << "tendon " << i << ": damping must be >= 0; ";
    if (!nonnegative(c.sheath_friction(i))) why << "tendon " << i << ": sheath_friction must be >= 0; ";
  }
  for (int j = 0; j < N; ++j) {
    if (!positive(c.joint_inertia(j))) why << "joint " << j << ": inertia must be > 0; ";
    if (!nonnegative(c.joint_damping(j))) why << "joint " << j << ": damping must be >= 0; ";
    if (std::isnan(c.q_min(j)) || std::isnan(c.q_max(j)) || !(c.q_min(j) <= 0.0) || !(c.q_max(j) >= 0.0))
      why << "joint " << j << ": limits must contain q = 0; ";
    if (!nonnegative(c.limit_stiffness(j)) || !nonnegative(c.limit_damping(j)))
      why << "joint " << j << ": limit stiffness and damping must be >= 0; ";
  }
  if (c.surface.enabled && (!c.surface.normal.allFinite() || !std::isfinite(c.surface.offset) ||
                            !nonnegative(c.surface.stiffness) || !nonnegative(c.surface.damping)))
    why << "surface: normal and offset must be finite, stiffness and damping >= 0; ";
  if (!c.external_torque.allFinite()) why << "external torque must be finite; ";
  if (!positive(c.max_substep)) why << "max_substep must be > 0; ";
  if (!positive(c.fast_segment)) why << "fast_segment must be > 0; ";
  if (!positive(c.stick_velocity)) why << "stick_velocity must be > 0; ";
  if (!(c.sensors.tension_full_scale > 0.0)) why << "tension_full_scale must be > 0; ";
  if (!c.sensors.tension.gain.allFinite() || !c.sensors.actuator_position.gain.allFinite() ||
      !c.sensors.actuator_velocity.gain.allFinite() || !c.sensors.joint_angle.gain.allFinite())
    why << "sensor gains must be finite; ";
  std::string s = why.str();
  if (s.size() >= 2) s.resize(s.size() - 2);
  return s;
}

/// The R2 index finger and its four actuators, as far as the paper gives
/// them, with the rest chosen to be realistic (docs/plant.md has each
/// value's source):
/// - R of (18); tendon stiffness 700 N/cm (section 4);
/// - actuators sized so that the static tension is capped at 220 N by the
///   amplifier current limit (section 5.2), which with R gives the 2.9 N*m
///   joint torque of section 5.2 (2 * 220 N * 0.67 cm = 2.95 N*m);
/// - a finger under 60 g and 10 cm (section 3): links of 45, 28 and 22 mm and
///   25, 15 and 10 g as thin rods, straight finger;
/// - joint ranges wide enough for the (0, 45, 90) deg steps of section 8;
/// - load cells with 0.2 N noise and 12-bit resolution over 250 N, 2048
///   count/rev motor encoders, joint sensors with 0.003 rad noise.
inline PlantConfig<3> r2_index_plant_config() {
  PlantConfig<3> c;
  c.R = presets::r2_index_radii<double>();
  for (auto& m : c.motors) m = r2_index_actuator();
  c.tendon_stiffness.setConstant(7.0e4);
  c.tendon_damping.setConstant(50.0);
  // Yaw and proximal: the whole straight finger about the knuckle,
  // 0.025*0.045^2/3 + (0.015*0.028^2/12 + 0.015*0.059^2)
  //   + (0.010*0.022^2/12 + 0.010*0.084^2) = 1.41e-4 kg*m^2.
  // Medial with the linked distal joint (distal link turning twice as fast):
  // 0.015*0.028^2/3 + 0.010*0.050^2 + 4 * 0.010*0.022^2/12 = 3.0e-5 kg*m^2.
  c.joint_inertia << 1.41e-4, 1.41e-4, 3.0e-5;
  c.joint_damping << 5.0e-3, 5.0e-3, 1.0e-3;
  c.q_min << -0.35, -0.26, -0.09;  // yaw +-20 deg; 15 and 5 deg of hyperextension
  c.q_max << 0.35, 1.75, 1.75;     // 100 deg of flexion
  c.limit_stiffness.setConstant(300.0);
  c.limit_damping.setConstant(0.05);
  // A table under the straight finger's tip: the tip moves down 95 mm per
  // radian of the proximal joint and 50 mm per radian of the medial one
  // (medial + linked distal). Disabled; set offset and enable to use it.
  c.surface.enabled = false;
  c.surface.normal << 0.0, 0.095, 0.050;
  c.surface.offset = 0.0;
  c.surface.stiffness = 2.0e4;
  c.surface.damping = 20.0;
  c.external_torque.setZero();

  c.sensors.tension.noise_stddev.setConstant(0.2);
  c.sensors.tension.resolution.setConstant(250.0 / 4096.0);
  c.sensors.tension_full_scale = 250.0;
  for (int i = 0; i < 4; ++i)
    c.sensors.actuator_position.resolution(i) =
        2.0 * kPi * transmission_ratio(c.motors[static_cast<std::size_t>(i)]) / 2048.0;
  c.sensors.velocity_from_position = true;
  c.sensors.joint_angle.noise_stddev.setConstant(0.003);
  c.sensors.joint_angle.resolution.setConstant(2.0 * kPi / 4096.0);
  c.seed = 20130101u;
  c.max_substep = 25.0e-6;
  return c;
}

}  // namespace tendon::sim
