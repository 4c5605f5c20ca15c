#pragma once
/// \file
/// The controller a processor-in-the-loop target runs, built from the
/// host's Config (protocol.hpp): both ends of a PIL run build it, the
/// target to run it and the host for its float reference run. Host and
/// target code; no heap, no exceptions.

#include <cstdint>
#include <optional>

#include "tendon/controller.hpp"
#include "tendon/joint_space_controller.hpp"
#include "tendon/pil/protocol.hpp"
#include "tendon/status.hpp"
#include "tendon/tendon_map.hpp"
#include "tendon/tendon_space_controller.hpp"
#include "tendon/tension_distribution.hpp"

namespace tendon::pil {

/// The controller a PIL image runs, built from a Config: the map, its
/// exact TDA and the law, in float. The host's float reference run builds
/// the same from the same Config, so both run the same code on the same
/// numbers.
template <int N>
class Controller {
 public:
  using Scalar = float;
  using Joint = JointSpaceController<N, float>;
  using Tendon = TendonSpaceController<N, float>;
  using Input = ControllerInput<N, float>;
  using Reference = ControllerReference<N, float>;
  using Output = ControllerOutput<N, float>;
  using Tda = TensionDistribution<N, float>;

  /// Builds it; nothing, and why in `status` (and the library's code in
  /// `detail`), if the map, the limits or the configuration is refused.
  static std::optional<Controller> create(const Config& c, ConfigStatus& status, std::uint8_t& detail) noexcept {
    Controller out;
    status = out.configure(c, detail);
    if (status != ConfigStatus::ok) return std::nullopt;
    return out;
  }

  /// Builds it in place (a target's stack need not hold a second copy);
  /// on a refusal it holds no controller and update() must not be called.
  ConfigStatus configure(const Config& c, std::uint8_t& detail) noexcept {
    detail = 0;
    joint_.reset();
    tendon_.reset();
    if (c.n != N) return ConfigStatus::joints_not_supported;
    Eigen::Matrix<float, N, N + 1> r;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N + 1; ++i) r(j, i) = c.r[j][i];
    MapStatus ms = MapStatus::ok;
    const auto map = TendonMap<N, float>::create(r, &ms);
    if (!map) {
      detail = static_cast<std::uint8_t>(ms);
      return ConfigStatus::map_refused;
    }
    const auto tda = Tda::create(*map, {c.f_min, c.f_max});
    if (!tda) return ConfigStatus::tda_refused;
    ControllerConfigStatus cs = ControllerConfigStatus::ok;
    if (c.law == 0) {
      typename Joint::Config jc;
      for (int j = 0; j < N; ++j) jc.gains.kp(j) = c.joint_kp[j];
      jc.gains.kp_internal = c.joint_kp_internal;
      jc.gains.kd = c.joint_kd;
      shared(c, jc);
      joint_ = Joint::create(*tda, jc, cs);
    } else {
      typename Tendon::Config tc;
      tc.gains.kp = c.tendon_kp;
      tc.gains.kd = c.tendon_kd;
      shared(c, tc);
      tendon_ = Tendon::create(*tda, tc, cs);
    }
    if (!joint_ && !tendon_) {
      detail = static_cast<std::uint8_t>(cs);
      return ConfigStatus::controller_refused;
    }
    return ConfigStatus::ok;
  }
  bool ready() const noexcept { return joint_.has_value() || tendon_.has_value(); }

  ControlStatus update(const Input& in, const Reference& ref, Output& out) noexcept {
    return joint_ ? joint_->update(in, ref, out) : tendon_->update(in, ref, out);
  }
  const Tda& tda() const noexcept { return joint_ ? joint_->tda() : tendon_->tda(); }
  const FloorSettings<float>& floor() const noexcept {
    return joint_ ? joint_->config().floor : tendon_->config().floor;
  }

 private:
  template <class Cfg>
  static void shared(const Config& c, Cfg& k) noexcept {
    for (int j = 0; j < N; ++j) k.stiffness.k(j) = c.stiffness[j];
    k.stiffness.ki = c.ki;
    k.stiffness.integrator_limit = c.integrator_limit;
    k.safety.u_max = c.u_max;
    k.safety.saturation = c.saturation == 0 ? Saturation::scale : Saturation::clamp;
    k.safety.drive_limit = c.drive_limit;
    k.safety.back_emf = c.back_emf;
    k.safety.max_tension_reading = c.max_tension_reading;
    k.safety.max_velocity_reading = c.max_velocity_reading;
    k.safety.max_angle_reading = c.max_angle_reading;
    k.safety.fault_decay_time = c.fault_decay_time;
    k.safety.lock_gain = c.lock_gain;
    k.safety.slack_guard_gain = c.slack_guard_gain;
    k.floor.motor_dc_gain = c.floor_dc_gain;
    k.floor.stall_voltage = c.floor_stall_voltage;
    k.floor.offset = c.floor_offset;
    k.dt = c.dt;
  }

  std::optional<Joint> joint_;
  std::optional<Tendon> tendon_;
};

}  // namespace tendon::pil
