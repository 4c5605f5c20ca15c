/// \file
/// fw_control for a finger of your own: the same vector table, SysTick at
/// 1 kHz and handler, with the controller built from the constants of
/// `tendon-sim tune --finger FILE --emit-cpp HEADER` (finger_loop.hpp).
/// Swap the header below for yours. Until the board's drivers are wired in,
/// the readings are those of the finger at rest on its preload.

#include <cstdint>

// clang-format off
#include "fingers/two_joint.hpp"  // tendon-sim tune --finger fingers/examples/two-joint.json --emit-cpp ...
// clang-format on
#include "board.hpp"
#include "finger_loop.hpp"

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

namespace {

using S = TENDON_FW_SCALAR;
using Loop = fw::FingerLoop<S>;
constexpr int kTendons = Loop::N + 1;

Loop loop;
Loop::Input reading;     // the drivers' latest readings
Loop::Reference target;  // the position to hold

}  // namespace

/// Motor voltages of the last tick, one per tendon [V], and the tick counts.
volatile S tendon_fw_motor_voltage[kTendons];
volatile std::uint32_t tendon_fw_ticks;
volatile std::uint32_t tendon_fw_fault_ticks;

extern "C" void SysTick_Handler() {
  Loop::Output out;
  const tendon::ControlStatus status = loop.tick(reading, target, out);
  for (int i = 0; i < kTendons; ++i) tendon_fw_motor_voltage[i] = out.u(i);
  tendon_fw_ticks = tendon_fw_ticks + 1u;
  if (status == tendon::ControlStatus::sensor_fault || status == tendon::ControlStatus::reference_fault) {
    tendon_fw_fault_ticks = tendon_fw_fault_ticks + 1u;
  }
}

int main() {
  if (!loop.init()) {
    for (;;) fw::board::wait_for_interrupt();  // refused configuration: never start the motors
  }
  // At rest on the preload until real readings arrive.
  reading.tension = loop.controller().preload_tensions();
  target.mode = tendon::ControlMode::stiffness;
  target.q_d.setZero();
  fw::board::start_systick(fw::board::kCoreClockHz / 1000u);  // 1 kHz
  fw::board::enable_interrupts();
  for (;;) fw::board::wait_for_interrupt();
}
