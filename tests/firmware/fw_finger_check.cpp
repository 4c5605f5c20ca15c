/// \file
/// fw_finger's controller under QEMU (semihosting): the constants that
/// `tendon-sim tune --emit-cpp` wrote for fingers/examples/two-joint.json
/// (examples/firmware/fingers/two_joint.hpp) build the map, the tension
/// distribution and the joint-space controller on the target, and a held
/// step reference runs 1000 ticks on readings at rest. Every tick must be
/// ok, its command finite and within the rated voltage, its tensions within
/// [f_min, f_max], and R f_d the stiffness torque K (q_d - q) of (22) (the
/// step is small enough that the TDA need not scale; the tension floor's
/// margin lies along w, which R does not see). Prints one line and
/// returns 0, or names the first failure and returns 1.
#include <cmath>
#include <cstdio>
#include <cstdlib>

// clang-format off
#include "fingers/two_joint.hpp"
// clang-format on
#include "finger_loop.hpp"
#include "semihosted.hpp"

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

extern "C" const char tendon_fw_image_name[] = "fw_finger_check";

namespace {

using S = TENDON_FW_SCALAR;
using Loop = fw::FingerLoop<S>;
constexpr int N = Loop::N;

int fail(const char* what, int tick, double value) {
  std::printf("fw_finger_check: FAIL at tick %d: %s (%g)\n", tick, what, value);
  return 1;
}

}  // namespace

int main() {
  initialise_monitor_handles();
  static Loop loop;
  if (!loop.init()) return fail("the emitted constants were refused", 0, 0.0);
  const auto& tda = loop.controller().tda();
  // The tension floor is on: the controller's TDA plans at f_min + offset.
  const S floor = S(tendon_finger::kFMin + tendon_finger::kFloorOffset);
  if (!(tendon_finger::kFloorOffset > 0.0) || std::abs(tda.limits().f_min - floor) > S(1e-5f) * floor)
    return fail("the planning floor is not f_min + the floor's offset", 0, static_cast<double>(tda.limits().f_min));
  typename Loop::Controller::Tda::Result rest;
  (void)tda.solve(Eigen::Matrix<S, N, 1>::Zero(), rest);
  Loop::Input in;
  in.tension = rest.f;
  Loop::Reference ref;
  ref.mode = tendon::ControlMode::stiffness;
  for (int j = 0; j < N; ++j) ref.q_d(j) = S(0.1f) * S(j + 1);  // [rad]
  const S u_max = S(tendon_finger::kUMax);
  double most = 0.0;
  for (int k = 0; k < 1000; ++k) {
    Loop::Output out;
    const tendon::ControlStatus st = loop.tick(in, ref, out);
    if (st != tendon::ControlStatus::ok) return fail("status not ok", k, static_cast<double>(st));
    if (!(out.margin >= S(0))) return fail("negative floor margin", k, static_cast<double>(out.margin));
    for (int i = 0; i < N + 1; ++i) {
      if (!std::isfinite(out.u(i)) || std::abs(out.u(i)) > u_max) return fail("command beyond u_max", k, out.u(i));
      if (out.f_d(i) < S(tendon_finger::kFMin) * S(0.9999f) || out.f_d(i) > S(tendon_finger::kFMax) * S(1.0001f))
        return fail("tension request outside the limits", k, out.f_d(i));
      most = std::fmax(most, static_cast<double>(std::abs(out.u(i))));
    }
    const Eigen::Matrix<S, N, 1> tau = tda.map().R() * out.f_d;
    for (int j = 0; j < N; ++j) {
      const S want = S(tendon_finger::kStiffness[j]) * ref.q_d(j);
      if (std::abs(tau(j) - want) > S(1e-4f) * std::abs(want) + S(1e-6f)) return fail("R f_d is not K q_d", k, tau(j));
    }
  }
  std::printf("fw_finger_check: %d joints from the emitted constants, 1000 ticks ok, largest |u| %.3f V\n", N, most);
  return 0;
}
