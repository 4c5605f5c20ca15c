// Sends one sync message through the processor-in-the-loop link's frames
// and reads it back, through the installed (or added) package, built as a
// target's firmware would build it; the exit status tells the test runner.
#include <cstdint>

#include <tendon/pil.hpp>

int main() {
  namespace pil = tendon::pil;
  const char check[] = "123456789";
  if (pil::link::crc16(reinterpret_cast<const std::uint8_t*>(check), 9) != 0x29B1u) return 1;
  std::uint8_t payload[pil::link::kMaxPayload];
  std::uint8_t frame[pil::link::kMaxFrame];
  const std::size_t n = pil::link::encode_frame(payload, pil::encode_sync(1234u, payload), frame);
  pil::link::FrameReceiver rx;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (rx.push(frame[i])) return 2;  // no frame ends before its delimiter
  }
  if (!rx.push(frame[n - 1]) || rx.status() != pil::link::FrameStatus::ok) return 3;
  std::uint32_t tick = 0;
  if (!pil::decode_sync(rx.payload(), rx.length(), tick)) return 4;
  return tick == 1234u ? 0 : 5;
}
