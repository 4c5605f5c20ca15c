#pragma once
/// \file
/// The torque controller, written once around a control law: the
/// tendon-space law (20)(21) (tendon_space_controller.hpp) or the
/// joint-space law (30) (joint_space_controller.hpp). Its configuration,
/// readings, reference and output are in controller_types.hpp.

#include <Eigen/Core>
#include <optional>

#include "tendon/controller_types.hpp"
#include "tendon/detail/controller_core.hpp"
#include "tendon/pose_map.hpp"
#include "tendon/settings_schema.hpp"
#include "tendon/status.hpp"
#include "tendon/tension_distribution.hpp"

namespace tendon {

/// A torque controller: per tick, the readings and the reference in, motor
/// voltages and a status out; allocation-free, noexcept, constant time.
/// Law supplies the part that differs (its Gains with their table of
/// fields, and the command of its law); use the spellings
/// JointSpaceController and TendonSpaceController.
template <class Law>
class Controller {
 public:
  static constexpr int kJoints = Law::kJoints;
  using Scalar = typename Law::TendonVector::Scalar;
  using Map = TendonMap<kJoints, Scalar>;
  using Tda = TensionDistribution<kJoints, Scalar>;
  using Gains = typename Law::Gains;
  using Config = ControllerConfig<Gains, kJoints, Scalar>;
  using Input = ControllerInput<kJoints, Scalar>;
  using Reference = ControllerReference<kJoints, Scalar>;
  using Output = ControllerOutput<kJoints, Scalar>;
  using TendonVector = Eigen::Matrix<Scalar, kJoints + 1, 1>;

  static_assert(detail::table_complete<Gains, kJoints, Scalar>(),
                "a member of the configuration has no row in its table: Gains::fields() or "
                "ControllerConfig::shared_fields()");

  /// Checks every field of a configuration against its rule in the table
  /// (Config::fields(), docs/api.md): the law's loop gains first, then the
  /// rest (detail::check_fields).
  [[nodiscard]] static ControllerConfigStatus check(const Config& config) noexcept {
    return detail::check_fields<Scalar>(config);
  }

  /// Builds the controller from a tension distribution (copied) and a
  /// configuration; nothing if check() refuses it, or if the tension
  /// floor's f_min + offset leaves limits the TDA refuses.
  [[nodiscard]] static std::optional<Controller> create(const Tda& tda, const Config& config) noexcept {
    ControllerConfigStatus s = ControllerConfigStatus::ok;
    return create(tda, config, s);
  }

  /// As create(tda, config); `status` receives why it refused (check()'s
  /// status, or `floor_offset_refused`), ok when it did not.
  [[nodiscard]] static std::optional<Controller> create(const Tda& tda, const Config& config,
                                                        ControllerConfigStatus& status) noexcept {
    status = check(config);
    std::optional<Tda> planned;
    if (status == ControllerConfigStatus::ok) {
      planned = planning_tda(tda, config.floor);
      if (!planned) status = ControllerConfigStatus::floor_offset_refused;
    }
    if (status != ControllerConfigStatus::ok) return std::nullopt;
    return Controller(*planned, config, tda.limits().f_min);
  }

  /// The 1.x spelling, the status through a pointer (may be null). Use
  /// create(tda, config) or create(tda, config, status).
  [[nodiscard]] static std::optional<Controller> create(const Tda& tda, const Config& config,
                                                        ControllerConfigStatus* status) noexcept {
    ControllerConfigStatus s = ControllerConfigStatus::ok;
    std::optional<Controller> c = create(tda, config, s);
    if (status != nullptr) *status = s;
    return c;
  }

  /// Builds the map's tension distribution (the exact algorithm) on
  /// `limits`, then the controller; nothing if any of the three refuses.
  [[nodiscard]] static std::optional<Controller> create(const Map& map, const TensionLimits<Scalar>& limits,
                                                        const Config& config) noexcept {
    SetupStatus s;
    return create(map, limits, config, s);
  }

  /// As create(map, limits, config); `status` says which refused and why.
  [[nodiscard]] static std::optional<Controller> create(const Map& map, const TensionLimits<Scalar>& limits,
                                                        const Config& config, SetupStatus& status) noexcept {
    status = SetupStatus{};
    const std::optional<Tda> tda = Tda::create(map, limits, {}, &status.limits);
    if (!tda) return std::nullopt;
    return create(*tda, config, status.config);
  }

  /// Builds the map from R [m] (rows: joints, columns: tendons), then as
  /// create(map, limits, config).
  [[nodiscard]] static std::optional<Controller> create(const typename Map::RMatrix& R,
                                                        const TensionLimits<Scalar>& limits,
                                                        const Config& config) noexcept {
    SetupStatus s;
    return create(R, limits, config, s);
  }

  /// As create(R, limits, config); `status` says which refused and why.
  [[nodiscard]] static std::optional<Controller> create(const typename Map::RMatrix& R,
                                                        const TensionLimits<Scalar>& limits, const Config& config,
                                                        SetupStatus& status) noexcept {
    status = SetupStatus{};
    const std::optional<Map> map = Map::create(R, &status.map);
    if (!map) return std::nullopt;
    return create(*map, limits, config, status);
  }

  /// The tensions [N] the controller asks for at rest, with no torque (q =
  /// q_d, no integral, velocities zero): its TDA's tensions for zero torque,
  /// raised by the tension floor's margin at rest. Put the tendons there
  /// before the first tick (pretension them, or start a simulated plant
  /// there) and the first tick asks for no jump.
  [[nodiscard]] TendonVector preload_tensions() const noexcept {
    TdaResult<kJoints, Scalar> rest;
    const SolveStatus s = tda_.solve(Eigen::Matrix<Scalar, kJoints, 1>::Zero(), rest);
    TendonVector f = Core::requested_tensions(rest, s, tda_.limits());
    (void)floor_.raise(TendonVector::Zero(), tda_.limits(), f);
    return f;
  }

  /// One tick of the law (with (22) in stiffness mode).
  [[nodiscard]] ControlStatus update(const Input& reading, const Reference& ref, Output& out) noexcept {
    using Tick = typename Core::Tick;
    Input in;  // the readings the law uses, a bad one replaced (docs/faults.md)
    const Tick tick = core_.accept(config_, reading, ref, in, out);
    if (tick == Tick::held) return core_.fault_status();
    core_.correct_sheath(config_, tda_.map().R(), ref, tick, in);
    out.tau_d = core_.desired_torque(config_, in, ref, tick);
    const SolveStatus solve = tda_.solve(out.tau_d, out.tda);
    out.f_d = Core::requested_tensions(out.tda, solve, tda_.limits());
    out.margin = floor_.raise(in.actuator_velocity, tda_.limits(), out.f_d);
    out.margin += floor_.add(ref.internal_tension, tda_.limits(), out.f_d);
    out.u = Law::command(config_.gains, tda_.map(), in.tension, out, solve);
    return core_.finish(config_, in, ref, f_min_, solve, tick, out);
  }

  /// Moves the controller onto `map` (the moment arms at the current pose),
  /// its tension limits, solver settings and state kept: the TDA's tables
  /// and the tension floor are rebuilt for it. Leaves the controller as it
  /// was and returns why if the limits are refused on that map ((15) at
  /// this pose), ok otherwise. Constant time, no allocation.
  [[nodiscard]] LimitsStatus set_map(const Map& map) noexcept {
    // One TDA, at the planning floor: (15) there implies (15) at f_min itself.
    LimitsStatus s = LimitsStatus::ok;
    const std::optional<Tda> planned =
        Tda::create(map, planning_limits({f_min_, tda_.limits().f_max}, config_.floor), tda_.settings(), &s);
    if (!planned) return s;
    tda_ = *planned;
    floor_ = Floor(tda_.map(), config_.floor, config_.gains.kd, Law::tension_compliance(config_.gains, tda_.map()),
                   config_.tension.feedforward);
    return LimitsStatus::ok;
  }

  /// One tick with moment arms that change with the pose: the map at the
  /// measured joint angles (as set_map(arms.at(q)) would give it, in place
  /// by TensionDistribution::assign), then the law as update() runs it. A
  /// reading update() would refuse keeps the last map (update() holds);
  /// a pose where the map or the limits are refused holds with
  /// ControlStatus::pose_fault (the decaying last command, as for a sensor
  /// fault; docs/faults.md).
  template <int Order>
  [[nodiscard]] ControlStatus update(const PoseMap<kJoints, Scalar, Order>& arms, const Input& reading,
                                     const Reference& ref, Output& out) noexcept {
    bool sane = true;
    for (int j = 0; j < kJoints; ++j)
      sane = sane && Core::within(reading.joint_angle(j), config_.safety.max_angle_reading);
    if (sane && !move_to(arms.R(reading.joint_angle))) return core_.hold_tick(ControlStatus::pose_fault, out);
    return update(reading, ref, out);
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

  // The limits the controller plans with: f_min raised by the floor's offset when the floor is on.
  static TensionLimits<Scalar> planning_limits(TensionLimits<Scalar> limits,
                                               const FloorSettings<Scalar>& floor) noexcept {
    if (floor.motor_dc_gain > Scalar(0) && floor.offset > Scalar(0)) limits.f_min += floor.offset;
    return limits;
  }

  static std::optional<Tda> planning_tda(const Tda& tda, const FloorSettings<Scalar>& floor) noexcept {
    if (!(floor.motor_dc_gain > Scalar(0)) || !(floor.offset > Scalar(0))) return tda;
    return Tda::create(tda.map(), planning_limits(tda.limits(), floor), tda.settings());
  }

  // The TDA (its map and tables, at the planning floor) and the floor moved
  // onto moment arms R in place, no copy of either; false, and both as they
  // were, where the map or (15) is refused. Kept out of line: inlined into
  // update(arms, ...), it changed how the compiler inlined the constant
  // arms' tick in the same image.
  TENDON_NOINLINE bool move_to(const typename Map::RMatrix& radii) noexcept {
    if (!tda_.assign(radii).ok()) return false;
    floor_.assign(
        tda_.map(), config_.floor, config_.gains.kd,
        [this]() noexcept { return Law::template tension_compliance<true>(config_.gains, tda_.map()); },
        config_.tension.feedforward);
    return true;
  }

  // `tda` plans at the tension floor; f_min is the limit it was built from.
  Controller(const Tda& tda, const Config& config, Scalar f_min) noexcept
      : tda_(tda),
        config_(config),
        core_(config),
        floor_(tda.map(), config.floor, config.gains.kd, Law::tension_compliance(config.gains, tda.map()),
               config.tension.feedforward),
        f_min_(f_min) {}

  Tda tda_;
  Config config_;
  Core core_;
  Floor floor_;
  Scalar f_min_;  // the slack guard's threshold: f_min itself, not the planning floor
};

}  // namespace tendon
