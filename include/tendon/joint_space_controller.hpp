#pragma once
/// \file
/// The joint-space torque controller of section 7, law (30):
///   u = -P^T K_p (tau_bar - tau_bar_d) - k_d xdot,
/// with K_p = diag(k_p I, k_pi), tau_bar = P f from the measured tensions
/// (4) and tau_bar_d = (alpha tau_d; t_d) from the TDA. Its closed loop with
/// the stiffness law is the decoupled first-order response (35).

#include <optional>

#include "tendon/controller_common.hpp"

namespace tendon {

/// Joint-space controller (30). One update() per control tick: readings
/// and reference in, motor voltages and a status out; allocation-free,
/// noexcept, constant time.
template <int N, class Scalar = double>
class JointSpaceController {
 public:
  using Tda = TensionDistribution<N, Scalar>;
  using Gains = ControllerGains<N, Scalar>;
  using Input = ControllerInput<N, Scalar>;
  using Reference = ControllerReference<N, Scalar>;
  using Output = ControllerOutput<N, Scalar>;

  /// Builds the controller from a configured TDA and gains; refuses bad
  /// gains with a ControllerConfigStatus.
  [[nodiscard]] static std::optional<JointSpaceController> create(const Tda& tda, const Gains& gains,
                                                                  ControllerConfigStatus* status = nullptr) noexcept {
    const ControllerConfigStatus s = detail::ControllerCore<N, Scalar>::check(gains);
    if (status != nullptr) *status = s;
    if (s != ControllerConfigStatus::ok) return std::nullopt;
    return JointSpaceController(tda, gains);
  }

  /// One tick of (30) (with (22) in stiffness mode).
  [[nodiscard]] ControlStatus update(const Input& reading, const Reference& ref, Output& out) noexcept {
    using Tick = typename detail::ControllerCore<N, Scalar>::Tick;
    Input in;  // the readings the law uses (a bad one replaced, see ControllerGains::fault_decay_time)
    const Tick tick = core_.accept(reading, ref, in, out);
    if (tick == Tick::held) return out.status;
    const auto& map = tda_.map();
    const Gains& g = core_.gains();
    out.tau_d = core_.desired_torque(in, ref, tick);
    (void)tda_.solve(out.tau_d, out.tda);
    out.f_d = core_.requested_tensions(out.tda, tda_.limits());
    // tau_bar - tau_bar_d = P f - (alpha tau_d; t_d); for a capped paper
    // iterate, whose tensions leave the limits, P f - P f_d with f_d clamped.
    typename Tda::Map::AugmentedVector e = map.augmented_torques(in.tension);
    if (out.tda.status == SolveStatus::capped) {
      e -= map.augmented_torques(out.f_d);
    } else {
      e.template head<N>() -= out.tda.alpha * out.tau_d;
      e(N) -= out.tda.t;
    }
    e.template head<N>() *= g.kp;
    e(N) *= g.kp_internal;
    out.u = -(map.P().transpose() * e) - g.kd * in.actuator_velocity;
    core_.guard(in, tda_.limits().f_min, out);
    core_.finish(in, ref, out, tick);
    return out.status;
  }

  /// Clears the integrator and the fault hold.
  void reset() noexcept { core_.reset(); }

  const Tda& tda() const noexcept { return tda_; }
  const Gains& gains() const noexcept { return core_.gains(); }

 private:
  JointSpaceController(const Tda& tda, const Gains& gains) noexcept : tda_(tda), core_(gains) {}

  Tda tda_;
  detail::ControllerCore<N, Scalar> core_;
};

}  // namespace tendon
