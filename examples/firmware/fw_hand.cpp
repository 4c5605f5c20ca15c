/// \file
/// A whole hand's fingers on one Cortex-M4F: two 3-joint fingers and a
/// 4-joint thumb (hand_loop.hpp), all three ticked from main.cpp's SysTick
/// handler at 1 kHz, their readings and motor voltages through the board's
/// drivers (drivers.hpp: finger 0 index, 1 middle, 2 thumb). Flags and
/// symbol checks of fw_control; its size is the hand's flash and RAM
/// (docs/firmware.md).

// clang-format off
#include "fingers/thumb.hpp"  // tendon-sim tune --finger fingers/examples/thumb.json --emit-cpp ... --emit-namespace thumb_finger
// clang-format on
#include "finger_tick.hpp"
#include "hand_loop.hpp"
#include "image.hpp"

namespace {

using Hand = fw::HandLoop<fw::Scalar>;

// The fingers as the drivers number them.
constexpr int kIndexFinger = 0, kMiddleFinger = 1, kThumbFinger = 2;

Hand hand;
Hand::Tick t;  // the readings, the references (q_d = 0), the commands

}  // namespace

bool fw::image::init() noexcept { return hand.init(); }

bool fw::image::tick() noexcept {
  read_sensors(kIndexFinger, t.index_in);
  read_sensors(kMiddleFinger, t.middle_in);
  read_sensors(kThumbFinger, t.thumb_in);
  hand.tick(t);
  write_motors(kIndexFinger, t.index_out);
  write_motors(kMiddleFinger, t.middle_out);
  write_motors(kThumbFinger, t.thumb_out);
  return !is_fault(t.status[0]) && !is_fault(t.status[1]) && !is_fault(t.status[2]);
}
