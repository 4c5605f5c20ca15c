#pragma once
/// \file
/// What a controller is configured with (ControllerConfig: the law's gains,
/// the stiffness law (22), the safety settings, the tension floor, the
/// period) and its table of fields, and the readings, reference and output
/// of a tick. Declared before the per-tick core (detail/controller_core.hpp),
/// which takes them as they are; Controller<Law> is in controller.hpp.

#include <Eigen/Core>
#include <initializer_list>
#include <tuple>

#include "tendon/settings_schema.hpp"
#include "tendon/status.hpp"
#include "tendon/stiffness_law.hpp"
#include "tendon/tda_types.hpp"

namespace tendon {

/// The stiffness law (22) and its limited-range integrator.
template <int N, class Scalar = double>
struct StiffnessSettings {
  Eigen::Matrix<Scalar, N, 1> k = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< diagonal of K [N·m/rad]
  Scalar ki = Scalar(0);                ///< integral gain on q_d - q [N·m/(rad·s)]; 0 turns it off
  Scalar integrator_limit = Scalar(0);  ///< bound on each joint's integral torque [N·m]
  /// Per joint, the pole of the response (35) the law is designed to give
  /// [rad/s]; where it is > 0 the integrator acts on q_m - q instead of
  /// q_d - q, q_m the first-order response to q_d at that pole (started at
  /// the measured pose, restarted after a fault): it removes what model error adds to the designed
  /// response and leaves the response itself alone (no overshoot from
  /// integrating the transient). 0: q_d - q. design_gains() sets it.
  Eigen::Matrix<Scalar, N, 1> response_pole = Eigen::Matrix<Scalar, N, 1>::Zero();

  /// k(j), the element spelling of the member `stiffness` before 2.0 (kept
  /// until the processor-in-the-loop code moves to the settings table;
  /// `stiffness.stiffness = v` and `<<` are gone: write `k`).
  Scalar& stiffness(Eigen::Index j) noexcept { return k(j); }
  /// \copydoc stiffness(Eigen::Index)
  const Scalar& stiffness(Eigen::Index j) const noexcept { return k(j); }
};

/// How a command beyond the rated voltage is brought back within it.
enum class Saturation {
  /// The whole command vector scaled by u_max / max_i |u_i| (the voltage
  /// analogue of the TDA's alpha): its direction is kept, so under the
  /// joint-space law u~ = P^-T u is scaled uniformly and (35) stays decoupled.
  scale,
  /// Each motor's command clamped on its own: the other motors keep their
  /// full command, which turns the command's direction.
  clamp,
};

/// Name of a Saturation (static storage, never null): its JSON and C++ spelling.
constexpr const char* to_string(Saturation s) noexcept {
  switch (s) {
    case Saturation::scale: return "scale";
    case Saturation::clamp: return "clamp";
  }
  return "unknown";
}

/// The Saturation named `name` (to_string's spelling); false, `out` left as
/// it was, for any other name.
constexpr bool from_string(const char* name, Saturation& out) noexcept {
  for (Saturation s : {Saturation::scale, Saturation::clamp}) {
    if (detail::same_name(name, to_string(s))) {
      out = s;
      return true;
    }
  }
  return false;
}

/// Limits and fault handling every law shares (docs/faults.md).
template <class Scalar = double>
struct SafetySettings {
  Scalar u_max = Scalar(0);                   ///< rated voltage: every command within [-u_max, u_max] [V]
  Saturation saturation = Saturation::scale;  ///< how a command beyond u_max (or drive_limit) is limited
  /// The amplifier's current limit as the voltage across the winding,
  /// i_max R [V]; 0: none. Under Saturation::scale the command is scaled
  /// (never shifted) so that every driving motor's u - back_emf * xdot
  /// stays within +-drive_limit (docs/api.md, "Saturation").
  Scalar drive_limit = Scalar(0);
  Scalar back_emf = Scalar(0);                ///< back-EMF per tendon velocity, K_e / rho [V·s/m] (with drive_limit)
  Scalar max_tension_reading = Scalar(1000);  ///< a tension reading beyond +-this is a sensor fault [N]
  Scalar max_velocity_reading = Scalar(10);   ///< an actuator velocity beyond +-this is a sensor fault [m/s]
  Scalar max_angle_reading = Scalar(10);      ///< an angle (or q_d) beyond +-this is a sensor (reference) fault [rad]
  Scalar fault_decay_time = Scalar(0.02);     ///< time constant of the fault hold's decay [s]
  Scalar lock_gain = Scalar(0);               ///< actuator lock when the tension loop cannot run [V/m]; 0: decay to 0 V
  Scalar slack_guard_gain = Scalar(0);        ///< extra pull on a tendon read below f_min [V/N]; 0: the law as written
};

/// The tension floor: each tick the controller predicts the tension
/// loop's tracking error from the velocity readings and raises the
/// tensions along w (which leaves the joint torques R f_d unchanged) by the
/// least margin that keeps every predicted tension at or above f_min +
/// offset and none above f_max; its TDA plans with f_min + offset. The
/// derivation, and what it costs in torque: docs/api.md, "The tension floor".
/// Off by default (motor_dc_gain = 0): it needs the actuator's G(0) and
/// stall voltage; without it the lowest tendon sags below f_min by the
/// tension loop's tracking error.
template <class Scalar = double>
struct FloorSettings {
  /// The actuators' DC gain G(0), tendon velocity per volt [m/(s·V)]; 0 (the
  /// default) turns the floor off: the TDA's tensions, as the law was written.
  Scalar motor_dc_gain = Scalar(0);
  /// r, the voltage that holds one newton of tension at stall, R rho / K_t
  /// for a DC motor of resistance R and torque constant K_t behind a
  /// transmission of ratio rho [V/N]; 0: not predicted.
  Scalar stall_voltage = Scalar(0);
  /// The planning floor's height above f_min, for what the prediction
  /// leaves out (load-cell noise, the transient after a jump of the
  /// reference) [N]; it applies with motor_dc_gain > 0 only.
  Scalar offset = Scalar(0);
};

/// What the tension loop adds to the law: a feedforward of the voltage that
/// holds each desired tension at stall, and integral action on the tension
/// error. The laws as the paper writes them are proportional in tension:
/// holding f takes about r f volts (r the stall voltage per newton), which a
/// proportional loop makes only from an error of about r f / k_p, so the
/// true tensions sag below f_d, the most on the most loaded tendon
/// (docs/api.md, "The tension loop"). Both are off by default: the law as
/// written.
template <class Scalar = double>
struct TensionLoopSettings {
  /// r_ff, added to each motor's command as r_ff f_d_i [V/N]: the actuator's
  /// stall voltage per newton (FloorSettings::stall_voltage) cancels the load
  /// error; 0 turns it off.
  Scalar feedforward = Scalar(0);
  /// Integral gain on f_d_i - f_i, per tendon [V/(N·s)]; 0 turns it off. It
  /// advances on normal ticks only, while no command saturates and the TDA
  /// solves (as the stiffness integrator), and holds its value through a fault.
  Scalar ki = Scalar(0);
  Scalar integral_limit = Scalar(0);  ///< bound on each tendon's integral voltage [V]
};

/// Sheath friction: the capstan between a tendon's load cell and the finger.
/// Reeling in, the cell reads up to e^(mu theta) times the tension that
/// reaches the finger; paying out, down to e^(-mu theta) times; between, the
/// sheath sticks. A loop closed on the raw readings asks a stuck joint for
/// up to e^(2 mu theta) times the tension spread before it moves. In
/// stiffness mode the controller reads each tension as the finger's side,
/// f_i e^(-mu_i s_i), s_i in [-1, 1] the direction tendon i must move to take
/// out the joint error: (R^T (q_d - q))_i over direction_band times the sum
/// of the tendon's |R_ji|, clamped (+1 reeling in); or, while its actuator
/// reads faster than slide_velocity (an impact dragging the finger, a
/// tendon reeled in after it), the direction it moves. The law then holds the
/// finger's tensions at f_d and a stuck joint moves as a free one would
/// (docs/api.md, "Sheath friction"). Torque mode reads the cells as they are
/// (no motion is intended). Off by default (friction zero).
template <int N, class Scalar = double>
struct SheathSettings {
  /// mu theta of each tendon's sheath (the friction coefficient times the
  /// angle it wraps), as identified; 0: none.
  Eigen::Matrix<Scalar, N + 1, 1> friction = Eigen::Matrix<Scalar, N + 1, 1>::Zero();
  /// The joint error over which a tendon's direction turns from paying out
  /// to reeling in [rad]: above the joint sensors' noise, below the error a
  /// finger may be left with.
  Scalar direction_band = Scalar(0.0087);
  /// An actuator read moving faster than this slides its sheath the way it
  /// moves, whatever the joint error asks [m/s]: above the velocity
  /// readings' quantisation (R2: 0.11 mm/s), below a tendon's speed when
  /// the finger is pushed. 0: the joint error's direction alone.
  Scalar slide_velocity = Scalar(0.001);
};

/// Everything a controller is configured with: its law's gains, the shared
/// blocks and the period.
template <class Gains, int N, class Scalar = double>
struct ControllerConfig {
  Gains gains{};                             ///< the law's gains (their type fixes their units)
  StiffnessSettings<N, Scalar> stiffness{};  ///< (22)
  SafetySettings<Scalar> safety{};
  FloorSettings<Scalar> floor{};          ///< the margin above f_min (off by default)
  TensionLoopSettings<Scalar> tension{};  ///< feedforward and integral on the tension error (off by default)
  Scalar dt = Scalar(0.001);              ///< controller period [s]
  /// The sheath friction the readings are corrected for (off by default);
  /// after dt, so that a configuration braced in 2.0's order still builds.
  SheathSettings<N, Scalar> sheath{};

  /// The table of every field: the law's (Gains::fields()) and then the
  /// shared blocks' (shared_fields()). for_each_field() walks it; create()
  /// checks each field against its rule. A field added to a block must be
  /// added to its table: Controller<Law> does not compile otherwise.
  static constexpr auto fields() noexcept { return std::tuple_cat(Gains::fields(), shared_fields()); }

  /// The fields of the blocks every law shares, with what create() requires of each.
  static constexpr auto shared_fields() noexcept {
    using R = FieldRule;
    using S = ControllerConfigStatus;
    // clang-format off
    return std::make_tuple(
        field("stiffness", "k", "N·m/rad", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.stiffness.k; }),
        field("stiffness", "ki", "N·m/(rad·s)", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.stiffness.ki; }),
        field("stiffness", "integrator_limit", "N·m", R::non_negative, S::bad_fault_limits, [](auto& c) -> auto& { return c.stiffness.integrator_limit; }),
        field("stiffness", "response_pole", "rad/s", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.stiffness.response_pole; }),
        field("safety", "u_max", "V", R::positive, S::bad_voltage_limit, [](auto& c) -> auto& { return c.safety.u_max; }),
        field("safety", "saturation", "", R::any, S::ok, [](auto& c) -> auto& { return c.safety.saturation; }),
        field("safety", "drive_limit", "V", R::non_negative, S::bad_voltage_limit, [](auto& c) -> auto& { return c.safety.drive_limit; }),
        field("safety", "back_emf", "V·s/m", R::non_negative, S::bad_voltage_limit, [](auto& c) -> auto& { return c.safety.back_emf; }),
        field("safety", "max_tension_reading", "N", R::positive, S::bad_fault_limits, [](auto& c) -> auto& { return c.safety.max_tension_reading; }),
        field("safety", "max_velocity_reading", "m/s", R::positive, S::bad_fault_limits, [](auto& c) -> auto& { return c.safety.max_velocity_reading; }),
        field("safety", "max_angle_reading", "rad", R::positive, S::bad_fault_limits, [](auto& c) -> auto& { return c.safety.max_angle_reading; }),
        field("safety", "fault_decay_time", "s", R::positive, S::bad_fault_limits, [](auto& c) -> auto& { return c.safety.fault_decay_time; }),
        field("safety", "lock_gain", "V/m", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.safety.lock_gain; }),
        field("safety", "slack_guard_gain", "V/N", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.safety.slack_guard_gain; }),
        field("floor", "motor_dc_gain", "m/(s·V)", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.floor.motor_dc_gain; }),
        field("floor", "stall_voltage", "V/N", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.floor.stall_voltage; }),
        field("floor", "offset", "N", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.floor.offset; }),
        field("tension", "feedforward", "V/N", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.tension.feedforward; }),
        field("tension", "ki", "V/(N·s)", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.tension.ki; }),
        field("tension", "integral_limit", "V", R::non_negative, S::bad_fault_limits, [](auto& c) -> auto& { return c.tension.integral_limit; }),
        field("sheath", "friction", "1", R::non_negative, S::negative_gain, [](auto& c) -> auto& { return c.sheath.friction; }),
        field("sheath", "direction_band", "rad", R::positive, S::bad_fault_limits, [](auto& c) -> auto& { return c.sheath.direction_band; }),
        field("sheath", "slide_velocity", "m/s", R::non_negative, S::bad_fault_limits, [](auto& c) -> auto& { return c.sheath.slide_velocity; }),
        field("", "dt", "s", R::positive, S::bad_period, [](auto& c) -> auto& { return c.dt; }));
    // clang-format on
  }
};

namespace detail {

/// True when every member of every block of the configuration has its row
/// in ControllerConfig::fields(): member_count() of each block against
/// the table's rows of that block.
template <class Gains, int N, class Scalar>
constexpr bool table_complete() noexcept {
  using Config = ControllerConfig<Gains, N, Scalar>;
  constexpr auto table = Config::fields();
  // gains, stiffness, safety, floor, tension, sheath; the other members are top-level fields
  constexpr std::size_t kBlocks = 6;
  return member_count<Gains>() == rows_in(table, "gains") &&
         member_count<StiffnessSettings<N, Scalar>>() == rows_in(table, "stiffness") &&
         member_count<SafetySettings<Scalar>>() == rows_in(table, "safety") &&
         member_count<FloorSettings<Scalar>>() == rows_in(table, "floor") &&
         member_count<TensionLoopSettings<Scalar>>() == rows_in(table, "tension") &&
         member_count<SheathSettings<N, Scalar>>() == rows_in(table, "sheath") &&
         member_count<Config>() == kBlocks + rows_in(table, "");
}

}  // namespace detail

/// Sensor readings of one tick.
template <int N, class Scalar = double>
struct ControllerInput {
  Eigen::Matrix<Scalar, N + 1, 1> tension = Eigen::Matrix<Scalar, N + 1, 1>::Zero();            ///< f [N]
  Eigen::Matrix<Scalar, N + 1, 1> actuator_velocity = Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< xdot [m/s]
  Eigen::Matrix<Scalar, N, 1> joint_angle = Eigen::Matrix<Scalar, N, 1>::Zero();                ///< q [rad]
  /// The measured time since the previous tick [s], for the integrator, the
  /// fault hold's decay and the actuator lock: a loop that runs late says
  /// so here, up to 1000 periods (a longer gap, +inf too, counts as 1000).
  /// 0 (the default), NaN or a negative value: the configured period dt.
  Scalar interval = Scalar(0);
};

/// Reference of one tick.
template <int N, class Scalar = double>
struct ControllerReference {
  ControlMode mode = ControlMode::stiffness;
  Eigen::Matrix<Scalar, N, 1> q_d = Eigen::Matrix<Scalar, N, 1>::Zero();    ///< stiffness mode [rad]
  Eigen::Matrix<Scalar, N, 1> tau_d = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< torque mode [N·m]
  /// Tension added along w on top of the TDA's (and the floor's margin), in
  /// either mode [N]: co-contraction, which stiffens the tendons and changes
  /// no joint torque; what f_max leaves room for (out.margin includes it).
  /// Negative or not finite: a reference fault.
  Scalar internal_tension = Scalar(0);
};

/// What one tick computes; its ControlStatus is update()'s return value.
template <int N, class Scalar = double>
struct ControllerOutput {
  Eigen::Matrix<Scalar, N + 1, 1> u = Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< motor voltages [V]
  Eigen::Matrix<Scalar, N + 1, 1> f_d =
      Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< desired tensions, within [f_min, f_max], the margin included [N]
  Eigen::Matrix<Scalar, N, 1> tau_d = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< requested torque before the TDA [N·m]
  TdaResult<N, Scalar> tda{};                                               ///< the TDA's solution for tau_d
  /// The floor's margin along w this tick, and the reference's internal_tension: f_d = the requested tensions
  /// (tda.f, or a capped paper iterate clamped into the limits) + margin w
  /// (FloorSettings) [N]; left as it was on a held tick.
  Scalar margin = Scalar(0);
  int saturated = 0;  ///< motor commands beyond u_max or drive_limit before limiting (scaled or clamped) this tick
};

}  // namespace tendon
