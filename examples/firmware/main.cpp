/// \file
/// The start-up and the SysTick handler of every image, written once:
/// main() builds the image's controllers (image.hpp) and starts SysTick at
/// image::kRateHz; each SysTick interrupt runs one control tick of every
/// finger. startup.cpp's vector table points at the handler. No stdio, no
/// semihosting, no heap.

#include <cstdint>

#include "board.hpp"
#include "image.hpp"

/// Ticks run, and ticks in which a finger's tick was a fault, for a
/// debugger or a status LED.
volatile std::uint32_t tendon_fw_ticks;
volatile std::uint32_t tendon_fw_fault_ticks;

extern "C" void SysTick_Handler() {
  if (!fw::image::tick()) tendon_fw_fault_ticks = tendon_fw_fault_ticks + 1u;
  tendon_fw_ticks = tendon_fw_ticks + 1u;
}

int main() {
  if (!fw::image::init()) {
    for (;;) fw::board::wait_for_interrupt();  // refused configuration: never start the motors
  }
  fw::board::start_systick(fw::board::kCoreClockHz / fw::image::kRateHz);
  fw::board::enable_interrupts();
  for (;;) fw::board::wait_for_interrupt();
}
