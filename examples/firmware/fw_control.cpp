/// \file
/// The image a user would flash: startup.cpp's vector table and reset
/// handler, SysTick at 1 kHz, and a SysTick handler that runs one control
/// tick (control_loop.hpp: joint-space law (30), stiffness mode, exact TDA)
/// on the next reading of a fixed sensor log and hands the motor voltages
/// to where a driver would pick them up. No stdio, no semihosting, no heap.

#include <cstdint>

#include "board.hpp"
#include "control_loop.hpp"

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

namespace {

using S = TENDON_FW_SCALAR;

fw::ControlLoop<S> loop;

}  // namespace

/// Motor voltages of the last tick, one per tendon [V]: the hand-off to the
/// motor drivers (volatile: written for hardware the compiler cannot see).
volatile S tendon_fw_motor_voltage[4];
/// Ticks run, and ticks whose status was a fault.
volatile std::uint32_t tendon_fw_ticks;
volatile std::uint32_t tendon_fw_fault_ticks;

extern "C" void SysTick_Handler() {
  fw::ControlLoop<S>::Output out;
  const tendon::ControlStatus status = loop.tick(out);
  for (int i = 0; i < 4; ++i) tendon_fw_motor_voltage[i] = out.u(i);
  tendon_fw_ticks = tendon_fw_ticks + 1u;
  if (status == tendon::ControlStatus::sensor_fault || status == tendon::ControlStatus::reference_fault) {
    tendon_fw_fault_ticks = tendon_fw_fault_ticks + 1u;
  }
}

int main() {
  if (!loop.init()) {
    for (;;) fw::board::wait_for_interrupt();  // refused configuration: never start the motors
  }
  fw::board::start_systick(fw::board::kCoreClockHz / 1000u);  // 1 kHz
  fw::board::enable_interrupts();
  for (;;) fw::board::wait_for_interrupt();
}
