/// \file
/// fw_hand's three controllers under QEMU (semihosting, -icount): two R2
/// index fingers and the 4-joint thumb of hand_loop.hpp, 1000 ticks of a
/// step from rest towards each finger's step (the readings move from the
/// preload towards the target, so that the TDA sees growing torques and
/// saturates on the way). Every command must be finite and within u_max,
/// every requested tension within [f_min, f_max], no tick a fault. Prints
/// the instructions of each finger's tick and of the whole hand's 1 kHz
/// tick (their sum; worst and median), and returns 0, or names the first
/// failure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

// clang-format off
#include "fingers/thumb.hpp"
// clang-format on
#include "hand_loop.hpp"
#include "icount.hpp"
#include "semihosted.hpp"

extern "C" const char tendon_fw_image_name[] = "fw_hand_check";

namespace {

using S = float;
using Hand = fw::HandLoop<S>;
constexpr int kTicks = 1000;

Hand hand;
Hand::Tick t;

int fail(const char* what, int tick, double value) {
  std::printf("fw_hand_check: FAIL at tick %d: %s (%g)\n", tick, what, value);
  return 1;
}

template <class Out>
bool sane(const Out& o, int tendons, S u_max, S f_min, S f_max) {
  for (int i = 0; i < tendons; ++i) {
    if (!std::isfinite(o.u(i)) || std::abs(o.u(i)) > u_max) return false;
    if (o.f_d(i) < f_min * S(0.9999f) || o.f_d(i) > f_max * S(1.0001f)) return false;
  }
  return true;
}

std::uint32_t counts[4][kTicks];

}  // namespace

int main() {
  initialise_monitor_handles();
  if (!hand.init()) return fail("a controller was refused", 0, 0.0);
  fw::InstructionCounter counter;
  counter.calibrate();
  if (!counter.deterministic()) std::puts("fw_hand_check: counts inexact (run QEMU with -icount)");
  typename Hand::Finger::Tda::Result rest3;
  (void)hand.index().tda().solve(Eigen::Matrix<S, 3, 1>::Zero(), rest3);
  typename Hand::Thumb::Tda::Result rest4;
  (void)hand.thumb().tda().solve(Eigen::Matrix<S, Hand::kThumb, 1>::Zero(), rest4);
  const S deg = S(3.14159265f / 180.0f);
  Eigen::Matrix<S, 3, 1> target3;
  target3 << S(0), S(45) * deg, S(90) * deg;
  Eigen::Matrix<S, Hand::kThumb, 1> target4;
  target4 << S(10) * deg, S(30) * deg, S(40) * deg, S(30) * deg;  // thumb.json's step_deg
  t.index_ref.q_d = target3;
  t.middle_ref.q_d = -S(0.5f) * target3;
  t.thumb_ref.q_d = target4;
  for (int k = 0; k < kTicks; ++k) {
    // The finger moves from 0 to its target over the run, its tensions
    // from the preload outward: errors and torques shrink from the largest.
    const S s = S(k) / S(kTicks);
    t.index_in.joint_angle = s * t.index_ref.q_d;
    t.middle_in.joint_angle = s * t.middle_ref.q_d;
    t.thumb_in.joint_angle = s * t.thumb_ref.q_d;
    for (int i = 0; i < 4; ++i) {
      t.index_in.tension(i) = rest3.f(i) * (S(1) + S(0.5f) * s * S(i % 2 == 0 ? 1 : -1));
      t.middle_in.tension(i) = rest3.f(i) * (S(1) + S(0.3f) * s * S(i % 2 == 0 ? -1 : 1));
      t.index_in.actuator_velocity(i) = S(0.01f) * (S(1) - s);
      t.middle_in.actuator_velocity(i) = -S(0.01f) * (S(1) - s);
    }
    for (int i = 0; i < Hand::kThumb + 1; ++i) {
      t.thumb_in.tension(i) = rest4.f(i) * (S(1) + S(0.4f) * s * S(i % 2 == 0 ? 1 : -1));
      t.thumb_in.actuator_velocity(i) = S(0.005f) * (S(1) - s);
    }
    // One hand tick (HandLoop::tick: the three in turn), each finger counted.
    counts[0][k] = counter.count([](void*) { t.status[0] = hand.index_tick(t); }, nullptr);
    counts[1][k] = counter.count([](void*) { t.status[1] = hand.middle_tick(t); }, nullptr);
    counts[2][k] = counter.count([](void*) { t.status[2] = hand.thumb_tick(t); }, nullptr);
    counts[3][k] = counts[0][k] + counts[1][k] + counts[2][k];
    for (int f = 0; f < 3; ++f)
      if (t.status[f] == tendon::ControlStatus::sensor_fault || t.status[f] == tendon::ControlStatus::reference_fault ||
          t.status[f] == tendon::ControlStatus::pose_fault)
        return fail("a fault status", k, f);
    if (!sane(t.index_out, 4, S(24), S(8.9f), S(178)) || !sane(t.middle_out, 4, S(24), S(8.9f), S(178)))
      return fail("an R2 finger's command or tension outside its limits", k, 0.0);
    if (!sane(t.thumb_out, Hand::kThumb + 1, S(thumb_finger::kUMax), S(thumb_finger::kFMin), S(thumb_finger::kFMax)))
      return fail("the thumb's command or tension outside its limits", k, 0.0);
  }
  const char* names[4] = {"index (3 joints)", "middle (3 joints)", "thumb (4 joints)", "the hand's 1 kHz tick"};
  for (int f = 0; f < 4; ++f) {
    std::sort(counts[f], counts[f] + kTicks);
    std::printf("fw_hand_check: %-22s instructions: max %lu, median %lu\n", names[f],
                static_cast<unsigned long>(counts[f][kTicks - 1]), static_cast<unsigned long>(counts[f][kTicks / 2]));
  }
  std::printf("fw_hand_check: %d ticks of 3 fingers ok\n", kTicks);
  return 0;
}
