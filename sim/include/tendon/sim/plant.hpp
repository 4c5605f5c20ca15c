#pragma once
/// \file
/// The simulated n+1 tendon-driven finger with its n+1 actuators (host
/// only). What the controllers run against on a desktop.
///
/// Physics (SI units, per tendon k, per joint j):
///  - actuator k: voltage -> brushless motor (R, L, Kt, Ke, J, b) ->
///    gearhead -> ball screw -> tendon position x_k (see actuator.hpp),
///    with the command saturated at +-rated_voltage and the current held
///    within the amplifier's current limit;
///  - tendon k: stretch s_k = x_k - (R^T q)_k (zero at x = 0, q = 0 as for
///    (10)); tension f_k = max(0, k_k s_k + c_k ds_k/dt) while s_k > 0 and 0
///    when slack: (11) with a little damping, never compressive;
///  - finger: J_q qdd = R f + tau_e - b_q qd + limit and surface contact
///    torques (the joint inertias diagonal and constant); as J_q -> 0 this
///    tends to the quasi-static balance tau + tau_e = 0 of (12).
///
/// Integration, the fast (default) integrator (PlantIntegrator::fast):
/// wherever nothing switches, the equations above are linear,
/// y' = A y + B [u; tau_e] (every tendon taut, so f = k s + c ds/dt; the
/// current inside its limit; no joint limit, surface or brake engaged), and
/// their exact solution over a segment of length h is
/// y(h) = Phi y(0) + Gamma [u; tau_e], with [Phi Gamma; 0 I] the exponential
/// of [A B; 0 0] h. The plant computes it once, at construction, for
/// h = fast_segment and its halvings down to the Runge-Kutta sub-step below,
/// and splits each step(u, dt) into such segments (the longest first; a
/// remainder below the smallest goes to one Runge-Kutta sub-step). A
/// segment is solved exactly when its start and its end are both linear
/// with margins: every tension at least kLinearTensionMargin, every current
/// within kLinearCurrentMargin of the limit (also the current the voltage
/// drives, (u - Ke omega) / R, which the winding reaches within a few
/// L / R), every joint farther from its limits and the surface than its
/// speed covers in the segment. Otherwise, or with any brake on, the
/// segment runs the reference's Runge-Kutta sub-steps from its start. A
/// 1 ms tick of the R2 step costs two 18 x 25 matrix-vector products
/// instead of 40 Runge-Kutta sub-steps. What the margins miss is an
/// excursion shorter than a segment that both ends show no trace of. The
/// segment is fast_segment halved until it is at most 0.3 / omega_f, with
/// omega_f the bound on the finger's mechanical modes (as in
/// eigenvalue_bound(), tendons taut, no contact; 585 rad/s for R2, whose
/// fastest such mode is at 400 rad/s): over half a segment a mode can bend
/// away from the straight line between the ends by at most
/// (omega_f h / 2)^2 / 2 = 1.1% of its amplitude, far below the 0.5 N
/// margin for any oscillation that leaves the tensions positive. The
/// electrical pole (-13,000 rad/s) costs the exact solution nothing.
///
/// Integration, the reference (PlantIntegrator::reference): classical
/// fourth-order Runge-Kutta with a fixed sub-step h,
/// the voltage held constant over each call of step(u, dt) (dt is split
/// into ceil(dt / h) equal sub-steps). h is the smaller of
/// PlantConfig::max_substep and 1 / lambda_bound, where lambda_bound is an
/// upper bound on the magnitude of the fastest eigenvalue of the linearised
/// plant with every tendon taut and every contact engaged; RK4 is stable
/// for h |lambda| up to 2.78 on the negative real axis and 2.83 on the
/// imaginary one, so h |lambda| <= 1 leaves a margin of almost three. With
/// the R2 defaults the fastest mode is the motors' electrical pole
/// (-12994 rad/s) and the bound gives 77 us; the 25 us default max_substep
/// (40 sub-steps per 1 ms tick) keeps h |lambda| at 0.33 for accuracy
/// (the actuators' step response then matches its analytic form to 2e-6).
///
/// One step performs no heap allocation and throws nothing.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/plant_config.hpp"

namespace tendon::sim {

/// What the controllers see, refreshed at the end of every step.
template <int N>
struct SensorReadings {
  Eigen::Matrix<double, N + 1, 1> tension = Eigen::Matrix<double, N + 1, 1>::Zero();            ///< load cells f [N]
  Eigen::Matrix<double, N + 1, 1> actuator_position = Eigen::Matrix<double, N + 1, 1>::Zero();  ///< x [m]
  Eigen::Matrix<double, N + 1, 1> actuator_velocity = Eigen::Matrix<double, N + 1, 1>::Zero();  ///< xdot [m/s]
  Eigen::Matrix<double, N, 1> joint_angle = Eigen::Matrix<double, N, 1>::Zero();                ///< q [rad]
  double time = 0.0;                                                                            ///< [s]
};

/// The true state of the plant and quantities derived from it, for logging.
template <int N>
struct PlantState {
  using JointVector = Eigen::Matrix<double, N, 1>;
  using TendonVector = Eigen::Matrix<double, N + 1, 1>;
  double time = 0.0;                                ///< simulated time [s]
  TendonVector x = TendonVector::Zero();            ///< actuator (tendon-side) position [m]
  TendonVector xdot = TendonVector::Zero();         ///< actuator velocity [m/s]
  TendonVector current = TendonVector::Zero();      ///< motor current [A]
  TendonVector voltage = TendonVector::Zero();      ///< command after saturation [V]
  TendonVector tension = TendonVector::Zero();      ///< true tension f at the actuator (the load cell's) [N]
  TendonVector stretch = TendonVector::Zero();      ///< x - R^T q [m]; negative when slack
  JointVector q = JointVector::Zero();              ///< joint angles [rad]
  JointVector qdot = JointVector::Zero();           ///< joint velocities [rad/s]
  JointVector tendon_torque = JointVector::Zero();  ///< tau = R f' (1), f' the finger-side tensions [N*m]
  TendonVector finger_tension =
      TendonVector::Zero();  ///< f' of (11), what reaches the finger (f without sheath friction) [N]
  JointVector external_torque = JointVector::Zero();                    ///< tau_e [N*m]
  JointVector contact_torque = JointVector::Zero();                     ///< joint limits + surface [N*m]
  double surface_force = 0.0;                                           ///< surface reaction lambda [N]
  std::array<bool, static_cast<std::size_t>(N) + 1> current_limited{};  ///< at the amplifier current limit
  std::uint64_t steps = 0;                                              ///< accepted step calls
  std::uint64_t rejected_steps = 0;                                     ///< step calls with dt not positive and finite
  std::uint64_t nonfinite_inputs = 0;  ///< non-finite voltages (or torques) replaced by 0
  std::uint64_t exact_segments = 0;    ///< fast integrator: segments solved exactly
  std::uint64_t rk4_segments = 0;      ///< segments (or remainders) run as Runge-Kutta sub-steps
};

/// Sensor groups, for fault injection.
enum class SensorChannel { tension, actuator_position, actuator_velocity, joint_angle };

/// What a faulty sensor does.
enum class SensorFaultKind {
  none,          ///< healthy
  stuck,         ///< repeats the reading it had when the fault was set
  not_a_number,  ///< reads NaN
  offset         ///< reads the healthy value plus SensorFault::offset
};

/// One sensor's fault.
struct SensorFault {
  SensorFaultKind kind = SensorFaultKind::none;
  double offset = 0.0;  ///< for SensorFaultKind::offset [unit of the channel]
};

/// Name of a fault kind.
inline const char* to_string(SensorFaultKind k) noexcept {
  switch (k) {
    case SensorFaultKind::none: return "none";
    case SensorFaultKind::stuck: return "stuck";
    case SensorFaultKind::not_a_number: return "not_a_number";
    case SensorFaultKind::offset: return "offset";
  }
  return "unknown";
}

/// The plant: N joints, N + 1 tendons and actuators.
template <int N>
class Plant {
 public:
  static constexpr int kJoints = N;
  static constexpr int kTendons = N + 1;
  using Config = PlantConfig<N>;
  using State = PlantState<N>;
  using Readings = SensorReadings<N>;
  using JointVector = Eigen::Matrix<double, N, 1>;
  using TendonVector = Eigen::Matrix<double, N + 1, 1>;
  using HoldMask = std::array<bool, static_cast<std::size_t>(N) + 1>;

  /// Builds the plant at its initial state (q = 0, x = 0: zero stretch).
  /// Throws std::invalid_argument naming the fault if validate(config)
  /// finds one (construction is setup, not the real-time path).
  explicit Plant(const Config& config) : cfg_(config) {
    const std::string why = validate(config);
    if (!why.empty()) throw std::invalid_argument("tendon::sim::Plant: " + why);
    for (int k = 0; k < kM; ++k) {
      const MotorParams& m = cfg_.motors[static_cast<std::size_t>(k)];
      Motor& a = motor_[k];
      a.rho = transmission_ratio(m);
      a.inertia = shaft_inertia(m);
      a.resistance = m.resistance;
      a.inductance = m.inductance;
      a.kt = m.torque_constant;
      a.ke = m.back_emf_constant;
      a.friction = m.viscous_friction;
      a.vmax = m.rated_voltage;
      a.imax = m.current_limit;
      a.stiffness = cfg_.tendon_stiffness(k);
      a.damping = cfg_.tendon_damping(k);
      a.friction_wrap = cfg_.sheath_friction(k);
      if (a.friction_wrap > 0.0) friction_ = true;
      for (int j = 0; j < N; ++j) r_[k][j] = cfg_.R(j, k);
    }
    for (int j = 0; j < N; ++j) {
      Joint& b = joint_[j];
      b.inertia = cfg_.joint_inertia(j);
      b.damping = cfg_.joint_damping(j);
      b.q_min = cfg_.q_min(j);
      b.q_max = cfg_.q_max(j);
      b.limit_stiffness = cfg_.limit_stiffness(j);
      b.limit_damping = cfg_.limit_damping(j);
      b.normal = cfg_.surface.normal(j);
    }
    const double lambda = eigenvalue_bound();
    stable_substep_ = lambda > 0.0 ? 1.0 / lambda : std::numeric_limits<double>::infinity();
    substep_ = std::min(cfg_.max_substep, stable_substep_);
    // Sheath friction switches with every reversal of a tendon's sliding:
    // the fast integrator's linear model does not hold, Runge-Kutta runs.
    if (cfg_.engine) {
      engine_.p = cfg_.engine(cfg_);
      if (!engine_) throw std::invalid_argument("tendon::sim::Plant: the engine factory returned no engine");
    } else if (cfg_.integrator == PlantIntegrator::fast && !friction_) {
      build_segments();
    }
    reset();
  }

  /// Back to the initial state (q = 0, zero stretch, at rest), the external
  /// torque of the configuration, no holds, no sensor faults, and the noise
  /// generator reseeded: a reset plant repeats its trace bit for bit.
  void reset() noexcept {
    for (double& v : y_) v = 0.0;
    for (double& v : voltage_) v = 0.0;
    for (int j = 0; j < N; ++j) tau_e_[j] = cfg_.external_torque(j);
    held_.fill(false);
    for (auto& ch : faults_) ch.fill(SensorFault{});
    rng_.seed(cfg_.seed);
    has_spare_normal_ = false;
    state_ = State{};
    if (engine_) engine_->reset();
    sync_engine();
    update_derived();
    refresh_sensors(0.0);
  }

  /// Puts the actuators at x [m] at rest (zero velocity and current), the
  /// finger unchanged: with q = 0 this sets a preload f = k x. Non-finite
  /// entries are left unchanged.
  void set_actuator_position(const TendonVector& x) noexcept {
    for (int k = 0; k < kM; ++k) {
      if (std::isfinite(x(k))) y_[kX + k] = x(k);
      y_[kV + k] = 0.0;
      y_[kI + k] = 0.0;
    }
    sync_engine();
    update_derived();
    refresh_sensors(0.0);
  }

  /// Sets the primary state from s: x, xdot, current, q, qdot and time (the
  /// derived fields of s are ignored and recomputed). Velocities of held
  /// actuators are set to zero; non-finite entries are left unchanged.
  void set_state(const State& s) noexcept {
    auto copy = [](double v, double& dst) {
      if (std::isfinite(v)) dst = v;
    };
    for (int k = 0; k < kM; ++k) {
      copy(s.x(k), y_[kX + k]);
      copy(s.xdot(k), y_[kV + k]);
      copy(s.current(k), y_[kI + k]);
      if (held(k)) y_[kV + k] = 0.0;
    }
    for (int j = 0; j < N; ++j) {
      copy(s.q(j), y_[kQ + j]);
      copy(s.qdot(j), y_[kQd + j]);
    }
    if (std::isfinite(s.time)) state_.time = s.time;
    sync_engine();
    update_derived();
    refresh_sensors(0.0);
  }

  /// Locks (true) or frees actuators, as a brake on the motor shaft would:
  /// a held actuator stops at once and keeps its position whatever the
  /// tension; its winding still answers the voltage.
  void set_hold(const HoldMask& mask) noexcept {
    held_ = mask;
    for (int k = 0; k < kM; ++k)
      if (held(k)) y_[kV + k] = 0.0;
    sync_engine();
    update_derived();
  }
  /// Locks or frees every actuator.
  void set_hold(bool all) noexcept {
    HoldMask m;
    m.fill(all);
    set_hold(m);
  }
  const HoldMask& hold() const noexcept { return held_; }

  /// Advances the plant by dt [s] with the motor voltages u [V] held
  /// constant (saturated at +-rated_voltage; a non-finite entry counts as 0
  /// and is counted in State::nonfinite_inputs). A dt that is not positive
  /// and finite leaves the plant unchanged (State::rejected_steps).
  void step(const TendonVector& u, double dt) noexcept {
    if (!(dt > 0.0) || !std::isfinite(dt)) {
      ++state_.rejected_steps;
      return;
    }
    for (int k = 0; k < kM; ++k) {
      double v = u(k);
      if (!std::isfinite(v)) {
        v = 0.0;
        ++state_.nonfinite_inputs;
      }
      const double vmax = motor_[k].vmax;
      voltage_[k] = v > vmax ? vmax : (v < -vmax ? -vmax : v);
    }
    bool any_held = false;
    for (bool b : held_) any_held = any_held || b;
    if (engine_) {
      step_engine(dt);
    } else if (levels_ == 0 || any_held) {
      rk4_span(dt);
    } else {
      step_fast(dt);
    }
    state_.time += dt;
    ++state_.steps;
    update_derived();
    refresh_sensors(dt);
  }

  /// The readings of the last step (or of the last reset / set_*).
  const Readings& sensors() const noexcept { return readings_; }
  /// The true state after the last step.
  const State& state() const noexcept { return state_; }
  /// The configuration the plant was built with.
  const Config& config() const noexcept { return cfg_; }
  /// Largest internal integration sub-step actually used [s]: the smaller
  /// of PlantConfig::max_substep and stable_substep().
  double substep() const noexcept { return substep_; }
  /// The stability bound on the sub-step, 1 / lambda_bound [s] (see the
  /// file comment).
  double stable_substep() const noexcept { return stable_substep_; }

  /// Sets the external joint torque tau_e [N*m], held until changed
  /// (non-finite entries count as 0).
  void set_external_torque(const JointVector& tau_e) noexcept {
    for (int j = 0; j < N; ++j) {
      if (std::isfinite(tau_e(j))) {
        tau_e_[j] = tau_e(j);
      } else {
        tau_e_[j] = 0.0;
        ++state_.nonfinite_inputs;
      }
      state_.external_torque(j) = tau_e_[j];
    }
  }

  /// Makes sensor `index` of `channel` faulty from the next reading on (a
  /// stuck sensor repeats its present reading). False, and nothing changed,
  /// if index is out of range.
  bool set_sensor_fault(SensorChannel channel, int index, const SensorFault& fault) noexcept {
    const int size = channel == SensorChannel::joint_angle ? N : kM;
    if (index < 0 || index >= size) return false;
    const auto c = static_cast<std::size_t>(channel);
    const auto i = static_cast<std::size_t>(index);
    faults_[c][i] = fault;
    stuck_[c][i] = reading(channel, index);
    return true;
  }
  /// Heals every sensor.
  void clear_sensor_faults() noexcept {
    for (auto& ch : faults_) ch.fill(SensorFault{});
  }
  /// The fault of one sensor (a healthy one if index is out of range).
  SensorFault sensor_fault(SensorChannel channel, int index) const noexcept {
    const int size = channel == SensorChannel::joint_angle ? N : kM;
    if (index < 0 || index >= size) return SensorFault{};
    return faults_[static_cast<std::size_t>(channel)][static_cast<std::size_t>(index)];
  }

  /// Energy stored in the plant [J]: magnetic (L i^2 / 2), kinetic of the
  /// motors and the finger, elastic of the taut tendons, the engaged joint
  /// limits and the surface. With u = 0 and no external torque it never
  /// increases. With another engine (PlantConfig::engine) it is this
  /// plant's formula on the engine's motion, which is not the energy of a
  /// model with other inertia (a serial chain).
  double energy() const noexcept {
    double e = 0.0;
    for (int k = 0; k < kM; ++k) {
      const Motor& a = motor_[k];
      const double i = y_[kI + k];
      const double w = y_[kV + k] / a.rho;
      e += 0.5 * a.inductance * i * i + 0.5 * a.inertia * w * w;
      const double s = stretch(y_, k);
      if (s > 0.0) e += 0.5 * a.stiffness * s * s;
    }
    double p = -cfg_.surface.offset;
    for (int j = 0; j < N; ++j) {
      const Joint& b = joint_[j];
      const double q = y_[kQ + j];
      const double qd = y_[kQd + j];
      e += 0.5 * b.inertia * qd * qd;
      if (q < b.q_min) e += 0.5 * b.limit_stiffness * (b.q_min - q) * (b.q_min - q);
      if (q > b.q_max) e += 0.5 * b.limit_stiffness * (q - b.q_max) * (q - b.q_max);
      p += b.normal * q;
    }
    if (cfg_.surface.enabled && p > 0.0) e += 0.5 * cfg_.surface.stiffness * p * p;
    return e;
  }

 private:
  // The state vector y: currents, positions, velocities of the actuators,
  // then joint angles and velocities. The hot path works on plain arrays of
  // scalars: it is what the 1 kHz loop pays for, and it stays fast in an
  // unoptimised sanitizer build too.
  static constexpr int kM = N + 1;
  static constexpr int kI = 0;
  static constexpr int kX = kM;
  static constexpr int kV = 2 * kM;
  static constexpr int kQ = 3 * kM;
  static constexpr int kQd = 3 * kM + N;
  static constexpr int kSize = 3 * kM + 2 * N;
  static constexpr double kMaxSubsteps = 1.0e7;  // per step call
  // The same sizes as array bounds.
  static constexpr std::size_t kMz = static_cast<std::size_t>(kM);
  static constexpr std::size_t kNz = static_cast<std::size_t>(N);
  static constexpr std::size_t kSizez = static_cast<std::size_t>(kSize);

  static constexpr int kIn = kM + N;  // inputs of the linear model: voltages, external torques
  static constexpr std::size_t kInz = static_cast<std::size_t>(kIn);
  static constexpr int kAug = kSize + kIn;
  static constexpr std::size_t kAugz = static_cast<std::size_t>(kAug);
  static constexpr int kMaxLevels = 8;  // fast_segment and up to seven halvings

 public:
  /// The fast integrator's margins (see the file comment): a segment is
  /// solved exactly only if every tension at its ends is at least this [N]...
  static constexpr double kLinearTensionMargin = 0.5;
  /// ... and every current, and the current the voltage drives, within
  /// this fraction of the current limit.
  static constexpr double kLinearCurrentMargin = 0.95;

 private:
  // The engine, cloned when the plant is copied.
  struct EngineHandle {
    std::unique_ptr<PlantEngine<N>> p;
    EngineHandle() = default;
    EngineHandle(const EngineHandle& o) : p(o.p ? o.p->clone() : nullptr) {}
    EngineHandle& operator=(const EngineHandle& o) {
      if (this != &o) p = o.p ? o.p->clone() : nullptr;
      return *this;
    }
    EngineHandle(EngineHandle&&) noexcept = default;
    EngineHandle& operator=(EngineHandle&&) noexcept = default;
    ~EngineHandle() = default;
    PlantEngine<N>* operator->() const noexcept { return p.get(); }
    explicit operator bool() const noexcept { return p != nullptr; }
  };

  struct Motor {
    double rho, inertia, resistance, inductance, kt, ke, friction, vmax, imax, stiffness, damping, friction_wrap;
  };
  struct Joint {
    double inertia, damping, q_min, q_max, limit_stiffness, limit_damping, normal;
  };

  bool held(int k) const noexcept { return held_[static_cast<std::size_t>(k)]; }

  // The engine's motion to and from y.
  void to_motion(typename PlantEngine<N>::Motion& m) const noexcept {
    for (int k = 0; k < kM; ++k) {
      m.x(k) = y_[kX + k];
      m.xdot(k) = y_[kV + k];
      m.current(k) = y_[kI + k];
    }
    for (int j = 0; j < N; ++j) {
      m.q(j) = y_[kQ + j];
      m.qdot(j) = y_[kQd + j];
    }
  }
  void sync_engine() noexcept {
    if (!engine_) return;
    to_motion(motion_);
    engine_->set(motion_);
  }
  void step_engine(double dt) noexcept {
    TendonVector u;
    JointVector tau_e;
    for (int k = 0; k < kM; ++k) u(k) = voltage_[k];
    for (int j = 0; j < N; ++j) tau_e(j) = tau_e_[j];
    engine_->step(u, tau_e, held_, dt, motion_);
    for (int k = 0; k < kM; ++k) {
      y_[kX + k] = motion_.x(k);
      y_[kV + k] = motion_.xdot(k);
      y_[kI + k] = motion_.current(k);
    }
    for (int j = 0; j < N; ++j) {
      y_[kQ + j] = motion_.q(j);
      y_[kQd + j] = motion_.qdot(j);
    }
  }

  // x_k - (R^T q)_k of state y.
  double stretch(const double* y, int k) const noexcept {
    double rq = 0.0;
    for (int j = 0; j < N; ++j) rq += r_[k][j] * y[kQ + j];
    return y[kX + k] - rq;
  }
  double stretch_rate(const double* y, int k) const noexcept {
    double rqd = 0.0;
    for (int j = 0; j < N; ++j) rqd += r_[k][j] * y[kQd + j];
    return y[kV + k] - rqd;
  }

  // The sheath's factor: the actuator side's tension over the tendon's, for
  // tendon k at state y (1 without friction).
  double sheath_factor(const double* y, int k) const noexcept {
    const double wrap = motor_[k].friction_wrap;
    if (!(wrap > 0.0)) return 1.0;
    double sigma = y[kV + k] / cfg_.stick_velocity;
    sigma = sigma > 1.0 ? 1.0 : (sigma < -1.0 ? -1.0 : sigma);
    return std::exp(wrap * sigma);
  }

  // Tension of (11) with damping while taut, never compressive.
  double tension(int k, double s, double sd) const noexcept {
    if (!(s > 0.0)) return 0.0;
    const double t = motor_[k].stiffness * s + motor_[k].damping * sd;
    return t > 0.0 ? t : 0.0;
  }

  // Adds the joint-limit and surface torques of state y to tau; returns the
  // surface force.
  double add_contact(const double* y, double* tau) const noexcept {
    double p = -cfg_.surface.offset;
    double pd = 0.0;
    for (int j = 0; j < N; ++j) {
      const Joint& b = joint_[j];
      const double q = y[kQ + j];
      const double qd = y[kQd + j];
      if (q < b.q_min) {
        const double push = b.limit_stiffness * (b.q_min - q) - b.limit_damping * qd;
        if (push > 0.0) tau[j] += push;
      } else if (q > b.q_max) {
        const double push = b.limit_stiffness * (q - b.q_max) + b.limit_damping * qd;
        if (push > 0.0) tau[j] -= push;
      }
      p += b.normal * q;
      pd += b.normal * qd;
    }
    if (!cfg_.surface.enabled || !(p > 0.0)) return 0.0;
    const double lambda = cfg_.surface.stiffness * p + cfg_.surface.damping * pd;
    if (!(lambda > 0.0)) return 0.0;
    for (int j = 0; j < N; ++j) tau[j] -= joint_[j].normal * lambda;
    return lambda;
  }

  void derivative(const double* y, double* dy) const noexcept {
    double tau[kNz];
    for (int j = 0; j < N; ++j) tau[j] = tau_e_[j] - joint_[j].damping * y[kQd + j];
    for (int k = 0; k < kM; ++k) {
      const Motor& a = motor_[k];
      const double f_tendon = tension(k, stretch(y, k), stretch_rate(y, k));
      for (int j = 0; j < N; ++j) tau[j] += r_[k][j] * f_tendon;
      const double f = friction_ ? f_tendon * sheath_factor(y, k) : f_tendon;  // on the actuator
      const double i = y[kI + k];
      const double v = y[kV + k];
      const double omega = v / a.rho;
      // The amplifier holds the current within its limit: at the limit it
      // lowers its voltage just enough that the current stops growing. The
      // torque uses the limited current, so that a Runge-Kutta stage that
      // overshoots the limit never pushes harder than the limit allows.
      double di = (voltage_[k] - a.resistance * i - a.ke * omega) / a.inductance;
      if ((i >= a.imax && di > 0.0) || (i <= -a.imax && di < 0.0)) di = 0.0;
      dy[kI + k] = di;
      if (held(k)) {
        dy[kX + k] = 0.0;
        dy[kV + k] = 0.0;
      } else {
        const double i_torque = i > a.imax ? a.imax : (i < -a.imax ? -a.imax : i);
        dy[kX + k] = v;
        dy[kV + k] = a.rho * (a.kt * i_torque - a.friction * omega - a.rho * f) / a.inertia;
      }
    }
    add_contact(y, tau);
    for (int j = 0; j < N; ++j) {
      dy[kQ + j] = y[kQd + j];
      dy[kQd + j] = tau[j] / joint_[j].inertia;
    }
  }

  void rk4(double h) noexcept {
    const double half = 0.5 * h;
    derivative(y_, k1_);
    for (int i = 0; i < kSize; ++i) tmp_[i] = y_[i] + half * k1_[i];
    derivative(tmp_, k2_);
    for (int i = 0; i < kSize; ++i) tmp_[i] = y_[i] + half * k2_[i];
    derivative(tmp_, k3_);
    for (int i = 0; i < kSize; ++i) tmp_[i] = y_[i] + h * k3_[i];
    derivative(tmp_, k4_);
    const double sixth = h / 6.0;
    for (int i = 0; i < kSize; ++i) y_[i] += sixth * (k1_[i] + 2.0 * k2_[i] + 2.0 * k3_[i] + k4_[i]);
    for (int k = 0; k < kM; ++k) {
      const double imax = motor_[k].imax;
      if (y_[kI + k] > imax) y_[kI + k] = imax;
      if (y_[kI + k] < -imax) y_[kI + k] = -imax;
    }
  }

  // dt as Runge-Kutta sub-steps of at most substep_ (the reference).
  void rk4_span(double dt) noexcept {
    double count = std::ceil(dt / substep_ * (1.0 - 1e-12));
    if (count < 1.0) count = 1.0;
    if (count > kMaxSubsteps) count = kMaxSubsteps;
    const auto n = static_cast<std::int64_t>(count);
    const double h = dt / static_cast<double>(n);
    for (std::int64_t s = 0; s < n; ++s) rk4(h);
    ++state_.rk4_segments;
  }

  // dt as exact segments, the longest first, and a Runge-Kutta remainder.
  void step_fast(double dt) noexcept {
    double in[kInz];
    for (int k = 0; k < kM; ++k) in[k] = voltage_[k];
    for (int j = 0; j < N; ++j) in[kM + j] = tau_e_[j];
    const double top = seg_h_[0];
    double count = std::floor(dt / top * (1.0 + 1e-12));
    if (count > kMaxSubsteps) count = kMaxSubsteps;
    const auto n = static_cast<std::int64_t>(count);
    bool known = false;  // the state is the end of an exact segment, checked
    for (std::int64_t s = 0; s < n; ++s) known = segment(0, in, known);
    double rest = dt - count * top;
    for (int l = 1; l < levels_; ++l) {
      if (rest >= seg_h_[l] * (1.0 - 1e-12)) {
        known = segment(l, in, known);
        rest -= seg_h_[l];
      }
    }
    if (rest > 1e-12 * dt) rk4_span(rest);
  }

  // One segment of level l: exact if both ends are linear, else RK4.
  // start_checked: the start is known linear (the end of an exact segment
  // of this step, with this voltage), longer segments first. True if exact.
  bool segment(int l, const double* in, bool start_checked) noexcept {
    const double h = seg_h_[l];
    if (start_checked || linear(y_, h)) {
      const auto lz = static_cast<std::size_t>(l);
      double z[kAugz];
      for (int i = 0; i < kSize; ++i) z[i] = y_[i];
      for (int i = 0; i < kIn; ++i) z[kSize + i] = in[i];
      double next[kSizez];
      // [Phi Gamma] [y; u, tau_e], stored column-major for Eigen's
      // fixed-size product (vectorised, its accumulators in registers).
      Eigen::Map<Eigen::Matrix<double, kSize, 1>>(next).noalias() =
          Eigen::Map<const Eigen::Matrix<double, kSize, kAug>>(&step_[lz][0][0]) *
          Eigen::Map<const Eigen::Matrix<double, kAug, 1>>(z);
      if (linear(next, h)) {
        for (int i = 0; i < kSize; ++i) y_[i] = next[i];
        ++state_.exact_segments;
        return true;
      }
    }
    rk4_span(h);
    return false;
  }

  // Whether the equations are linear at state y, with the margins of the
  // file comment, for a segment of length h.
  bool linear(const double* y, double h) const noexcept {
    for (int k = 0; k < kM; ++k) {
      const Motor& a = motor_[k];
      const double s = stretch(y, k);
      if (!(s > 0.0)) return false;
      if (!(a.stiffness * s + a.damping * stretch_rate(y, k) >= kLinearTensionMargin)) return false;
      const double i = y[kI + k];
      const double driven = (voltage_[k] - a.ke * y[kV + k] / a.rho) / a.resistance;
      const double room = kLinearCurrentMargin * a.imax;
      if (!(std::abs(i) < room) || !(std::abs(driven) < room)) return false;
    }
    double p = -cfg_.surface.offset;
    double pd = 0.0;
    for (int j = 0; j < N; ++j) {
      const Joint& b = joint_[j];
      const double q = y[kQ + j];
      const double reach = std::abs(y[kQd + j]) * h;
      if (!(q - reach > b.q_min) || !(q + reach < b.q_max)) return false;
      p += b.normal * q;
      pd += b.normal * y[kQd + j];
    }
    if (cfg_.surface.enabled && !(p + std::abs(pd) * h < 0.0)) return false;
    return true;
  }

  // The linear model y' = A y + B [u; tau_e] (row-major, size kSize and
  // kSize x kIn), every tendon taut and nothing engaged.
  void linear_model(std::vector<double>& a, std::vector<double>& b) const {
    a.assign(kSizez * kSizez, 0.0);
    b.assign(kSizez * kInz, 0.0);
    auto A = [&](int r, int c) -> double& { return a[static_cast<std::size_t>(r * kSize + c)]; };
    auto B = [&](int r, int c) -> double& { return b[static_cast<std::size_t>(r * kIn + c)]; };
    for (int k = 0; k < kM; ++k) {
      const Motor& m = motor_[k];
      // L di/dt = u - R i - Ke v / rho
      A(kI + k, kI + k) = -m.resistance / m.inductance;
      A(kI + k, kV + k) = -m.ke / (m.rho * m.inductance);
      B(kI + k, k) = 1.0 / m.inductance;
      A(kX + k, kV + k) = 1.0;
      // J dv/dt = rho (Kt i - b v / rho - rho f), f = k s + c ds/dt
      const double g = m.rho * m.rho / m.inertia;
      A(kV + k, kI + k) = m.rho * m.kt / m.inertia;
      A(kV + k, kV + k) = -m.friction / m.inertia - g * m.damping;
      A(kV + k, kX + k) = -g * m.stiffness;
      for (int j = 0; j < N; ++j) {
        A(kV + k, kQ + j) = g * m.stiffness * r_[k][j];
        A(kV + k, kQd + j) = g * m.damping * r_[k][j];
      }
    }
    for (int j = 0; j < N; ++j) {
      const Joint& jt = joint_[j];
      A(kQ + j, kQd + j) = 1.0;
      A(kQd + j, kQd + j) = -jt.damping / jt.inertia;
      B(kQd + j, kM + j) = 1.0 / jt.inertia;
      for (int k = 0; k < kM; ++k) {
        const double kr = r_[k][j] / jt.inertia;
        A(kQd + j, kX + k) += kr * motor_[k].stiffness;
        A(kQd + j, kV + k) += kr * motor_[k].damping;
        for (int l = 0; l < N; ++l) {
          A(kQd + j, kQ + l) -= kr * motor_[k].stiffness * r_[k][l];
          A(kQd + j, kQd + l) -= kr * motor_[k].damping * r_[k][l];
        }
      }
    }
  }

  // Phi and Gamma for fast_segment and its halvings down to substep_ (at
  // most kMaxLevels): the exponential of the augmented matrix for the
  // shortest, then squared upwards (exp(2 X) = exp(X)^2).
  void build_segments() {
    double top = cfg_.fast_segment;
    const double omega = finger_mode_bound();
    while (omega > 0.0 && top * omega > 0.3) top *= 0.5;
    int levels = 1;
    double h_low = top;
    while (levels < kMaxLevels && h_low > substep_) {
      h_low *= 0.5;
      ++levels;
    }
    std::vector<double> a, b;
    linear_model(a, b);
    constexpr int kS = kAug;
    constexpr auto kSz = static_cast<std::size_t>(kS);
    std::vector<double> x(kSz * kSz, 0.0);
    for (int r = 0; r < kSize; ++r) {
      for (int c = 0; c < kSize; ++c)
        x[static_cast<std::size_t>(r * kS + c)] = a[static_cast<std::size_t>(r * kSize + c)] * h_low;
      for (int c = 0; c < kIn; ++c)
        x[static_cast<std::size_t>(r * kS + kSize + c)] = b[static_cast<std::size_t>(r * kIn + c)] * h_low;
    }
    std::vector<double> e = matrix_exponential(x, kS);
    for (double& v : seg_h_) v = 0.0;
    levels_ = levels;
    double h = h_low;
    for (int l = levels - 1; l >= 0; --l) {
      const auto lz = static_cast<std::size_t>(l);
      seg_h_[l] = h;
      for (int r = 0; r < kSize; ++r) {
        for (int c = 0; c < kAug; ++c)
          step_[lz][static_cast<std::size_t>(c)][static_cast<std::size_t>(r)] = e[static_cast<std::size_t>(r * kS + c)];
      }
      if (l > 0) {
        e = multiply(e, e, kS);
        h *= 2.0;
      }
    }
    seg_h_[0] = top;
  }

  static std::vector<double> multiply(const std::vector<double>& p, const std::vector<double>& q, int n) {
    const auto nz = static_cast<std::size_t>(n);
    std::vector<double> out(nz * nz, 0.0);
    for (std::size_t r = 0; r < nz; ++r)
      for (std::size_t k = 0; k < nz; ++k) {
        const double prk = p[r * nz + k];
        if (prk == 0.0) continue;
        for (std::size_t c = 0; c < nz; ++c) out[r * nz + c] += prk * q[k * nz + c];
      }
    return out;
  }

  // exp(X) of an n x n row-major matrix: scaling and squaring with the
  // Taylor series, the scaled matrix of 1-norm at most 1/4, whose exponential
  // has entries of order 1: the series stops when a term's largest entry is
  // below 1e-18, far below the sum's rounding.
  static std::vector<double> matrix_exponential(const std::vector<double>& x, int n) {
    const auto nz = static_cast<std::size_t>(n);
    double norm = 0.0;
    for (std::size_t c = 0; c < nz; ++c) {
      double col = 0.0;
      for (std::size_t r = 0; r < nz; ++r) col += std::abs(x[r * nz + c]);
      norm = std::max(norm, col);
    }
    int squarings = 0;
    double scale = 1.0;
    while (norm * scale > 0.25 && squarings < 200) {
      scale *= 0.5;
      ++squarings;
    }
    std::vector<double> xs(x);
    for (double& v : xs) v *= scale;
    std::vector<double> sum(nz * nz, 0.0), term(nz * nz, 0.0);
    for (std::size_t i = 0; i < nz; ++i) sum[i * nz + i] = term[i * nz + i] = 1.0;
    for (int k = 1; k <= 30; ++k) {
      term = multiply(term, xs, n);
      double biggest = 0.0;
      for (std::size_t i = 0; i < nz * nz; ++i) {
        term[i] /= static_cast<double>(k);
        sum[i] += term[i];
        biggest = std::max(biggest, std::abs(term[i]));
      }
      if (biggest < 1e-18) break;
    }
    for (int s = 0; s < squarings; ++s) sum = multiply(sum, sum, n);
    return sum;
  }

  void update_derived() noexcept {
    double tau[kNz];
    for (int j = 0; j < N; ++j) {
      state_.q(j) = y_[kQ + j];
      state_.qdot(j) = y_[kQd + j];
      state_.external_torque(j) = tau_e_[j];
      state_.tendon_torque(j) = 0.0;
      tau[j] = 0.0;
    }
    for (int k = 0; k < kM; ++k) {
      state_.x(k) = y_[kX + k];
      state_.xdot(k) = y_[kV + k];
      state_.current(k) = y_[kI + k];
      state_.voltage(k) = voltage_[k];
      state_.stretch(k) = stretch(y_, k);
      state_.finger_tension(k) = tension(k, state_.stretch(k), stretch_rate(y_, k));
      state_.tension(k) = friction_ ? state_.finger_tension(k) * sheath_factor(y_, k) : state_.finger_tension(k);
      for (int j = 0; j < N; ++j) state_.tendon_torque(j) += r_[k][j] * state_.finger_tension(k);
      state_.current_limited[static_cast<std::size_t>(k)] = std::abs(y_[kI + k]) >= motor_[k].imax;
    }
    state_.surface_force = add_contact(y_, tau);
    for (int j = 0; j < N; ++j) state_.contact_torque(j) = tau[j];
  }

  // Standard normal deviate (Box-Muller; the generator's output is fixed by
  // the standard, so traces repeat across platforms up to libm).
  double normal() noexcept {
    if (has_spare_normal_) {
      has_spare_normal_ = false;
      return spare_normal_;
    }
    constexpr double kScale = 1.0 / 9007199254740992.0;                  // 2^-53
    const double u1 = 1.0 - static_cast<double>(rng_() >> 11) * kScale;  // (0, 1]
    const double u2 = static_cast<double>(rng_() >> 11) * kScale;
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_normal_ = r * std::sin(2.0 * kPi * u2);
    has_spare_normal_ = true;
    return r * std::cos(2.0 * kPi * u2);
  }

  static double quantize(double v, double step) noexcept { return step > 0.0 ? step * std::round(v / step) : v; }

  template <int Size>
  double imperfect(double truth, const SensorChannelConfig<Size>& c, int i) noexcept {
    double v = c.gain(i) * truth + c.bias(i);
    if (c.noise_stddev(i) > 0.0) v += c.noise_stddev(i) * normal();
    return v;
  }

  double apply_fault(SensorChannel channel, int index, double healthy) const noexcept {
    const auto c = static_cast<std::size_t>(channel);
    const auto i = static_cast<std::size_t>(index);
    switch (faults_[c][i].kind) {
      case SensorFaultKind::none: return healthy;
      case SensorFaultKind::stuck: return stuck_[c][i];
      case SensorFaultKind::not_a_number: return std::numeric_limits<double>::quiet_NaN();
      case SensorFaultKind::offset: return healthy + faults_[c][i].offset;
    }
    return healthy;
  }

  double reading(SensorChannel channel, int index) const noexcept {
    switch (channel) {
      case SensorChannel::tension: return readings_.tension(index);
      case SensorChannel::actuator_position: return readings_.actuator_position(index);
      case SensorChannel::actuator_velocity: return readings_.actuator_velocity(index);
      case SensorChannel::joint_angle: return readings_.joint_angle(index);
    }
    return 0.0;
  }

  // New readings from the true state; dt > 0 is the time since the last
  // readings (for the velocity by position difference).
  void refresh_sensors(double dt) noexcept {
    const SensorConfig<N>& sc = cfg_.sensors;
    const double fs = sc.tension_full_scale;
    for (int k = 0; k < kM; ++k) {
      double f = imperfect(state_.tension(k), sc.tension, k);
      f = f > fs ? fs : (f < -fs ? -fs : f);
      readings_.tension(k) = apply_fault(SensorChannel::tension, k, quantize(f, sc.tension.resolution(k)));
      const double previous_position = readings_.actuator_position(k);
      const double x = imperfect(state_.x(k), sc.actuator_position, k);
      readings_.actuator_position(k) =
          apply_fault(SensorChannel::actuator_position, k, quantize(x, sc.actuator_position.resolution(k)));
      double truth = state_.xdot(k);
      if (sc.velocity_from_position && dt > 0.0) truth = (readings_.actuator_position(k) - previous_position) / dt;
      const double v = imperfect(truth, sc.actuator_velocity, k);
      readings_.actuator_velocity(k) =
          apply_fault(SensorChannel::actuator_velocity, k, quantize(v, sc.actuator_velocity.resolution(k)));
    }
    for (int j = 0; j < N; ++j) {
      const double q = imperfect(state_.q(j), sc.joint_angle, j);
      readings_.joint_angle(j) = apply_fault(SensorChannel::joint_angle, j, quantize(q, sc.joint_angle.resolution(j)));
    }
    readings_.time = state_.time;
  }

  // Bound on the finger's mechanical modes with the tendons taut and no
  // contact: ||M^-1/2 D M^-1/2||_inf + sqrt(||M^-1/2 K M^-1/2||_inf).
  double finger_mode_bound() const {
    using JointMatrix = Eigen::Matrix<double, N, N>;
    JointMatrix kq = cfg_.R * cfg_.tendon_stiffness.asDiagonal() * cfg_.R.transpose();
    JointMatrix dq = cfg_.R * cfg_.tendon_damping.asDiagonal() * cfg_.R.transpose();
    dq.diagonal() += cfg_.joint_damping;
    const JointVector scale = cfg_.joint_inertia.cwiseSqrt().cwiseInverse();
    const double kn = (scale.asDiagonal() * kq * scale.asDiagonal()).cwiseAbs().rowwise().sum().maxCoeff();
    const double dn = (scale.asDiagonal() * dq * scale.asDiagonal()).cwiseAbs().rowwise().sum().maxCoeff();
    return dn + std::sqrt(kn);
  }

  // Upper bound on |eigenvalue| of the linearised plant, every tendon taut
  // and every contact engaged: per actuator, the exact poles of the motor
  // (with the tendon damping reflected into b) plus the tendon spring's
  // frequency against the shaft inertia; for the finger, the infinity norms
  // (which bound the spectral radius) of M^-1/2 D M^-1/2 plus the square root
  // of that of M^-1/2 K M^-1/2 (the roots of m s^2 + d s + k never exceed
  // d/m + sqrt(k/m) in magnitude).
  double eigenvalue_bound() const {
    double lambda = 0.0;
    for (int k = 0; k < kM; ++k) {
      const Motor& a = motor_[k];
      MotorParams m = cfg_.motors[static_cast<std::size_t>(k)];
      m.viscous_friction += a.damping * a.rho * a.rho;
      const auto poles = actuator_poles(m);
      // Sheath friction loads the actuator with up to e^(mu theta) the
      // tendon's stiffness.
      const double spring = std::sqrt(a.stiffness * std::exp(a.friction_wrap) * a.rho * a.rho / a.inertia);
      // Sheath friction across its stick band acts on the actuator as a
      // damper of up to f mu theta e^(mu theta) / stick_velocity, f at most
      // the actuator's largest tension.
      const double sheath = a.friction_wrap > 0.0 ? max_tension(m) * a.friction_wrap * std::exp(a.friction_wrap) /
                                                        cfg_.stick_velocity * a.rho * a.rho / a.inertia
                                                  : 0.0;
      lambda = std::max(lambda, std::max(std::abs(poles[0]), std::abs(poles[1])) + spring + sheath);
    }
    using JointMatrix = Eigen::Matrix<double, N, N>;
    JointMatrix kq = cfg_.R * cfg_.tendon_stiffness.asDiagonal() * cfg_.R.transpose();
    JointMatrix dq = cfg_.R * cfg_.tendon_damping.asDiagonal() * cfg_.R.transpose();
    dq.diagonal() += cfg_.joint_damping;
    for (int j = 0; j < N; ++j) {
      if (std::isfinite(cfg_.q_min(j)) || std::isfinite(cfg_.q_max(j))) {
        kq(j, j) += cfg_.limit_stiffness(j);
        dq(j, j) += cfg_.limit_damping(j);
      }
    }
    if (cfg_.surface.enabled) {
      kq += cfg_.surface.stiffness * cfg_.surface.normal * cfg_.surface.normal.transpose();
      dq += cfg_.surface.damping * cfg_.surface.normal * cfg_.surface.normal.transpose();
    }
    const JointVector scale = cfg_.joint_inertia.cwiseSqrt().cwiseInverse();
    const JointMatrix ks = scale.asDiagonal() * kq * scale.asDiagonal();
    const JointMatrix ds = scale.asDiagonal() * dq * scale.asDiagonal();
    const double kn = ks.cwiseAbs().rowwise().sum().maxCoeff();
    const double dn = ds.cwiseAbs().rowwise().sum().maxCoeff();
    return std::max(lambda, dn + std::sqrt(kn));
  }

  Config cfg_;
  Motor motor_[kMz] = {};
  Joint joint_[kNz] = {};
  double r_[kMz][kNz] = {};  // R transposed: r_[k][j] = R(j, k)
  double substep_ = 0.0;
  double stable_substep_ = 0.0;
  double y_[kSizez] = {};
  // The fast integrator's segments: lengths, Phi and Gamma transposed
  // column-major, step_[l][c][r] = [Phi_l Gamma_l](r, c); levels_ = 0 for
  // the reference.
  int levels_ = 0;
  double seg_h_[kMaxLevels] = {};
  double step_[kMaxLevels][kAugz][kSizez] = {};
  double k1_[kSizez] = {}, k2_[kSizez] = {}, k3_[kSizez] = {}, k4_[kSizez] = {}, tmp_[kSizez] = {};
  double voltage_[kMz] = {};
  double tau_e_[kNz] = {};
  HoldMask held_{};
  EngineHandle engine_;
  typename PlantEngine<N>::Motion motion_;
  bool friction_ = false;  // any sheath friction
  std::array<std::array<SensorFault, static_cast<std::size_t>(N) + 1>, 4> faults_{};
  std::array<std::array<double, static_cast<std::size_t>(N) + 1>, 4> stuck_{};
  std::mt19937_64 rng_;
  double spare_normal_ = 0.0;
  bool has_spare_normal_ = false;
  State state_;
  Readings readings_;
};

}  // namespace tendon::sim
