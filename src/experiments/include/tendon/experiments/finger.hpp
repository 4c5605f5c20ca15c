#pragma once
// A finger as its file describes it (docs/your-finger.md): the tendon map,
// the tension limits, the stiffness of (22), the actuators, tendons, links,
// sensors and gains, in SI units and of run-time size. The program reads it
// from JSON (finger_file.hpp); the experiments turn it into the plant and
// controller configurations of its N.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include <tendon/pose_map.hpp>
#include <tendon/sim/plant_config.hpp>

#include "tendon/experiments/common.hpp"
#include "tendon/experiments/shapes.hpp"

namespace tendon::experiments {

/// The largest moment arm a finger file may give [m]: 0.1 m is beyond any
/// finger's pulley or guide; a file above it is refused with the hint that
/// its radii may be in millimetres (docs/your-finger.md).
inline constexpr double kMaxMomentArm = 0.1;

/// The highest power of q_j a moment arm's polynomial may have in a finger
/// file (`"R": [[[0.009, -0.002, 0.0006], ...]]`): the experiments run
/// tendon::PoseMap<N, double, kMaxArmOrder>.
inline constexpr int kMaxArmOrder = 3;

/// How the finger's gains are chosen.
struct GainSpec {
  /// The file has a "gains" block (else the experiments take --gain-rule).
  bool given = false;
  /// True: explicit gains (the "joint" and "tendon" blocks of "gains").
  bool explicit_gains = false;
  // Design targets (tendon::design_gains), used unless explicit_gains.
  Eigen::VectorXd joint_poles;  // wanted pole of each joint in (35) [rad/s]
  double internal_pole = 0.0;   // [rad/s]; 0: k_pi = the tendon-space k_p
  double kd = 0.0;              // [V·s/m]; 0: G(0)^-1
  // Explicit gains.
  Eigen::VectorXd joint_kp;  // [V/(N·m^2)], one per joint
  double joint_kp_internal = 0.0, joint_kd = 0.0;
  double tendon_kp = 0.0, tendon_kd = 0.0;
};

/// The sensors, one set of figures for every channel of a kind.
struct SensorSpec {
  bool ideal = false;                   // no noise, bias or quantisation; true velocity
  double tension_noise = 0.0;           // load-cell noise, standard deviation [N]
  double tension_resolution = 0.0;      // [N]; 0: none
  double tension_full_scale = 0.0;      // [N]
  double encoder_counts_per_rev = 0.0;  // motor encoder counts per motor revolution; 0: exact
  double joint_noise = 0.0;             // [rad]
  double joint_resolution = 0.0;        // [rad]; 0: none
};

/// How far the built finger may be from its file (`tolerances`): what the
/// stiffness integrator is sized for (integrator_torque()) and what a
/// campaign draws its model errors from, each uniformly within +-these.
struct ToleranceSpec {
  double moment_arm = 0.0;        // relative error of each moment arm
  double tendon_stiffness = 0.0;  // relative error of each tendon's stiffness
  double dc_gain = 0.0;           // relative error of each actuator's G(0) (its motor constants)
  double load_cell_gain = 0.0;    // relative error of each load cell's gain
  double load_cell_offset = 0.0;  // each load cell's offset [N]
  // mu theta of each tendon's sheath, at most: reeling in, the load cell
  // (on the actuator's side) reads up to e^(mu theta) times the tension
  // that reaches the finger (tendon::sim::PlantConfig::sheath_friction)
  double sheath_friction = 0.0;
};

/// The torque ramp of section 8.3 on this finger (`torque_ramp`); what is
/// left out is derived from the finger, not taken from R2 (RampSettings).
struct RampSpec {
  std::string joint;    // the joint ramped, by name; empty: "proximal" if there is one, else the first
  double peak = -1.0;   // [N·m]; negative: 4/3 of where the TDA begins to scale
  double f_min = -1.0;  // [N]; negative: the finger's
  double f_max = -1.0;  // [N]; negative: the finger's
};

/// The fault scenarios on this finger (`faults`, docs/faults.md); what is
/// left out is derived from the finger, not taken from R2.
struct FaultSpec {
  std::string joint;             // the joint of the angle dropout and the impacts; empty: the largest step
  int tendon = -1;               // the tendon of the single-sensor, stiffness and actuator faults; -1: the
                                 // one that pulls that joint hardest against its step
  double impact = -1.0;          // heavy impact torque [N·m]; negative: 40% of the joint's strength
  double light_impact = -1.0;    // light impact torque [N·m]; negative: 4% of the joint's strength
  double surface_offset = -1.0;  // hard_surface's table [m]; negative: half of normal . step target
};

struct FingerSpec {
  std::string name;    // "name", or the file's name
  std::string source;  // the file path, or "built-in"
  std::vector<std::string> joints;
  Eigen::MatrixXd R;  // N x (N+1) [m]; the arms at q = 0 when they change
  // Moment arms that change with the pose: R_terms[c - 1](j, i) multiplies
  // q_j^c in R_ji [m/rad^c], c = 1..; empty: R is constant.
  std::vector<Eigen::MatrixXd> R_terms;
  double f_min = 0.0, f_max = 0.0;                   // [N]
  Eigen::VectorXd stiffness;                         // diagonal of K of (22) [N·m/rad]
  Eigen::VectorXd step_deg;                          // the step experiment's target [deg]
  RampSpec torque_ramp;                              // the torque ramp's joint, peak and limits
  FaultSpec faults;                                  // the fault scenarios' joint, tendon and magnitudes
  std::vector<tendon::sim::MotorParams> actuators;   // one per tendon
  Eigen::VectorXd tendon_stiffness, tendon_damping;  // [N/m], [N·s/m], one per tendon
  Eigen::VectorXd inertia, damping;                  // [kg·m^2], [N·m·s/rad], one per joint
  Eigen::VectorXd q_min_deg, q_max_deg;              // joint limits [deg]
  // The serial chain (--plant mujoco-serial): link j, turned by joint j about
  // its axis, a cylinder of this mass and length hinged at the end of link j - 1.
  Eigen::VectorXd link_mass, link_length;                                       // [kg], [m], one per joint
  std::vector<char> link_axis;                                                  // 'x', 'y' or 'z', one per joint
  Eigen::VectorXd surface_normal;                                               // section 8.3's surface [m/rad]
  double surface_offset = 0.0, surface_stiffness = 0.0, surface_damping = 0.0;  // [m], [N/m], [N·s/m]
  SensorSpec sensors;
  ToleranceSpec tolerances;
  GainSpec gains;
  /// Key paths that the file left out and that took the R2 defaults.
  std::vector<std::string> defaulted;
  /// Plausibility warnings (a finger that is valid but unlikely, such as
  /// radii in millimetres), one sentence each.
  std::vector<std::string> warnings;

  int n() const { return static_cast<int>(R.rows()); }
  /// Whether the moment arms change with the pose.
  bool pose_dependent() const { return !R_terms.empty(); }
  /// R at pose q [rad] (R itself when constant).
  Eigen::MatrixXd R_at(const Eigen::VectorXd& q) const;
};

/// The actuator model of the analysis ((23), (25)-(35)), from the first
/// tendon's actuator and tendon: the analysis assumes them alike ((28)), so
/// `identical` says whether they are (G(0) and k_t within 0.1%).
struct ActuatorFacts : tendon::ActuatorModel<double> {  // G(0), the poles, k_t
  double u_max = 0;                                     // rated voltage [V]
  double stall_voltage = 0;                             // the voltage that holds 1 N at stall, R rho / K_t [V/N]
  bool identical = true;
};
ActuatorFacts actuator_facts(const FingerSpec& f);

/// What the tension loop cannot see: three standard deviations of the
/// finger's load-cell noise (0 with ideal sensors) [N]. A run's true
/// tensions count as within [f_min, f_max] when within this of them.
inline double unseen_tension(const FingerSpec& f, bool ideal_sensors) {
  return ideal_sensors || f.sensors.ideal ? 0.0 : 3.0 * f.sensors.tension_noise;
}

/// Whether true tensions from `lowest` to `highest` [N] stayed within
/// [f_min, f_max], widened by `tolerance` (unseen_tension()).
inline bool tensions_within(double lowest, double highest, double f_min, double f_max, double tolerance) {
  return lowest >= f_min - tolerance && highest <= f_max + tolerance;
}

/// The tension floor the experiments and `tune --emit-cpp` configure
/// (tendon::FloorSettings): G(0) and the stall voltage of the first
/// actuator, and an offset of three standard deviations of the load-cell
/// noise, at most 90% of the headroom that (15) leaves above f_min.
struct FloorFacts {
  double motor_dc_gain = 0;  // [m/(s·V)]
  double stall_voltage = 0;  // [V/N]
  double offset = 0;         // [N]
  double w_ratio = 0;        // max w / min w
  // The most the offset lowers the torque the TDA can give on any joint,
  // as a fraction: offset w_ratio / (f_max - w_ratio f_min).
  double torque_cost = 0;
};
FloorFacts floor_facts(const FingerSpec& f, double f_min, double f_max);

/// The torque error the stiffness integrator is sized to cancel
/// (tendon::GainTargets::integrator_torque) [N·m]: at the tensions f_rest
/// the finger holds at rest within [f_min, f_max] (the least along W at or
/// above the tension floor's f_min + offset), each joint's worst
/// sum_i |R_ji| ((moment_arm + load_cell_gain) f_rest_i + load_cell_offset)
/// of the file's tolerances, with a margin of 1.5 for the dynamics the sum
/// leaves out; the largest over the joints. 0 when the tolerances are all 0.
double integrator_torque(const FingerSpec& f, double f_min, double f_max);

/// What the tension floor's offset adds for the file's load-cell and
/// sheath tolerances [N]. A cell reads high by its offset plus its gain
/// error times the reading at most, and reeling in, the sheath passes the
/// finger e^(-mu theta) of what the actuator pulls: planning at
/// T + m, T = f_min + offset, keeps the finger's tension at T when
/// (T + m)(1 - load_cell_gain) - load_cell_offset = T e^(sheath_friction):
/// m = (T e^(sheath_friction) + load_cell_offset) / (1 - load_cell_gain) - T,
/// capped so that the floor's offset stays within 90% of the headroom (15)
/// leaves above f_min.
double tolerance_margin(const FingerSpec& f, double f_min, double f_max);

/// The input of the gain design for the finger at `rate_hz`: its map, K and
/// first actuator, and its gains block's targets (every joint at 4 rad/s
/// when it has none, or explicit gains).
DesignInput design_input(const FingerSpec& f, double rate_hz);

/// The map part of a finger, for the commands that take a map.
MapSource map_source(const FingerSpec& f);

/// Throws Error (naming `what`, the command) if the finger's moment arms
/// change with the pose: for the experiments that run constant arms.
void require_constant_arms(const FingerSpec& f, const std::string& what);

/// The finger's moment arms as tendon::PoseMap's coefficients (f.n() == N).
template <int N>
typename tendon::PoseMap<N, double, kMaxArmOrder>::Coefficients arm_coefficients(const FingerSpec& f) {
  typename tendon::PoseMap<N, double, kMaxArmOrder>::Coefficients c;
  for (auto& m : c) m.setZero();
  c[0] = f.R;
  for (std::size_t k = 0; k < f.R_terms.size(); ++k) c[k + 1] = f.R_terms[k];
  return c;
}

/// The finger's moment arms over its joint range (finger.q_min_deg ..
/// q_max_deg); nothing, and `check` says where, if create() refuses them.
template <int N>
std::optional<tendon::PoseMap<N, double, kMaxArmOrder>> pose_map(
    const FingerSpec& f, typename tendon::PoseMap<N, double, kMaxArmOrder>::Check* check = nullptr) {
  constexpr double kDeg = tendon::sim::kPi / 180.0;
  const Eigen::Matrix<double, N, 1> lo = f.q_min_deg * kDeg, hi = f.q_max_deg * kDeg;
  return tendon::PoseMap<N, double, kMaxArmOrder>::create(arm_coefficients<N>(f), lo, hi, check);
}

/// The simulated plant of the finger (sensors as the finger says, or
/// ideal), for its N (f.n() == N).
template <int N>
tendon::sim::PlantConfig<N> plant_config(const FingerSpec& f, bool ideal_sensors) {
  tendon::sim::PlantConfig<N> c;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N + 1; ++i) c.R(j, i) = f.R(j, i);
  for (std::size_t k = 0; k < f.R_terms.size(); ++k) c.arm_terms[k] = f.R_terms[k];
  for (int i = 0; i < N + 1; ++i) {
    c.motors[static_cast<std::size_t>(i)] = f.actuators[static_cast<std::size_t>(i)];
    c.tendon_stiffness(i) = f.tendon_stiffness(i);
    c.tendon_damping(i) = f.tendon_damping(i);
  }
  constexpr double kDeg = tendon::sim::kPi / 180.0;
  for (int j = 0; j < N; ++j) {
    c.joint_inertia(j) = f.inertia(j);
    c.joint_damping(j) = f.damping(j);
    c.q_min(j) = f.q_min_deg(j) * kDeg;
    c.q_max(j) = f.q_max_deg(j) * kDeg;
    c.surface.normal(j) = f.surface_normal(j);
  }
  c.surface.enabled = false;
  c.surface.offset = f.surface_offset;
  c.surface.stiffness = f.surface_stiffness;
  c.surface.damping = f.surface_damping;
  if (ideal_sensors || f.sensors.ideal) {
    c.sensors = tendon::sim::ideal_sensors<N>();
    return c;
  }
  const SensorSpec& s = f.sensors;
  c.sensors.tension.noise_stddev.setConstant(s.tension_noise);
  c.sensors.tension.resolution.setConstant(s.tension_resolution);
  c.sensors.tension_full_scale = s.tension_full_scale;
  for (int i = 0; i < N + 1; ++i)
    c.sensors.actuator_position.resolution(i) =
        s.encoder_counts_per_rev > 0.0
            ? 2.0 * tendon::sim::kPi * tendon::sim::transmission_ratio(c.motors[static_cast<std::size_t>(i)]) /
                  s.encoder_counts_per_rev
            : 0.0;
  c.sensors.velocity_from_position = true;
  c.sensors.joint_angle.noise_stddev.setConstant(s.joint_noise);
  c.sensors.joint_angle.resolution.setConstant(s.joint_resolution);
  return c;
}

}  // namespace tendon::experiments
