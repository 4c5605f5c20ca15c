#pragma once
/// \file
/// The tendon-space torque controller of section 6, laws (20)(21):
///   f_d = P^-1 (tau_d; t_d)  (the TDA's tensions),
///   u   = -k_p (f - f_d) - k_d xdot,
/// an independent tension servo per tendon. Its closed loop with the
/// stiffness law couples the joints through R R^T, (27).

#include <optional>

#include "tendon/controller_common.hpp"

namespace tendon {

/// Tendon-space controller (20)(21), the conventional baseline. Same
/// interface and guarantees as JointSpaceController; kp_internal is unused.
template <int N, class Scalar = double>
class TendonSpaceController {
 public:
  using Tda = TensionDistribution<N, Scalar>;
  using Gains = ControllerGains<N, Scalar>;
  using Input = ControllerInput<N, Scalar>;
  using Reference = ControllerReference<N, Scalar>;
  using Output = ControllerOutput<N, Scalar>;

  [[nodiscard]] static std::optional<TendonSpaceController> create(const Tda& tda, const Gains& gains,
                                                                   ControllerConfigStatus* status = nullptr) noexcept {
    const ControllerConfigStatus s = detail::ControllerCore<N, Scalar>::check(gains);
    if (status != nullptr) *status = s;
    if (s != ControllerConfigStatus::ok) return std::nullopt;
    return TendonSpaceController(tda, gains);
  }

  /// One tick of (20)(21) (with (22) in stiffness mode).
  [[nodiscard]] ControlStatus update(const Input& reading, const Reference& ref, Output& out) noexcept {
    using Tick = typename detail::ControllerCore<N, Scalar>::Tick;
    Input in;  // the readings the law uses (a bad one replaced, see ControllerGains::fault_decay_time)
    const Tick tick = core_.accept(reading, ref, in, out);
    if (tick == Tick::held) return out.status;
    const Gains& g = core_.gains();
    out.tau_d = core_.desired_torque(in, ref, tick);
    (void)tda_.solve(out.tau_d, out.tda);
    // (20): P^-1 (alpha tau_d; t_d) is exactly the TDA's f = alpha v + t w
    // (a capped paper iterate is clamped into the limits first).
    out.f_d = core_.requested_tensions(out.tda, tda_.limits());
    out.u = -g.kp * (in.tension - out.f_d) - g.kd * in.actuator_velocity;
    core_.guard(in, tda_.limits().f_min, out);
    core_.finish(in, ref, out, tick);
    return out.status;
  }

  void reset() noexcept { core_.reset(); }

  const Tda& tda() const noexcept { return tda_; }
  const Gains& gains() const noexcept { return core_.gains(); }

 private:
  TendonSpaceController(const Tda& tda, const Gains& gains) noexcept : tda_(tda), core_(gains) {}

  Tda tda_;
  detail::ControllerCore<N, Scalar> core_;
};

}  // namespace tendon
