/// \file
/// fw_control for a finger of your own: the controller built from the
/// constants of `tendon-sim tune --finger FILE --emit-cpp HEADER`
/// (finger_loop.hpp), holding the joints at zero. Swap the header below for
/// yours; main.cpp and drivers.hpp are fw_control's.

// clang-format off
#include "fingers/two_joint.hpp"  // tendon-sim tune --finger fingers/examples/two-joint.json --emit-cpp ...
// clang-format on
#include "finger_loop.hpp"
#include "finger_tick.hpp"
#include "image.hpp"

namespace {

using Loop = fw::FingerLoop<fw::Scalar>;

Loop loop;
Loop::Reference target;  // the position to hold

}  // namespace

bool fw::image::init() noexcept {
  target.mode = tendon::ControlMode::stiffness;
  target.q_d.setZero();
  return loop.init();
}

bool fw::image::tick() noexcept {
  Loop::Output out;
  return !is_fault(finger_tick(0, loop.controller(), target, out));
}
