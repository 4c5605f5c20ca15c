/// \file
/// The image a user would flash, for the R2 index finger (r2_finger.hpp):
/// the joint-space law (30) in stiffness mode (22), the exact tension
/// distribution inside, holding r2_reference()'s pose. main.cpp starts
/// SysTick at 1 kHz and calls tick() from its handler; the readings come
/// from the board's drivers and the motor voltages go back to them
/// (drivers.hpp). No stdio, no semihosting, no heap.

#include <optional>

#include "finger_tick.hpp"
#include "image.hpp"
#include "r2_finger.hpp"

namespace {

using Controller = tendon::JointSpaceController<3, fw::Scalar>;

std::optional<Controller> controller;
Controller::Reference reference;

}  // namespace

bool fw::image::init() noexcept {
  controller = r2_controller<Scalar>();
  reference = r2_reference<Scalar>();
  return controller.has_value();
}

bool fw::image::tick() noexcept {
  Controller::Output out;
  return !is_fault(finger_tick(0, *controller, reference, out));
}
