#pragma once
// A configuration every law accepts, for the tests of the settings and of
// what the controller does with them: loop gains k_p 30 (k_pi 0.05 in joint
// space), k_d 20, K 0.2 N·m/rad per joint, u_max 24 V, the rest at its
// defaults.

#include <type_traits>

#include <tendon/joint_space_controller.hpp>

namespace tendon_test {

template <class C>
typename C::Config valid_config() {
  using S = typename C::Scalar;
  typename C::Config c;
  if constexpr (std::is_same_v<typename C::Gains, tendon::JointSpaceGains<C::kJoints, S>>) {
    c.gains.kp.setConstant(S(30));
    c.gains.kp_internal = S(0.05);
  } else {
    c.gains.kp = S(30);
  }
  c.gains.kd = S(20);
  c.stiffness.k.setConstant(S(0.2));
  c.safety.u_max = S(24);
  return c;
}

}  // namespace tendon_test
