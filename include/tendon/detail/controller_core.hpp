#pragma once
/// \file
/// The per-tick logic both control laws share (internal): input checks, the
/// stiffness law (22) with its integrator, the fault hold, the actuator
/// lock, the slack guard and the voltage clamp. The behaviour of each fault
/// hold and why: docs/faults.md.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "tendon/controller_types.hpp"
#include "tendon/detail/numeric.hpp"
#include "tendon/status.hpp"
#include "tendon/stiffness_law.hpp"
#include "tendon/tda_types.hpp"
#include "tendon/tendon_map.hpp"

namespace tendon::detail {

/// State of a controller between ticks, and the steps of a tick. Each step
/// takes the controller's configuration (a ControllerConfig of any law's
/// Gains), which it reads but does not keep.
template <int N, class Scalar>
class ControllerCore {
 public:
  using JointVector = Eigen::Matrix<Scalar, N, 1>;
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;
  template <class Gains>
  using Config = ControllerConfig<Gains, N, Scalar>;
  using Input = ControllerInput<N, Scalar>;
  using Reference = ControllerReference<N, Scalar>;
  using Output = ControllerOutput<N, Scalar>;

  template <class Gains>
  explicit ControllerCore(const Config<Gains>& c) noexcept
      : hold_decay_(std::exp(-c.dt / c.safety.fault_decay_time)),
        step_(c.dt),
        decay_(hold_decay_),
        responds_(c.stiffness.response_pole.maxCoeff() > Scalar(0)),
        sheath_(c.sheath.friction.maxCoeff() > Scalar(0)) {}

  /// A measured interval counts for at most this many periods (1 s at
  /// 1 kHz): the integrator's step and the lock's displacement stay bounded.
  static constexpr int kMaxIntervalPeriods = 1000;

  void reset() noexcept {
    integral_.setZero();
    tension_integral_.setZero();
    modelled_ = false;
    last_u_.setZero();
    last_tau_d_.setZero();
    last_tension_.setZero();
    locked_ = false;
    primed_ = false;
  }

  /// How a tick runs, decided by accept().
  enum class Tick {
    normal,   ///< readings and reference sane: the law as written
    stale,    ///< one load cell bad: the whole law (with (22)) on its last good reading
    preload,  ///< the load cells sane, something else not: tau_d decays to zero, the tension loop runs
    held,     ///< the tension loop cannot run: u already holds the lock or the decaying last command
  };

  /// At most this many load cells may run on their last good reading at
  /// once; more, and the tick holds (docs/faults.md).
  static constexpr int kMaxStale = 1;

  /// Checks the readings and the reference, writes into `use` the readings
  /// the law is to use (a bad tension replaced by its last good value, a bad
  /// velocity by zero), and decides how the tick runs. On a held tick it
  /// also writes out.u (the lock, or the decaying last command).
  template <class Gains>
  Tick accept(const Config<Gains>& c, const Input& in, const Reference& ref, Input& use, Output& out) noexcept {
    const auto& s = c.safety;
    // This tick's period: the measured interval if it is one, else dt.
    // NaN, 0 and negative give dt; +inf and any other long gap the cap.
    step_ = in.interval > Scalar(0) ? std::min(in.interval, Scalar(kMaxIntervalPeriods) * c.dt) : c.dt;
    decay_ = step_ == c.dt ? hold_decay_ : std::exp(-step_ / s.fault_decay_time);
    use = in;
    int bad_tensions = 0;
    for (int i = 0; i < N + 1; ++i) {
      if (within(in.tension(i), s.max_tension_reading)) {
        last_tension_(i) = in.tension(i);
      } else {
        use.tension(i) = last_tension_(i);
        ++bad_tensions;
      }
    }
    bool bad_velocity = false;
    for (int i = 0; i < N + 1; ++i) {
      if (!within(in.actuator_velocity(i), s.max_velocity_reading)) {
        use.actuator_velocity(i) = Scalar(0);
        bad_velocity = true;
      }
    }
    bool bad_angle = false;
    for (int j = 0; j < N; ++j) {
      if (!within(in.joint_angle(j), s.max_angle_reading)) {
        use.joint_angle(j) = Scalar(0);
        bad_angle = true;
      }
    }
    // A q_d beyond the angle-reading range is refused like a non-finite
    // one: far out, -K (q - q_d) overflows and the law would form 0 * inf.
    bool ref_ok = true;
    if (ref.mode == ControlMode::stiffness) {
      for (int j = 0; j < N; ++j) ref_ok = ref_ok && within(ref.q_d(j), s.max_angle_reading);
    } else {
      ref_ok = all_finite(ref.tau_d);
    }
    ref_ok = ref_ok && ref.internal_tension >= Scalar(0) && ref.internal_tension <= s.max_tension_reading;
    const bool sane = bad_tensions == 0 && !bad_velocity && !bad_angle;
    if (sane && ref_ok) {
      primed_ = true;
      locked_ = false;
      return Tick::normal;
    }
    modelled_ = false;  // after a fault the designed response restarts from the pose reached
    fault_status_ = sane ? ControlStatus::reference_fault : ControlStatus::sensor_fault;
    if (primed_ && bad_tensions == 0) {
      locked_ = false;  // a later lock starts afresh: dx was not integrated meanwhile
      return Tick::preload;
    }
    // A stale load cell leaves its actuator without tension feedback; the
    // stiffness law's position feedback still closes the loop around it,
    // which needs sane angles, a sane reference and stiffness mode.
    if (primed_ && bad_tensions <= kMaxStale && !bad_angle && ref_ok && ref.mode == ControlMode::stiffness) {
      locked_ = false;
      return Tick::stale;
    }
    out.saturated = 0;
    if (primed_ && !bad_velocity && s.lock_gain > Scalar(0)) {
      lock(c, in, out.u);
      return Tick::held;
    }
    locked_ = false;
    hold(out.u);
    return Tick::held;
  }

  /// A tick held from outside the readings' checks (the map at the pose
  /// refused): the decaying last command, with `status`.
  ControlStatus hold_tick(ControlStatus status, Output& out) noexcept {
    out.saturated = 0;
    modelled_ = false;
    locked_ = false;
    hold(out.u);
    fault_status_ = status;
    return status;
  }

  /// Whether a reading lies within +-limit (false for NaN too).
  static bool within(Scalar v, Scalar limit) noexcept { return std::abs(v) <= limit; }

  /// The status of a tick that accept() did not pass as normal.
  ControlStatus fault_status() const noexcept { return fault_status_; }

  /// tau_d of the tick: (22) with the integrator, or the reference torque;
  /// on a preload tick the last request, decayed.
  template <class Gains>
  JointVector desired_torque(const Config<Gains>& c, const Input& in, const Reference& ref, Tick tick) noexcept {
    if (tick == Tick::preload) {
      last_tau_d_ *= decay_;
      return last_tau_d_;
    }
    JointVector tau;
    if (ref.mode == ControlMode::torque) {
      tau = ref.tau_d;
      modelled_ = false;  // back in stiffness mode, the designed response restarts from the pose
    } else {
      tau = stiffness_torque<N, Scalar>(c.stiffness.k, in.joint_angle, ref.q_d) + integral_;
    }
    if (all_finite(tau)) last_tau_d_ = tau;
    return tau;
  }

  /// The sheath's correction of a normal stiffness-mode tick's tension
  /// readings (SheathSettings): f_i e^(-mu_i s_i), s_i the direction tendon
  /// i must move to take out q_d - q on moment arms R, or the way its
  /// actuator moves while it reads faster than slide_velocity. A tendon
  /// without friction, or with no moment arm, keeps its reading; without
  /// friction on any tendon (the default) the tick pays one test.
  template <class Gains, class RMatrix>
  void correct_sheath(const Config<Gains>& c, const RMatrix& R, const Reference& ref, Tick tick,
                      Input& in) const noexcept {
    if (!sheath_ || tick != Tick::normal || ref.mode != ControlMode::stiffness) return;
    const SheathSettings<N, Scalar>& sh = c.sheath;
    for (int i = 0; i < N + 1; ++i) {
      if (!(sh.friction(i) > Scalar(0))) continue;
      Scalar travel = Scalar(0), scale = Scalar(0);
      for (int j = 0; j < N; ++j) {
        travel += R(j, i) * (ref.q_d(j) - in.joint_angle(j));
        scale += std::abs(R(j, i));
      }
      scale *= sh.direction_band;
      if (!(scale > Scalar(0))) continue;
      Scalar s = std::min(Scalar(1), std::max(Scalar(-1), travel / scale));
      const Scalar v = in.actuator_velocity(i);
      if (sh.slide_velocity > Scalar(0) && std::abs(v) > sh.slide_velocity) s = v > Scalar(0) ? Scalar(1) : Scalar(-1);
      in.tension(i) *= std::exp(-sh.friction(i) * s);
    }
  }

  /// The tensions the law asks for: the TDA's f, with a capped paper
  /// iterate clamped into [f_min, f_max], so no tick requests a tension
  /// outside them.
  static TendonVector requested_tensions(const TdaResult<N, Scalar>& r, SolveStatus s,
                                         const TensionLimits<Scalar>& limits) noexcept {
    if (s != SolveStatus::capped) return r.f;
    return r.f.cwiseMax(limits.f_min).cwiseMin(limits.f_max);
  }

  /// Adds the damping -k_d xdot and the slack guard to out.u, limits it to
  /// the rated voltage (scaled or clamped, SafetySettings::saturation), records it as the last good command, advances
  /// the integrator (on normal ticks, while neither the voltage nor the TDA saturates, so it cannot wind up) and
  /// returns the status of the tick.
  template <class Gains>
  ControlStatus finish(const Config<Gains>& c, const Input& in, const Reference& ref, Scalar f_min, SolveStatus solve,
                       Tick tick, Output& out) noexcept {
    const auto& s = c.safety;
    out.u -= c.gains.kd * in.actuator_velocity;
    // The tension loop (TensionLoopSettings): r_ff f_d and the integral of
    // f_d - f so far; both zero when off.
    if (c.tension.feedforward > Scalar(0)) out.u += c.tension.feedforward * out.f_d;
    if (c.tension.ki > Scalar(0)) out.u += tension_integral_;
    if (s.slack_guard_gain > Scalar(0)) {
      for (int i = 0; i < N + 1; ++i) out.u(i) += s.slack_guard_gain * std::max(Scalar(0), f_min - in.tension(i));
    }
    out.saturated = 0;
    // Gains so large that gain * reading overflows would give inf - inf:
    // such a command is never sent, the tick holds as for a sensor fault.
    if (!all_finite(out.u)) {
      hold(out.u);
      if (tick != Tick::normal) return fault_status_;
      return all_finite(out.tau_d) ? ControlStatus::sensor_fault : ControlStatus::reference_fault;
    }
    const bool scale = s.saturation != Saturation::clamp;
    bool limited[static_cast<std::size_t>(N) + 1] = {};
    if (scale && s.drive_limit > Scalar(0)) {
      // The largest c <= 1 with |c u_i - e_i| <= drive_limit for every
      // motor that drives, e = back_emf * xdot (docs/api.md, "Saturation");
      // a motor that even c = 0 leaves beyond the limit takes no part.
      Scalar factor = Scalar(1);
      for (int i = 0; i < N + 1; ++i) {
        const Scalar e = s.back_emf * in.actuator_velocity(i);
        const Scalar u = out.u(i);
        Scalar room = Scalar(1);
        if (u > Scalar(0) && u - e > s.drive_limit) room = (s.drive_limit + e) / u;
        if (u < Scalar(0) && e - u > s.drive_limit) room = (s.drive_limit - e) / -u;
        if (room < Scalar(1)) limited[i] = true;
        if (room > Scalar(0)) factor = std::min(factor, room);
      }
      if (factor < Scalar(1)) out.u *= factor;
    }
    limit(out.u, s.u_max, scale, limited);
    for (int i = 0; i < N + 1; ++i) out.saturated += limited[i] ? 1 : 0;
    last_u_ = out.u;
    if (tick != Tick::normal) return fault_status_;
    if (ref.mode == ControlMode::stiffness && c.stiffness.ki > Scalar(0)) {
      // The designed response advances on every normal tick (it depends on
      // q_d alone); the integral only while nothing saturates. step_ (q_d -
      // q) first: finite, so a huge k_i gives inf (clamped below), never inf * 0.
      const JointVector e = integrated_error(c.stiffness, in.joint_angle, ref.q_d);
      if (out.saturated == 0 && solve == SolveStatus::ok) {
        integral_ += c.stiffness.ki * (step_ * e);
        const Scalar lim = c.stiffness.integrator_limit;
        integral_ = integral_.cwiseMax(-lim).cwiseMin(lim);
      }
    }
    if (c.tension.ki > Scalar(0) && out.saturated == 0 && solve == SolveStatus::ok) {
      const Scalar lim = c.tension.integral_limit;
      tension_integral_ += c.tension.ki * (step_ * (out.f_d - in.tension));
      tension_integral_ = tension_integral_.cwiseMax(-lim).cwiseMin(lim);
    }
    switch (solve) {
      case SolveStatus::ok: return ControlStatus::ok;
      case SolveStatus::scaled: return ControlStatus::scaled;
      case SolveStatus::capped: return ControlStatus::capped;
      case SolveStatus::invalid_input: break;
    }
    return ControlStatus::reference_fault;
  }

 private:
  // What the stiffness integrator integrates: per joint q_d - q, or, where
  // the joint's response pole is set, q_m - q with q_m the designed
  // first-order response to q_d (backward Euler: stable at any step, no
  // exp), started at the measured pose.
  JointVector integrated_error(const StiffnessSettings<N, Scalar>& s, const JointVector& q,
                               const JointVector& q_d) noexcept {
    if (!responds_) return q_d - q;
    if (!modelled_) {
      response_ = q;
      modelled_ = true;
    }
    JointVector e;
    for (int j = 0; j < N; ++j) {
      const Scalar p = s.response_pole(j);
      if (p > Scalar(0)) {
        const Scalar a = p * step_;
        response_(j) += (a / (Scalar(1) + a)) * (q_d(j) - response_(j));
        e(j) = response_(j) - q(j);
      } else {
        response_(j) = q(j);
        e(j) = q_d(j) - q(j);
      }
    }
    return e;
  }

  // Full hold: the last command decays towards zero volts, which lets the
  // actuators settle instead of driving on stale or bad data.
  void hold(TendonVector& u) noexcept {
    last_u_ *= decay_;
    u = last_u_;
  }

  // Actuator lock: a position loop on the displacement since the lock
  // began, integrated from the (sane) velocity readings, around the last
  // good command: u = u0 - lock_gain dx - k_d xdot.
  template <class Gains>
  void lock(const Config<Gains>& c, const Input& in, TendonVector& u) noexcept {
    if (!locked_) {
      locked_ = true;
      lock_u0_ = last_u_;
      lock_dx_.setZero();
    }
    lock_dx_ += step_ * in.actuator_velocity;
    TendonVector v = lock_u0_ - c.safety.lock_gain * lock_dx_ - c.gains.kd * in.actuator_velocity;
    // Finite for accepted readings unless gain * reading overflows; then release.
    if (!all_finite(v)) v = last_u_ * decay_;
    u = v.cwiseMax(-c.safety.u_max).cwiseMin(c.safety.u_max);
    last_u_ = u;
  }

  // Brings v within +-bound: one factor for every element (scale) or each
  // element clamped on its own; marks the elements that were beyond it.
  // The clamp after scaling only takes off the rounding of the product.
  static void limit(TendonVector& v, Scalar bound, bool scale, bool* marked) noexcept {
    Scalar peak = Scalar(0);
    bool any = false;
    for (int i = 0; i < N + 1; ++i) {
      const Scalar a = std::abs(v(i));
      if (a > bound) {
        marked[i] = true;
        any = true;
      }
      if (a > peak) peak = a;  // not std::max: arm-none-eabi g++ 12 -Os warns of a dangling reference
    }
    if (!any) return;
    if (scale) v *= bound / peak;
    v = v.cwiseMax(-bound).cwiseMin(bound);
  }

  Scalar hold_decay_;  // exp(-dt / fault_decay_time)
  Scalar step_;        // this tick's period: ControllerInput::interval, else dt [s]
  Scalar decay_;       // exp(-step_ / fault_decay_time)
  JointVector integral_ = JointVector::Zero();
  JointVector response_ = JointVector::Zero();  // q_m, the designed response the integrator compares with [rad]
  bool modelled_ = false;                       // response_ holds q_m (false: restart it at the measured pose)
  bool responds_;                               // some joint's StiffnessSettings::response_pole > 0
  bool sheath_;                                 // some tendon's SheathSettings::friction > 0
  TendonVector tension_integral_ = TendonVector::Zero();  // the tension loop's integral [V]
  TendonVector last_u_ = TendonVector::Zero();
  JointVector last_tau_d_ = JointVector::Zero();
  TendonVector last_tension_ = TendonVector::Zero();
  TendonVector lock_u0_ = TendonVector::Zero();
  TendonVector lock_dx_ = TendonVector::Zero();
  ControlStatus fault_status_ = ControlStatus::sensor_fault;
  bool locked_ = false;
  bool primed_ = false;
};

/// The tension floor's margin (FloorSettings in controller.hpp): the
/// predicted tracking error e = C xdot + S f_d, C = (G(0)^-1 + k_d) M
/// (I - w w^T) and S = (r - r_ff) M, formed once here; a tick costs two
/// (N+1)x(N+1) products.
template <int N, class Scalar>
class TensionFloor {
 public:
  using TendonVector = Eigen::Matrix<Scalar, N + 1, 1>;
  using TendonMatrix = Eigen::Matrix<Scalar, N + 1, N + 1>;

  /// `compliance` is M, the inverse of the law's tension feedback.
  TensionFloor(const TendonMap<N, Scalar>& map, const FloorSettings<Scalar>& s, Scalar kd,
               const TendonMatrix& compliance, Scalar feedforward = Scalar(0)) noexcept
      : w_(map.w()), on_(s.motor_dc_gain > Scalar(0)) {
    fill(s, kd, compliance, feedforward);
  }

  /// Rebuilds the floor in place for `map` (the moment arms at a new pose);
  /// `compliance()` gives M on that map, and is called only when the floor
  /// is on.
  template <class Compliance>
  void assign(const TendonMap<N, Scalar>& map, const FloorSettings<Scalar>& s, Scalar kd, const Compliance& compliance,
              Scalar feedforward = Scalar(0)) noexcept {
    w_ = map.w();
    on_ = s.motor_dc_gain > Scalar(0);
    if (on_) fill<true>(s, kd, compliance(), feedforward);
  }

  /// Raises f_d along w by the least margin m >= 0 with
  /// f_d + m w - e >= f_min (the planning TDA's, offset included), but
  /// never above f_max; returns m.
  Scalar raise(const TendonVector& xdot, const TensionLimits<Scalar>& limits, TendonVector& f_d) const noexcept {
    if (!on_) return Scalar(0);
    const TendonVector e = velocity_ * xdot + load_ * f_d;
    Scalar need = Scalar(0);
    Scalar room = std::numeric_limits<Scalar>::infinity();
    for (int i = 0; i < N + 1; ++i) {
      need = std::max(need, (e(i) + limits.f_min - f_d(i)) * w_inverse_(i));
      room = std::min(room, (limits.f_max - f_d(i)) * w_inverse_(i));
    }
    // Readings reach here finite (accept() replaces a bad one).
    const Scalar m = std::min(need, std::max(room, Scalar(0)));
    if (!(m > Scalar(0))) return Scalar(0);
    f_d = (f_d + m * w_).cwiseMin(limits.f_max);
    return m;
  }

  /// Adds `extra` along w to f_d, or what f_max leaves room for; returns
  /// what it added (ControllerReference::internal_tension). Whether or not
  /// the floor is on.
  Scalar add(Scalar extra, const TensionLimits<Scalar>& limits, TendonVector& f_d) const noexcept {
    if (!(extra > Scalar(0))) return Scalar(0);
    Scalar room = extra;
    for (int i = 0; i < N + 1; ++i) room = std::min(room, (limits.f_max - f_d(i)) / w_(i));
    if (!(room > Scalar(0))) return Scalar(0);
    f_d = (f_d + room * w_).cwiseMin(limits.f_max);
    return room;
  }

 private:
  // velocity_, load_ and w_inverse_ for w_ and the floor's settings (on);
  // Unrolled for a pose-dependent finger, which fills them every tick.
  // Element by element, not Eigen's products: those would share the
  // tick's own instantiations, which the compiler then moves out of line
  // in the tick.
  template <bool Unrolled = false>
  void fill(const FloorSettings<Scalar>& s, Scalar kd, const TendonMatrix& compliance, Scalar feedforward) noexcept {
    if (!on_) return;
    // C = a M (I - w w^T) = a (M - (M w) w^T), a = G(0)^-1 + k_d; S = r M,
    // r the stall voltage the feedforward leaves (negative if it gives more).
    const Scalar a = Scalar(1) / s.motor_dc_gain + kd;
    const Scalar r = s.stall_voltage - feedforward;
    repeat<N + 1, Unrolled>([&](auto i_) {
      const int i = i_;
      Scalar mw = Scalar(0);
      repeat<N + 1, Unrolled>([&](auto k_) {
        const int k = k_;
        mw += compliance(i, k) * w_(k);
      });
      repeat<N + 1, Unrolled>([&](auto j_) {
        const int j = j_;
        velocity_(i, j) = a * (compliance(i, j) - mw * w_(j));
        load_(i, j) = r * compliance(i, j);
      });
      w_inverse_(i) = Scalar(1) / w_(i);
    });
  }

  TendonVector w_;
  TendonVector w_inverse_ = TendonVector::Ones();
  TendonMatrix velocity_ = TendonMatrix::Zero();
  TendonMatrix load_ = TendonMatrix::Zero();
  bool on_;
};

}  // namespace tendon::detail
