#pragma once
/// \file
/// The torque controller, written once around a control law: the
/// tendon-space law (20)(21) (tendon_space_controller.hpp) or the
/// joint-space law (30) (joint_space_controller.hpp). Here: the blocks every
/// law shares (the stiffness law (22), the safety settings), the readings,
/// reference and output of a tick, and Controller<Law>.

#include <Eigen/Core>
#include <optional>

#include "tendon/detail/controller_core.hpp"
#include "tendon/status.hpp"
#include "tendon/tension_distribution.hpp"

namespace tendon {

/// The stiffness law (22) and its limited-range integrator.
template <int N, class Scalar = double>
struct StiffnessSettings {
  Eigen::Matrix<Scalar, N, 1> stiffness = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< diagonal of K [N·m/rad]
  Scalar ki = Scalar(0);                ///< integral gain on q_d - q [N·m/(rad·s)]; 0 turns it off
  Scalar integrator_limit = Scalar(0);  ///< bound on each joint's integral torque [N·m]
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

/// Limits and fault handling every law shares (docs/faults.md).
template <class Scalar = double>
struct SafetySettings {
  Scalar u_max = Scalar(0);                   ///< rated voltage: every command within [-u_max, u_max] [V]
  Saturation saturation = Saturation::scale;  ///< how a command beyond u_max (or drive_limit) is limited
  /// The amplifier's current limit as the voltage across the winding,
  /// i_max R [V]; 0: none. The motor current is about (u - e) / R with the
  /// back-EMF e = back_emf * xdot (the electrical pole is far above the
  /// rate). Under Saturation::scale the whole command is scaled by the
  /// largest factor <= 1 that keeps every driving motor's u - e within
  /// +-drive_limit, so that the amplifier does not cut one motor's current
  /// alone, which would turn the command's direction as a clamp does. The
  /// command is only ever scaled, never shifted by the modelled back-EMF.
  Scalar drive_limit = Scalar(0);
  Scalar back_emf = Scalar(0);                ///< back-EMF per tendon velocity, K_e / rho [V·s/m] (with drive_limit)
  Scalar max_tension_reading = Scalar(1000);  ///< a tension reading beyond +-this is a sensor fault [N]
  Scalar max_velocity_reading = Scalar(10);   ///< an actuator velocity beyond +-this is a sensor fault [m/s]
  Scalar max_angle_reading = Scalar(10);      ///< an angle (or q_d) beyond +-this is a sensor (reference) fault [rad]
  Scalar fault_decay_time = Scalar(0.02);     ///< time constant of the fault hold's decay [s]
  Scalar lock_gain = Scalar(0);               ///< actuator lock when the tension loop cannot run [V/m]; 0: decay to 0 V
  Scalar slack_guard_gain = Scalar(0);        ///< extra pull on a tendon read below f_min [V/N]; 0: the law as written
};

/// The tension floor (docs/api.md, "The tension floor"). The TDA
/// asks for exactly f_min on its lowest tendon, and the tension loop's
/// tracking error shows below it. An actuator that moves at xdot against
/// a tension f takes the voltage G(0)^-1 xdot + r f (r the stall voltage
/// per newton), and a proportional tension loop makes that voltage, with
/// its damping k_d xdot on top, only from an error:
///     f_d - f = M ((G(0)^-1 + k_d) xdot + r f),
/// M the inverse of the law's tension feedback (I / k_p in tendon space,
/// P^-1 K_p^-1 P^-T in joint space). Each tick the controller predicts
/// that error from the velocity readings and the TDA's tensions, and
/// raises the tensions along w by the least margin that keeps every
/// predicted tension at or above the planning floor (and none above
/// f_max): along w the joint torques R f_d do not change. The planning
/// floor is f_min + offset: the controller's TDA plans with it, so that the
/// offset still stands above f_min where the TDA saturates (there the
/// tensions span [floor, f_max] and leave no room along w), at a cost of at most
/// offset rho / (f_max - rho f_min) of the torque the TDA can give on any
/// joint, rho = max w / min w. The velocity's own
/// component along w is left out of the prediction: a margin that answered
/// it would cancel the actuators' damping of the internal tension
/// (positive feedback).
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

/// Everything a controller is configured with: its law's gains, the shared
/// blocks and the period.
template <class Gains, int N, class Scalar = double>
struct ControllerConfig {
  Gains gains{};                             ///< the law's gains (their type fixes their units)
  StiffnessSettings<N, Scalar> stiffness{};  ///< (22)
  SafetySettings<Scalar> safety{};
  FloorSettings<Scalar> floor{};  ///< the margin above f_min (off by default)
  Scalar dt = Scalar(0.001);      ///< controller period [s]
};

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
};

/// What one tick computes; its ControlStatus is update()'s return value.
template <int N, class Scalar = double>
struct ControllerOutput {
  Eigen::Matrix<Scalar, N + 1, 1> u = Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< motor voltages [V]
  Eigen::Matrix<Scalar, N + 1, 1> f_d =
      Eigen::Matrix<Scalar, N + 1, 1>::Zero();  ///< desired tensions, within [f_min, f_max], the margin included [N]
  Eigen::Matrix<Scalar, N, 1> tau_d = Eigen::Matrix<Scalar, N, 1>::Zero();  ///< requested torque before the TDA [N·m]
  TdaResult<N, Scalar> tda{};                                               ///< the TDA's solution for tau_d
  /// The floor's margin along w this tick: f_d = the requested tensions
  /// (tda.f, or a capped paper iterate clamped into the limits) + margin w
  /// (FloorSettings) [N]; left as it was on a held tick.
  Scalar margin = Scalar(0);
  int saturated = 0;  ///< motor commands beyond u_max or drive_limit before limiting (scaled or clamped) this tick
};

/// A torque controller: per tick, the readings and the reference in, motor
/// voltages and a status out; allocation-free, noexcept, constant time.
/// Law supplies the part that differs (its Gains, their check, and the
/// command of its law); use the spellings JointSpaceController and
/// TendonSpaceController.
template <class Law>
class Controller {
 public:
  static constexpr int kJoints = Law::kJoints;
  using Scalar = typename Law::TendonVector::Scalar;
  using Tda = TensionDistribution<kJoints, Scalar>;
  using Gains = typename Law::Gains;
  using Config = ControllerConfig<Gains, kJoints, Scalar>;
  using Input = ControllerInput<kJoints, Scalar>;
  using Reference = ControllerReference<kJoints, Scalar>;
  using Output = ControllerOutput<kJoints, Scalar>;

  /// Checks a configuration: the law's gains first, then the shared blocks.
  [[nodiscard]] static ControllerConfigStatus check(const Config& config) noexcept {
    const ControllerConfigStatus s = Law::check(config.gains);
    return s != ControllerConfigStatus::ok ? s : Core::check(config);
  }

  /// Builds the controller from a tension distribution (copied) and a
  /// configuration; nothing if check() refuses it, or if the tension
  /// floor's f_min + offset leaves limits the TDA refuses
  /// (`floor_offset_refused`); `status`, if not null, receives why.
  [[nodiscard]] static std::optional<Controller> create(const Tda& tda, const Config& config,
                                                        ControllerConfigStatus* status = nullptr) noexcept {
    ControllerConfigStatus s = check(config);
    std::optional<Tda> planned;
    if (s == ControllerConfigStatus::ok) {
      planned = planning_tda(tda, config.floor);
      if (!planned) s = ControllerConfigStatus::floor_offset_refused;
    }
    if (status != nullptr) *status = s;
    if (s != ControllerConfigStatus::ok) return std::nullopt;
    return Controller(*planned, config, tda.limits().f_min);
  }

  /// One tick of the law (with (22) in stiffness mode).
  [[nodiscard]] ControlStatus update(const Input& reading, const Reference& ref, Output& out) noexcept {
    using Tick = typename Core::Tick;
    Input in;  // the readings the law uses, a bad one replaced (docs/faults.md)
    const Tick tick = core_.accept(config_, reading, ref, in, out);
    if (tick == Tick::held) return core_.fault_status();
    out.tau_d = core_.desired_torque(config_, in, ref, tick);
    const SolveStatus solve = tda_.solve(out.tau_d, out.tda);
    out.f_d = Core::requested_tensions(out.tda, solve, tda_.limits());
    out.margin = floor_.raise(in.actuator_velocity, tda_.limits(), out.f_d);
    out.u = Law::command(config_.gains, tda_.map(), in.tension, out, solve);
    return core_.finish(config_, in, ref, f_min_, solve, tick, out);
  }

  /// Clears the integrator and the fault hold.
  void reset() noexcept { core_.reset(); }

  /// The TDA the controller plans with: the one it was built from, its f_min
  /// raised by the tension floor's offset when the floor is on.
  const Tda& tda() const noexcept { return tda_; }
  const Config& config() const noexcept { return config_; }

 private:
  using Core = detail::ControllerCore<kJoints, Scalar>;

  using Floor = detail::TensionFloor<kJoints, Scalar>;

  static std::optional<Tda> planning_tda(const Tda& tda, const FloorSettings<Scalar>& floor) noexcept {
    if (!(floor.motor_dc_gain > Scalar(0)) || !(floor.offset > Scalar(0))) return tda;
    TensionLimits<Scalar> limits = tda.limits();
    limits.f_min += floor.offset;
    return Tda::create(tda.map(), limits, tda.settings());
  }

  // `tda` plans at the tension floor; f_min is the limit it was built from.
  Controller(const Tda& tda, const Config& config, Scalar f_min) noexcept
      : tda_(tda),
        config_(config),
        core_(config),
        floor_(tda.map(), config.floor, config.gains.kd, Law::tension_compliance(config.gains, tda.map())),
        f_min_(f_min) {}

  Tda tda_;
  Config config_;
  Core core_;
  Floor floor_;
  Scalar f_min_;  // the slack guard's threshold: f_min itself, not the planning floor
};

}  // namespace tendon
