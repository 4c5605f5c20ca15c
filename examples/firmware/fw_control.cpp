/// \file
/// The image a user would flash: startup.cpp's vector table and reset
/// handler, SysTick at 1 kHz, and a SysTick handler that runs one control
/// tick on the next reading of a fixed sensor log and writes the motor
/// commands where a driver would pick them up. No stdio, no semihosting,
/// no heap.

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

/// Motor commands of the last tick, one per tendon: the hand-off to the
/// motor drivers (volatile: written for hardware the compiler cannot see).
volatile S tendon_fw_motor_command[4];
/// Ticks run, and ticks that reported a problem.
volatile std::uint32_t tendon_fw_ticks;
volatile std::uint32_t tendon_fw_bad_ticks;

extern "C" void SysTick_Handler() {
  fw::ControlLoop<S>::TendonVector u;
  const bool ok = loop.tick(u);
  for (int i = 0; i < 4; ++i) tendon_fw_motor_command[i] = u(i);
  tendon_fw_ticks = tendon_fw_ticks + 1u;
  if (!ok) tendon_fw_bad_ticks = tendon_fw_bad_ticks + 1u;
}

int main() {
  if (!loop.init()) {
    for (;;) fw::board::wait_for_interrupt();  // refused configuration: never start the motors
  }
  fw::board::start_systick(fw::board::kCoreClockHz / 1000u);  // 1 kHz
  fw::board::enable_interrupts();
  for (;;) fw::board::wait_for_interrupt();
}
