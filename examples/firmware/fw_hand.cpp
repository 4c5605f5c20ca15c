/// \file
/// A whole hand's fingers on one Cortex-M4F: two 3-joint fingers and a
/// 4-joint thumb (hand_loop.hpp), all three ticked from one SysTick handler
/// at 1 kHz. Until the board's drivers are wired in, the readings are
/// those of each finger at rest on its preload. Flags and symbol checks of
/// fw_control; its size is the hand's flash and RAM (docs/firmware.md).

#include <cstdint>

// clang-format off
#include "fingers/thumb.hpp"  // tendon-sim tune --finger fingers/examples/thumb.json --emit-cpp ... --emit-namespace thumb_finger
// clang-format on
#include "board.hpp"
#include "hand_loop.hpp"

#ifndef TENDON_FW_SCALAR
#define TENDON_FW_SCALAR float
#endif

namespace {

using S = TENDON_FW_SCALAR;
using Hand = fw::HandLoop<S>;

Hand hand;
Hand::Tick t;  // the drivers' readings, the references, the commands

}  // namespace

/// Motor voltages of the last tick: index (4), middle (4), thumb (5) [V].
volatile S tendon_fw_motor_voltage[13];
volatile std::uint32_t tendon_fw_ticks;

extern "C" void SysTick_Handler() {
  hand.tick(t);
  for (int i = 0; i < 4; ++i) {
    tendon_fw_motor_voltage[i] = t.index_out.u(i);
    tendon_fw_motor_voltage[4 + i] = t.middle_out.u(i);
  }
  for (int i = 0; i < Hand::kThumb + 1; ++i) tendon_fw_motor_voltage[8 + i] = t.thumb_out.u(i);
  tendon_fw_ticks = tendon_fw_ticks + 1u;
}

int main() {
  if (!hand.init()) {
    for (;;) fw::board::wait_for_interrupt();  // refused configuration: never start the motors
  }
  t.index_in.tension = hand.index().preload_tensions();
  t.middle_in.tension = t.index_in.tension;
  t.thumb_in.tension = hand.thumb().preload_tensions();
  fw::board::start_systick(fw::board::kCoreClockHz / 1000u);  // 1 kHz
  fw::board::enable_interrupts();
  for (;;) fw::board::wait_for_interrupt();
}
