/// \file
/// fw_control for a finger of your own: the controller built from the
/// constants of `tendon-sim tune --finger FILE --emit-cpp HEADER`
/// (finger_loop.hpp), holding the joints at zero. The header is the
/// firmware configure's TENDON_FW_FINGER_HEADER (default
/// fingers/two_joint.hpp) in namespace TENDON_FW_FINGER_NAMESPACE (default
/// tendon_finger, tune's --emit-namespace); main.cpp and drivers.hpp are
/// fw_control's.

// clang-format off
#ifdef TENDON_FW_FINGER_HEADER
#include TENDON_FW_FINGER_HEADER
#else
#include "fingers/two_joint.hpp"  // tendon-sim tune --finger fingers/examples/two-joint.json --emit-cpp ...
#endif
// clang-format on
#ifdef TENDON_FW_FINGER_NAMESPACE
namespace tendon_finger = TENDON_FW_FINGER_NAMESPACE;
#endif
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
