/// \file
/// A finger whose moment arms change with the pose, on the target (QEMU,
/// semihosting, -icount): the constants that `tendon-sim tune --emit-cpp`
/// wrote for fingers/examples/pose-dependent.json
/// (examples/firmware/fingers/pose_dependent.hpp) build the arms
/// (tendon::PoseMap, checked over the joint range on the target) and the
/// joint-space controller, which follows the measured pose: 1000 ticks with
/// the joints moving through their range. Every tick must be ok, its command
/// within the rated voltage, its tensions within [f_min, f_max], and R(q) f_d
/// the stiffness torque K (q_d - q) of (22) with R(q) summed here from the
/// header's coefficients at that tick's pose, not the arms at q = 0. Prints
/// the instructions of a tick (the map, the TDA's tables and the floor
/// rebuilt, then the law) and returns 0, or names the first failure. Built
/// with TENDON_FW_FINGER_HEADER (and _NAMESPACE) it runs that header's
/// finger instead: fw_pose_check_3, the three-joint template of `tendon-sim
/// finger --template 3 --pose-dependent`. With TENDON_FW_TICK_BUDGET, a
/// tick of more instructions than that fails.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

// clang-format off
#ifdef TENDON_FW_FINGER_HEADER
#include TENDON_FW_FINGER_HEADER  // another such finger's header (fw_pose_check_3: three joints)
#else
#include "fingers/pose_dependent.hpp"
#endif
// clang-format on
#ifndef TENDON_FW_FINGER_NAMESPACE
#define TENDON_FW_FINGER_NAMESPACE pose_finger
#endif
namespace tendon_finger = TENDON_FW_FINGER_NAMESPACE;
#include "finger_loop.hpp"
#include "icount.hpp"
#include "semihosted.hpp"

extern "C" const char tendon_fw_image_name[] = "fw_pose_check";

namespace {

using S = float;
using Loop = fw::FingerLoop<S>;
constexpr int N = Loop::N;
constexpr int kTicks = 1000;
static_assert(Loop::kFollowsPose, "the pose-dependent finger's header must give its arms");

int fail(const char* what, int tick, double value) {
  std::printf("fw_pose_check: FAIL at tick %d: %s (%g)\n", tick, what, value);
  return 1;
}

std::uint32_t counts[kTicks];
Loop loop;

}  // namespace

int main() {
  initialise_monitor_handles();
  if (!loop.init()) return fail("the emitted constants or the arms were refused", 0, 0.0);
  fw::InstructionCounter counter;
  counter.calibrate();
  if (!counter.deterministic()) std::puts("fw_pose_check: counts inexact (run QEMU with -icount)");
  const auto coefficients = tendon_finger::arm_coefficients<S>();
  typename Loop::Controller::Tda::Result rest;
  (void)loop.controller().tda().solve(Eigen::Matrix<S, N, 1>::Zero(), rest);
  static Loop::Input in;
  static Loop::Reference ref;
  static Loop::Output out;
  in.tension = rest.f;
  ref.mode = tendon::ControlMode::stiffness;
  double worst_stale = 0.0;  // how far the arms at q = 0 would be from the torque asked for [N·m]
  for (int k = 0; k < kTicks; ++k) {
    // From q = 0 towards 80% of each joint's upper limit; q_d a little ahead.
    const S s = S(k) / S(kTicks);
    for (int j = 0; j < N; ++j) {
      in.joint_angle(j) = S(0.8f) * s * tendon_finger::kQMax_as<S>[j];
      ref.q_d(j) = in.joint_angle(j) + S(0.05f);
    }
    tendon::ControlStatus st = tendon::ControlStatus::ok;
    counts[k] = counter.count([](void* p) { *static_cast<tendon::ControlStatus*>(p) = loop.tick(in, ref, out); }, &st);
    if (st != tendon::ControlStatus::ok) return fail("status not ok", k, static_cast<double>(st));
    for (int i = 0; i < N + 1; ++i) {
      if (!std::isfinite(out.u(i)) || std::abs(out.u(i)) > S(tendon_finger::kUMax))
        return fail("command beyond u_max", k, out.u(i));
      if (out.f_d(i) < S(tendon_finger::kFMin) * S(0.9999f) || out.f_d(i) > S(tendon_finger::kFMax) * S(1.0001f))
        return fail("tension request outside the limits", k, out.f_d(i));
    }
    // R(q) from the header's coefficients: sum_c c[c](j, i) q_j^c.
    Eigen::Matrix<S, N, N + 1> r = Eigen::Matrix<S, N, N + 1>::Zero();
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N + 1; ++i) {
        S power = S(1);
        for (const auto& c : coefficients) {
          r(j, i) += c(j, i) * power;
          power *= in.joint_angle(j);
        }
      }
    const Eigen::Matrix<S, N, 1> tau = r * out.f_d;
    const Eigen::Matrix<S, N, 1> stale = coefficients[0] * out.f_d;
    for (int j = 0; j < N; ++j) {
      const S want = S(tendon_finger::kStiffness[j]) * (ref.q_d(j) - in.joint_angle(j));
      if (std::abs(tau(j) - want) > S(1e-3f) * std::abs(want) + S(2e-5f))
        return fail("R(q) f_d is not K (q_d - q)", k, tau(j));
      worst_stale = std::fmax(worst_stale, static_cast<double>(std::abs(stale(j) - want)));
    }
  }
  if (!(worst_stale > 1e-3))
    return fail("the arms at q = 0 give the same torque: the pose is not followed", 0, worst_stale);
  std::sort(counts, counts + kTicks);
  std::printf("fw_pose_check: tick instructions: max %lu, median %lu; R(0) f_d would be off by up to %.4f N*m\n",
              static_cast<unsigned long>(counts[kTicks - 1]), static_cast<unsigned long>(counts[kTicks / 2]),
              worst_stale);
#ifdef TENDON_FW_TICK_BUDGET
  // The tick's budget in instructions (exact under -icount, so a count, not a time).
  if (counter.deterministic() && counts[kTicks - 1] > static_cast<std::uint32_t>(TENDON_FW_TICK_BUDGET))
    return fail("the tick's instructions exceed the budget", kTicks, static_cast<double>(counts[kTicks - 1]));
#endif
  std::printf("fw_pose_check: %d joints, %d ticks on the arms at the measured pose ok\n", N, kTicks);
  return 0;
}
