#pragma once
/// \file
/// The simulated n+1 tendon-driven finger (host only), what the controllers
/// run against on a desktop: N joints, N + 1 elastic tendons that pull only
/// ((11) with damping), one DC-motor actuator per tendon (actuator.hpp),
/// joint limits and an optional surface; the finger obeys
/// J_q qdd = R f + tau_e - b_q qd + contact torques, whose quasi-static limit
/// is (12). Two integrators solve the same equations (PlantIntegrator), or
/// another engine does (PlantEngine). SI units. The model, the integrators,
/// their agreement and their cost: docs/plant.md.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "tendon/sim/actuator.hpp"
#include "tendon/sim/detail/engine_handle.hpp"
#include "tendon/sim/detail/exact_segments.hpp"
#include "tendon/sim/detail/plant_dynamics.hpp"
#include "tendon/sim/detail/pose_segments.hpp"
#include "tendon/sim/detail/runge_kutta.hpp"
#include "tendon/sim/detail/sensor_model.hpp"
#include "tendon/sim/detail/step_bounds.hpp"
#include "tendon/sim/plant_config.hpp"
#include "tendon/sim/sensors.hpp"

namespace tendon::sim {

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

/// The plant: N joints, N + 1 tendons and actuators. A step performs no
/// heap allocation and throws nothing; the same configuration and inputs
/// give the same trace bit for bit.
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

  /// The fast integrator solves a segment exactly only if, at both its
  /// ends, every tension is at least this [N]...
  static constexpr double kLinearTensionMargin = detail::ExactSegments<N>::kTensionMargin;
  /// ... and every current, and the current the voltage drives, is within
  /// this fraction of the current limit.
  static constexpr double kLinearCurrentMargin = detail::ExactSegments<N>::kCurrentMargin;

  /// Builds the plant at its initial state (q = 0, x = 0: zero stretch).
  /// Throws std::invalid_argument naming the fault if validate(config)
  /// finds one, or if the engine factory returns no engine (construction is
  /// setup, not the real-time path).
  explicit Plant(const Config& config) : config_(validated(config)), dynamics_(config_) {
    const double lambda = detail::eigenvalue_bound(config_);
    stable_substep_ = lambda > 0.0 ? 1.0 / lambda : std::numeric_limits<double>::infinity();
    substep_ = std::min(config_.max_substep, stable_substep_);
    // Sheath friction switches with every reversal of a tendon's sliding:
    // the fast integrator's linear model does not hold, Runge-Kutta runs.
    // Arms that change with the pose make the tendons' forces nonlinear in
    // q: the linear model of the pose's bin and what it leaves out.
    if (config_.engine) {
      engine_ = detail::EngineHandle<N>(config_.engine(config_));
      if (!engine_) throw std::invalid_argument("tendon::sim::Plant: the engine factory returned no engine");
    } else if (config_.integrator == PlantIntegrator::fast && !dynamics_.any_sheath_friction()) {
      if (dynamics_.pose_dependent()) {
        double q_bound = 0.0;
        for (int j = 0; j < N; ++j)
          q_bound = std::max({q_bound, std::abs(config_.q_min(j)), std::abs(config_.q_max(j))});
        pose_.build(dynamics_, config_.fast_segment, detail::finger_mode_bound(config_), q_bound);
      } else {
        fast_.build(dynamics_, config_.fast_segment, detail::finger_mode_bound(config_), substep_);
      }
    }
    reset();
  }

  /// Back to the initial state (q = 0, zero stretch, at rest), the external
  /// torque of the configuration, no holds, no sensor faults, and the noise
  /// generator reseeded: a reset plant repeats its trace bit for bit.
  void reset() noexcept {
    for (double& v : y_) v = 0.0;
    for (int k = 0; k < kTendons; ++k) input_[kFirstVoltage + k] = 0.0;
    for (int j = 0; j < N; ++j) input_[kFirstExternalTorque + j] = config_.external_torque(j);
    held_.fill(false);
    sensors_.reset(config_.seed);
    state_ = State{};
    if (engine_) engine_->reset();
    sync_engine();
    update_derived();
    sensors_.refresh(config_.sensors, state_, 0.0);
  }

  /// Puts the actuators at x [m] at rest (zero velocity and current), the
  /// finger unchanged: with q = 0 this sets a preload f = k x. Non-finite
  /// entries are left unchanged.
  void set_actuator_position(const TendonVector& x) noexcept {
    for (int k = 0; k < kTendons; ++k) {
      if (std::isfinite(x(k))) y_[kFirstPosition + k] = x(k);
      y_[kFirstVelocity + k] = 0.0;
      y_[kFirstCurrent + k] = 0.0;
    }
    sync_engine();
    update_derived();
    sensors_.refresh(config_.sensors, state_, 0.0);
  }

  /// Sets the primary state from s: x, xdot, current, q, qdot and time (the
  /// derived fields of s are ignored and recomputed). Velocities of held
  /// actuators are set to zero; non-finite entries are left unchanged.
  void set_state(const State& s) noexcept {
    auto copy = [](double v, double& dst) {
      if (std::isfinite(v)) dst = v;
    };
    for (int k = 0; k < kTendons; ++k) {
      copy(s.x(k), y_[kFirstPosition + k]);
      copy(s.xdot(k), y_[kFirstVelocity + k]);
      copy(s.current(k), y_[kFirstCurrent + k]);
      if (held(k)) y_[kFirstVelocity + k] = 0.0;
    }
    for (int j = 0; j < N; ++j) {
      copy(s.q(j), y_[kFirstAngle + j]);
      copy(s.qdot(j), y_[kFirstAngleRate + j]);
    }
    if (std::isfinite(s.time)) state_.time = s.time;
    sync_engine();
    update_derived();
    sensors_.refresh(config_.sensors, state_, 0.0);
  }

  /// Locks (true) or frees actuators, as a brake on the motor shaft would:
  /// a held actuator stops at once and keeps its position whatever the
  /// tension; its winding still answers the voltage.
  void set_hold(const HoldMask& mask) noexcept {
    held_ = mask;
    for (int k = 0; k < kTendons; ++k)
      if (held(k)) y_[kFirstVelocity + k] = 0.0;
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
    for (int k = 0; k < kTendons; ++k) {
      double v = u(k);
      if (!std::isfinite(v)) {
        v = 0.0;
        ++state_.nonfinite_inputs;
      }
      const double vmax = dynamics_.actuator(k).rated_voltage;
      input_[kFirstVoltage + k] = v > vmax ? vmax : (v < -vmax ? -vmax : v);
    }
    bool any_held = false;
    for (bool b : held_) any_held = any_held || b;
    if (engine_) {
      step_engine(dt);
    } else if ((!fast_.built() && !pose_.built()) || any_held) {
      rk4_.span(dynamics_, input_, held_, substep_, dt, y_);
      ++state_.rk4_segments;
    } else if (pose_.built()) {
      pose_.step(dynamics_, rk4_, input_, held_, substep_, dt, y_, state_.exact_segments, state_.rk4_segments);
    } else {
      fast_.step(dynamics_, rk4_, input_, held_, substep_, dt, y_, state_.exact_segments, state_.rk4_segments);
    }
    state_.time += dt;
    ++state_.steps;
    update_derived();
    sensors_.refresh(config_.sensors, state_, dt);
  }

  /// The readings of the last step (or of the last reset / set_*).
  const Readings& sensors() const noexcept { return sensors_.readings(); }
  /// The true state after the last step.
  const State& state() const noexcept { return state_; }
  /// The configuration the plant was built with.
  const Config& config() const noexcept { return config_; }
  /// Largest internal integration sub-step actually used [s]: the smaller
  /// of PlantConfig::max_substep and stable_substep().
  double substep() const noexcept { return substep_; }
  /// The stability bound on the sub-step, 1 / lambda_bound [s], lambda_bound
  /// a bound on every eigenvalue of the linearised plant.
  double stable_substep() const noexcept { return stable_substep_; }

  /// Sets the external joint torque tau_e [N*m], held until changed
  /// (non-finite entries count as 0).
  void set_external_torque(const JointVector& tau_e) noexcept {
    for (int j = 0; j < N; ++j) {
      double& held_torque = input_[kFirstExternalTorque + j];
      if (std::isfinite(tau_e(j))) {
        held_torque = tau_e(j);
      } else {
        held_torque = 0.0;
        ++state_.nonfinite_inputs;
      }
      state_.external_torque(j) = held_torque;
    }
  }

  /// Makes sensor `index` of `channel` faulty from the next reading on (a
  /// stuck sensor repeats its present reading). False, and nothing changed,
  /// if index is out of range.
  bool set_sensor_fault(SensorChannel channel, int index, const SensorFault& fault) noexcept {
    return sensors_.set_fault(channel, index, fault);
  }
  /// Heals every sensor.
  void clear_sensor_faults() noexcept { sensors_.clear_faults(); }
  /// The fault of one sensor (a healthy one if index is out of range).
  SensorFault sensor_fault(SensorChannel channel, int index) const noexcept { return sensors_.fault(channel, index); }

  /// Energy stored in the plant [J]: magnetic (L i^2 / 2), kinetic of the
  /// motors and the finger, elastic of the taut tendons, the engaged joint
  /// limits and the surface. With u = 0 and no external torque it never
  /// increases. With another engine (PlantConfig::engine) it is this
  /// plant's formula on the engine's motion, which is not the energy of a
  /// model with other inertia (a serial chain).
  double energy() const noexcept { return dynamics_.energy(y_); }

 private:
  using Dynamics = detail::PlantDynamics<N>;
  static constexpr int kFirstCurrent = Dynamics::kFirstCurrent;
  static constexpr int kFirstPosition = Dynamics::kFirstPosition;
  static constexpr int kFirstVelocity = Dynamics::kFirstVelocity;
  static constexpr int kFirstAngle = Dynamics::kFirstAngle;
  static constexpr int kFirstAngleRate = Dynamics::kFirstAngleRate;
  static constexpr int kFirstVoltage = Dynamics::kFirstVoltage;
  static constexpr int kFirstExternalTorque = Dynamics::kFirstExternalTorque;

  static const Config& validated(const Config& config) {
    const std::string why = validate(config);
    if (!why.empty()) throw std::invalid_argument("tendon::sim::Plant: " + why);
    return config;
  }

  bool held(int k) const noexcept { return held_[static_cast<std::size_t>(k)]; }

  // The engine's motion to and from y.
  void sync_engine() noexcept {
    if (!engine_) return;
    for (int k = 0; k < kTendons; ++k) {
      motion_.x(k) = y_[kFirstPosition + k];
      motion_.xdot(k) = y_[kFirstVelocity + k];
      motion_.current(k) = y_[kFirstCurrent + k];
    }
    for (int j = 0; j < N; ++j) {
      motion_.q(j) = y_[kFirstAngle + j];
      motion_.qdot(j) = y_[kFirstAngleRate + j];
    }
    engine_->set(motion_);
  }
  void step_engine(double dt) noexcept {
    TendonVector u;
    JointVector tau_e;
    for (int k = 0; k < kTendons; ++k) u(k) = input_[kFirstVoltage + k];
    for (int j = 0; j < N; ++j) tau_e(j) = input_[kFirstExternalTorque + j];
    engine_->step(u, tau_e, held_, dt, motion_);
    for (int k = 0; k < kTendons; ++k) {
      y_[kFirstPosition + k] = motion_.x(k);
      y_[kFirstVelocity + k] = motion_.xdot(k);
      y_[kFirstCurrent + k] = motion_.current(k);
    }
    for (int j = 0; j < N; ++j) {
      y_[kFirstAngle + j] = motion_.q(j);
      y_[kFirstAngleRate + j] = motion_.qdot(j);
    }
  }

  // The derived fields of state_ from y_ and the inputs.
  void update_derived() noexcept {
    double contact[detail::array_size(N)];
    for (int j = 0; j < N; ++j) {
      state_.q(j) = y_[kFirstAngle + j];
      state_.qdot(j) = y_[kFirstAngleRate + j];
      state_.external_torque(j) = input_[kFirstExternalTorque + j];
      state_.tendon_torque(j) = 0.0;
      contact[j] = 0.0;
    }
    // An engine with tendons of its own geometry (PlantEngine::geometry)
    // gives their stretch and moment arms; else the plant's model.
    TendonVector stretch, rate;
    Eigen::Matrix<double, N, N + 1> arms;
    const bool own = engine_ && engine_->geometry(stretch, rate, arms);
    for (int k = 0; k < kTendons; ++k) {
      state_.x(k) = y_[kFirstPosition + k];
      state_.xdot(k) = y_[kFirstVelocity + k];
      state_.current(k) = y_[kFirstCurrent + k];
      state_.voltage(k) = input_[kFirstVoltage + k];
      state_.stretch(k) = own ? stretch(k) : dynamics_.stretch(y_, k);
      state_.finger_tension(k) = dynamics_.tension(k, state_.stretch(k), own ? rate(k) : dynamics_.stretch_rate(y_, k));
      state_.tension(k) = dynamics_.any_sheath_friction() ? state_.finger_tension(k) * dynamics_.sheath_factor(y_, k)
                                                          : state_.finger_tension(k);
      for (int j = 0; j < N; ++j)
        state_.tendon_torque(j) += (own ? arms(j, k) : dynamics_.moment_arm(y_, k, j)) * state_.finger_tension(k);
      state_.current_limited[static_cast<std::size_t>(k)] =
          std::abs(y_[kFirstCurrent + k]) >= dynamics_.actuator(k).current_limit;
    }
    state_.surface_force = dynamics_.add_contact(y_, contact);
    for (int j = 0; j < N; ++j) state_.contact_torque(j) = contact[j];
  }

  Config config_;
  Dynamics dynamics_;
  double substep_ = 0.0;
  double stable_substep_ = 0.0;
  double y_[detail::array_size(Dynamics::kStateSize)] = {};  // the state (PlantDynamics' layout)
  double input_[detail::array_size(Dynamics::kInputSize)] =
      {};  // held over a step: saturated voltages, external torques
  HoldMask held_{};
  detail::RungeKutta4<N> rk4_;
  detail::ExactSegments<N> fast_;  // built only for the fast integrator on constant arms
  detail::PoseSegments<N> pose_;   // and on arms that change with the pose
  detail::EngineHandle<N> engine_;
  typename PlantEngine<N>::Motion motion_;
  detail::SensorModel<N> sensors_;
  State state_;
};

}  // namespace tendon::sim
