#pragma once
/// \file
/// Types shared by the tendon-space (20)(21) and joint-space (30) torque
/// controllers: gains, sensor input, reference, output and statuses, and the
/// per-tick logic both laws share (input checks, the stiffness law (22)
/// with an optional limited-range integrator, saturation, the fault hold).

#include <Eigen/Core>
#include <cmath>

#include "tendon/detail/numeric.hpp"
#include "tendon/stiffness_law.hpp"
#include "tendon/tension_distribution.hpp"

namespace tendon {

/// How the desired joint torque of a tick is formed.
enum class ControlMode {
  stiffness,  ///< tau_d = -K (q - q_d) (22), plus the integrator when enabled
  torque,     ///< tau_d given directly
};

/// Outcome of one controller tick.
enum class ControlStatus {
  ok,               ///< command computed, torque met in full (alpha = 1)
  scaled,           ///< command computed, the TDA scaled the torque (alpha < 1)
  capped,           ///< command computed, the paper TDA hit its iteration cap: the law drives to its last iterate clamped into [f_min, f_max]
  sensor_fault,     ///< a reading was not finite or out of range (or the gains overflowed on it): fault hold (see ControllerGains::fault_decay_time)
  reference_fault,  ///< the reference was not finite, or q_d beyond the angle-reading range: fault hold; or the TDA refused tau_d (invalid_input): the law drives to the preload
};

/// Why a controller configuration was refused.
enum class ControllerConfigStatus {
  ok,
  not_finite,         ///< a gain or setting is NaN or infinite
  negative_gain,      ///< kp, kp_internal, kd, stiffness or ki below zero
  bad_voltage_limit,  ///< u_max <= 0
  bad_period,         ///< dt <= 0
  bad_fault_limits,   ///< reading limits or the fault decay time <= 0, or integrator limit < 0
};

constexpr const char* to_string(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::stiffness: return "stiffness";
    case ControlMode::torque: return "torque";
  }
  return "unknown";
}

constexpr const char* to_string(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::ok: return "ok";
    case ControlStatus::scaled: return "scaled";
    case ControlStatus::capped: return "capped";
    case ControlStatus::sensor_fault: return "sensor_fault";
    case ControlStatus::reference_fault: return "reference_fault";
  }
  return "unknown";
}

constexpr const char* to_string(ControllerConfigStatus s) noexcept {
  switch (s) {
    case ControllerConfigStatus::ok: return "ok";
    case ControllerConfigStatus::not_finite: return "not_finite";
    case ControllerConfigStatus::negative_gain: return "negative_gain";
    case ControllerConfigStatus::bad_voltage_limit: return "bad_voltage_limit";
    case ControllerConfigStatus::bad_period: return "bad_period";
    case ControllerConfigStatus::bad_fault_limits: return "bad_fault_limits";
  }
  return "unknown";
}

/// Gains and settings of a torque controller. The units of kp differ
/// between the laws because (21) acts on tensions and (30) on P f.
template <int N, class Scalar = double>
struct ControllerGains {
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  /// Torque-loop gain: tendon space (21) [V/N]; joint space (30), joint
  /// rows of K_p [V/(N·m^2)] (it multiplies R^T (tau - tau_d)).
  Scalar kp = Scalar(0);
  /// Joint space only: internal-tension gain k_pi of K_p (30) [V/N].
  Scalar kp_internal = Scalar(0);
  /// Damping on the actuator velocity, (21) and (30) [V·s/m].
  Scalar kd = Scalar(0);
  /// Diagonal of the joint stiffness K of (22) [N·m/rad].
  JointVector stiffness = JointVector::Zero();
  /// Rated motor voltage: every command is clamped to [-u_max, u_max] [V].
  Scalar u_max = Scalar(0);
  /// Controller period [s] (the integrator and the fault hold use it).
  Scalar dt = Scalar(0.001);
  /// Integral gain of the limited-range integrator on q_d - q [N·m/(rad·s)];
  /// 0 (the default) turns it off.
  Scalar ki = Scalar(0);
  /// Bound on each joint's integral torque [N·m].
  Scalar integrator_limit = Scalar(0);
  /// Tension readings outside [-max, max] count as a sensor fault [N].
  Scalar max_tension_reading = Scalar(1000);
  /// Actuator velocity readings outside [-max, max] count as a fault [m/s].
  Scalar max_velocity_reading = Scalar(10);
  /// Joint angle readings outside [-max, max] count as a sensor fault, and
  /// a reference q_d outside it as a reference fault [rad].
  Scalar max_angle_reading = Scalar(10);
  /// Time constant of the fault hold [s]. What a faulty tick does:
  /// - one load cell bad (not finite or beyond max_tension_reading), in
  ///   stiffness mode with sane angles and reference: the law runs in full
  ///   on that load cell's last good reading (the stiffness law's position
  ///   feedback closes the loop around the actuator that lost its tension
  ///   feedback);
  /// - every load cell sane, but a velocity or angle reading or the
  ///   reference bad: the torque request decays from its last good value
  ///   towards zero with this time constant, so the TDA asks for the
  ///   zero-torque preload, and the tension loop runs on (a bad velocity
  ///   reading counts as zero);
  /// - otherwise (two or more load cells bad; a load cell and an angle or
  ///   the reference bad; a load cell bad in torque mode), with the
  ///   velocity readings sane and lock_gain > 0: the actuators are locked
  ///   where they were at the first such tick (see lock_gain);
  /// - otherwise (also any fault before the first sane tick): the last
  ///   command decays towards zero volts with this time constant.
  /// The integrator is frozen on faulty ticks; the law resumes on the first
  /// sane tick.
  Scalar fault_decay_time = Scalar(0.02);
  /// Position gain of the actuator lock [V/m]: when the tension loop cannot
  /// run (two load cells lost, say) each actuator is held where it was at
  /// the first such tick, u_i = u0_i - lock_gain dx_i - kd xdot_i, with u0
  /// the last good command and dx_i the actuator displacement since then,
  /// integrated from the velocity readings. Holding the actuators holds
  /// the tendon lengths and so, roughly, the tensions, instead of letting
  /// the preload back-drive the motors. With kd = G(0)^-1 (the usual
  /// choice), lock_gain = kd w puts the slow pole of the locked motor near
  /// w for w well below the motor's mechanical pole. 0 (the default)
  /// turns the lock off: the command then decays to zero volts.
  Scalar lock_gain = Scalar(0);
  /// Slack guard [V/N]: a tendon whose tension reading is below f_min gets
  /// slack_guard_gain (f_min - f_i) more pull on top of the law. It acts
  /// only while a tension is below the limit the TDA keeps every request
  /// above, so it leaves the law's steady state and its analysis alone and
  /// answers a sudden unloading (an impact) harder than the linear law at
  /// its gains can. 0 (the default) is the paper's law as written.
  Scalar slack_guard_gain = Scalar(0);
};

/// Sensor readings of one tick.
template <int N, class Scalar = double>
struct ControllerInput {
  Eigen::Matrix<Scalar, N + 1, 1> tension = Eigen::Matrix<Scalar, N + 1, 1>::Zero();            ///< f [N]
  Eigen::Matrix<Scalar, N + 1, 1> actuator_velocity = Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< xdot [m/s]
  Eigen::Matrix<Scalar, N, 1> joint_angle = Eigen::Matrix<Scalar, N, 1>::Zero();                ///< q [rad]
};

/// Reference of one tick.
template <int N, class Scalar = double>
struct ControllerReference {
  ControlMode mode = ControlMode::stiffness;
  Eigen::Matrix<Scalar, N, 1> q_d = Eigen::Matrix<Scalar, N, 1>::Zero();    ///< stiffness mode [rad]
  Eigen::Matrix<Scalar, N, 1> tau_d = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< torque mode [N·m]
};

/// Everything one tick produces.
template <int N, class Scalar = double>
struct ControllerOutput {
  Eigen::Matrix<Scalar, N + 1, 1> u = Eigen::Matrix<Scalar, N + 1, 1>::Zero();    ///< motor voltages [V]
  Eigen::Matrix<Scalar, N + 1, 1> f_d = Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< desired tensions [N], within [f_min, f_max] (a capped paper iterate clamped)
  Eigen::Matrix<Scalar, N, 1> tau_d = Eigen::Matrix<Scalar, N, 1>::Zero();        ///< requested torque before the TDA [N·m]
  TdaResult<N, Scalar> tda{};          ///< the TDA's solution for tau_d
  int saturated = 0;                   ///< commands clamped at u_max this tick
  ControlStatus status = ControlStatus::ok;
};

namespace detail {

/// State and logic shared by both laws. Not part of the public API.
template <int N, class Scalar>
class ControllerCore {
 public:
  using Gains = ControllerGains<N, Scalar>;
  using Input = ControllerInput<N, Scalar>;
  using Reference = ControllerReference<N, Scalar>;
  using Output = ControllerOutput<N, Scalar>;
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;

  static ControllerConfigStatus check(const Gains& g) noexcept {
    const Scalar scalars[] = {g.kp, g.kp_internal, g.kd, g.u_max, g.dt, g.ki, g.integrator_limit,
                              g.max_tension_reading, g.max_velocity_reading, g.max_angle_reading,
                              g.fault_decay_time, g.lock_gain, g.slack_guard_gain};
    for (Scalar s : scalars)
      if (!std::isfinite(s)) return ControllerConfigStatus::not_finite;
    if (!all_finite(g.stiffness)) return ControllerConfigStatus::not_finite;
    if (g.kp < Scalar(0) || g.kp_internal < Scalar(0) || g.kd < Scalar(0) || g.ki < Scalar(0) ||
        g.lock_gain < Scalar(0) || g.slack_guard_gain < Scalar(0) || g.stiffness.minCoeff() < Scalar(0))
      return ControllerConfigStatus::negative_gain;
    if (!(g.u_max > Scalar(0))) return ControllerConfigStatus::bad_voltage_limit;
    if (!(g.dt > Scalar(0))) return ControllerConfigStatus::bad_period;
    if (!(g.max_tension_reading > Scalar(0)) || !(g.max_velocity_reading > Scalar(0)) ||
        !(g.max_angle_reading > Scalar(0)) || !(g.fault_decay_time > Scalar(0)) ||
        g.integrator_limit < Scalar(0))
      return ControllerConfigStatus::bad_fault_limits;
    return ControllerConfigStatus::ok;
  }

  explicit ControllerCore(const Gains& g) noexcept
      : gains_(g), hold_decay_(std::exp(-g.dt / g.fault_decay_time)) {}

  const Gains& gains() const noexcept { return gains_; }

  void reset() noexcept {
    integral_.setZero();
    last_u_.setZero();
    last_tau_d_.setZero();
    last_tension_.setZero();
    locked_ = false;
    primed_ = false;
  }

  /// How a tick runs, decided by accept().
  enum class Tick {
    normal,       ///< readings and reference sane: the law as written
    stale,        ///< a load cell is bad: the whole law (with (22)) on its last good reading
    preload,      ///< the load cells are sane, something else is not: tau_d decays to zero, the tension loop runs
    held,         ///< the tension loop cannot run: out already holds the decaying last command
  };

  /// At most this many load cells may be replaced by their last good
  /// reading at once; more, and the tick holds. (Measured on the R2 finger:
  /// with one stale load cell the law keeps every tendon taut whenever the
  /// fault strikes; with two it let a tendon go slack for about a second
  /// when the fault struck during a fast motion. docs/faults.md.)
  static constexpr int kMaxStale = 1;

  /// Checks the readings and the reference, writes into `use` the readings
  /// the law is to use, and decides how the tick runs (see Tick and
  /// ControllerGains::fault_decay_time). A tension reading that is not
  /// finite or beyond max_tension_reading is replaced by the last good
  /// reading of that load cell; a bad velocity reading by zero (a stale
  /// velocity would act as a constant voltage offset).
  Tick accept(const Input& in, const Reference& ref, Input& use, Output& out) noexcept {
    use = in;
    int bad_tensions = 0;
    for (int i = 0; i < N + 1; ++i) {
      if (within(in.tension(i), gains_.max_tension_reading)) {
        last_tension_(i) = in.tension(i);
      } else {
        use.tension(i) = last_tension_(i);
        ++bad_tensions;
      }
    }
    bool bad_velocity = false;
    for (int i = 0; i < N + 1; ++i) {
      if (!within(in.actuator_velocity(i), gains_.max_velocity_reading)) {
        use.actuator_velocity(i) = Scalar(0);
        bad_velocity = true;
      }
    }
    bool bad_angle = false;
    for (int j = 0; j < N; ++j) {
      if (!within(in.joint_angle(j), gains_.max_angle_reading)) {
        use.joint_angle(j) = Scalar(0);
        bad_angle = true;
      }
    }
    // A reference angle beyond the angle-reading range is refused like a
    // non-finite one: far enough out, -K (q - q_d) overflows to infinity,
    // and the law would then form 0 * inf = NaN.
    bool ref_ok = true;
    if (ref.mode == ControlMode::stiffness) {
      for (int j = 0; j < N; ++j) ref_ok = ref_ok && within(ref.q_d(j), gains_.max_angle_reading);
    } else {
      ref_ok = all_finite(ref.tau_d);
    }
    const bool sane = bad_tensions == 0 && !bad_velocity && !bad_angle;
    if (sane && ref_ok) {
      primed_ = true;
      locked_ = false;
      return Tick::normal;
    }
    fault_status_ = sane ? ControlStatus::reference_fault : ControlStatus::sensor_fault;
    if (primed_ && bad_tensions == 0) {
      locked_ = false;  // a later lock starts afresh: dx was not integrated meanwhile
      return Tick::preload;
    }
    // A stale load cell leaves its actuator without tension feedback; the
    // stiffness law's position feedback (through the finger) still closes
    // the loop around it, so the law must keep running in full: this needs
    // sane angles, a sane reference and stiffness mode.
    if (primed_ && bad_tensions <= kMaxStale && !bad_angle && ref_ok && ref.mode == ControlMode::stiffness) {
      locked_ = false;
      return Tick::stale;
    }
    if (primed_ && !bad_velocity && gains_.lock_gain > Scalar(0)) {
      lock(in, out);
      return Tick::held;
    }
    locked_ = false;
    hold(out, fault_status_);
    return Tick::held;
  }

  /// tau_d of the tick: the stiffness law (22) with the integrator, or the
  /// reference torque; on a preload tick the last request, decayed.
  JointVector desired_torque(const Input& in, const Reference& ref, Tick tick) noexcept {
    if (tick == Tick::preload) {
      last_tau_d_ *= hold_decay_;
      return last_tau_d_;
    }
    const JointVector tau = ref.mode == ControlMode::torque
                                ? JointVector(ref.tau_d)
                                : JointVector(stiffness_torque<N, Scalar>(gains_.stiffness, in.joint_angle, ref.q_d) +
                                              integral_);
    if (all_finite(tau)) last_tau_d_ = tau;
    return tau;
  }

  /// The tensions the law asks for: the TDA's f, which meets the limits
  /// except for a capped paper iterate; that one is clamped into them, so
  /// that no tick ever requests a tension outside [f_min, f_max].
  static Eigen::Matrix<Scalar, N + 1, 1> requested_tensions(const TdaResult<N, Scalar>& r,
                                                            const TensionLimits<Scalar>& limits) noexcept {
    if (r.status != SolveStatus::capped) return r.f;
    return r.f.cwiseMax(limits.f_min).cwiseMin(limits.f_max);
  }

  /// Adds the slack guard (ControllerGains::slack_guard_gain) to u for
  /// every tendon whose tension reading (as used) is below f_min.
  void guard(const Input& in, Scalar f_min, Output& out) const noexcept {
    if (!(gains_.slack_guard_gain > Scalar(0))) return;
    for (int i = 0; i < N + 1; ++i)
      out.u(i) += gains_.slack_guard_gain * std::max(Scalar(0), f_min - in.tension(i));
  }

  /// Clamps u to the rated voltage, records it as the last good command,
  /// advances the integrator (on normal ticks only, and only while neither
  /// the voltage nor the TDA saturates, so it cannot wind up), and sets the
  /// status.
  void finish(const Input& in, const Reference& ref, Output& out, Tick tick) noexcept {
    // Accepted readings and references keep every term finite for sane
    // gains; gains so large that gain * reading overflows (~1e300 in
    // double, ~1e30 in float) would still give inf - inf = NaN. Such a
    // command is never sent: the tick holds as for a sensor fault.
    if (!all_finite(out.u)) {
      hold(out, tick != Tick::normal ? fault_status_
                                       : (all_finite(out.tau_d) ? ControlStatus::sensor_fault
                                                                : ControlStatus::reference_fault));
      return;
    }
    int clamped = 0;
    for (int i = 0; i < N + 1; ++i) {
      if (out.u(i) > gains_.u_max) {
        out.u(i) = gains_.u_max;
        ++clamped;
      } else if (out.u(i) < -gains_.u_max) {
        out.u(i) = -gains_.u_max;
        ++clamped;
      }
    }
    out.saturated = clamped;
    last_u_ = out.u;
    if (tick != Tick::normal) {
      out.status = fault_status_;
      return;
    }
    switch (out.tda.status) {
      case SolveStatus::ok: out.status = ControlStatus::ok; break;
      case SolveStatus::scaled: out.status = ControlStatus::scaled; break;
      case SolveStatus::capped: out.status = ControlStatus::capped; break;
      case SolveStatus::invalid_input: out.status = ControlStatus::reference_fault; break;
    }
    if (ref.mode == ControlMode::stiffness && gains_.ki > Scalar(0) && clamped == 0 &&
        out.tda.status == SolveStatus::ok) {
      integral_ += gains_.ki * gains_.dt * (ref.q_d - in.joint_angle);
      const Scalar lim = gains_.integrator_limit;
      integral_ = integral_.cwiseMax(-lim).cwiseMin(lim);
    }
  }

 private:
  // Full hold: the last command decays towards zero volts, which lets the
  // actuators settle instead of driving on stale or bad data.
  void hold(Output& out, ControlStatus status) noexcept {
    last_u_ *= hold_decay_;
    out.u = last_u_;
    out.saturated = 0;
    out.status = status;
  }

  // Actuator lock (see ControllerGains::lock_gain): a position loop on the
  // displacement since the lock began, integrated from the (sane) velocity
  // readings, around the last good command.
  void lock(const Input& in, Output& out) noexcept {
    if (!locked_) {
      locked_ = true;
      lock_u0_ = last_u_;
      lock_dx_.setZero();
    }
    lock_dx_ += gains_.dt * in.actuator_velocity;
    TendonVector u = lock_u0_ - gains_.lock_gain * lock_dx_ - gains_.kd * in.actuator_velocity;
    // Finite by the accepted readings and gains unless gain * reading
    // overflows; then release instead.
    if (!all_finite(u)) u = last_u_ * hold_decay_;
    out.u = u.cwiseMax(-gains_.u_max).cwiseMin(gains_.u_max);
    last_u_ = out.u;
    out.saturated = 0;
    out.status = fault_status_;
  }

  static bool within(Scalar v, Scalar limit) noexcept { return std::abs(v) <= limit; }  // false for NaN too

  Gains gains_;
  Scalar hold_decay_;
  JointVector integral_ = JointVector::Zero();
  TendonVector last_u_ = TendonVector::Zero();
  JointVector last_tau_d_ = JointVector::Zero();
  TendonVector last_tension_ = TendonVector::Zero();
  TendonVector lock_u0_ = TendonVector::Zero();
  TendonVector lock_dx_ = TendonVector::Zero();
  ControlStatus fault_status_ = ControlStatus::sensor_fault;
  bool locked_ = false;
  bool primed_ = false;
};

}  // namespace detail
}  // namespace tendon
