/// \file
/// The processor-in-the-loop image (docs/firmware.md, "Processor in the
/// loop"): the controller runs here, the finger on the host. `tendon-sim
/// pil --image fw_pil` starts it under QEMU (mps2-an386, -icount) with UART
/// 0 on a pipe, sends the controller's configuration, then per 1 kHz tick
/// of simulated time the readings and a sync frame; this image answers each
/// sync with the motor commands (tendon::pil::Target: frames, watchdog,
/// fault hold). It counts the instructions of every controller tick on the
/// board's timer and reports the main stack's high-water mark at the end.
/// Same flags and symbol checks as fw_control: no heap, no exceptions, no
/// stdio, no semihosting, float only. Verification, not an image to copy:
/// a board of your own runs tendon::pil::Target behind its own UART.

#include <cstdint>

#include <tendon/pil/link.hpp>
#include <tendon/pil/protocol.hpp>
#include <tendon/pil/target.hpp>

#include "board.hpp"
#include "icount.hpp"
#include "uart.hpp"

extern "C" {
extern std::uint32_t __stack_limit;  // mps2.ld: the bottom of the main stack
extern std::uint32_t __stack_top;    // and its top
}

namespace {

constexpr std::uint32_t kPaint = 0xC0FFEE11u;

fw::InstructionCounter counter;

std::uint32_t count(void (*fn)(void*), void* context) { return counter.count(fn, context); }

std::uint32_t stack_high_water();

tendon::pil::Target target(&count, &stack_high_water);

__attribute__((noinline)) std::uint32_t* stack_pointer() {
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  return sp;
}

inline volatile std::uint32_t& word(std::uintptr_t a) { return *reinterpret_cast<volatile std::uint32_t*>(a); }

// Paints the unused stack below this frame (addresses as integers: the
// stack is no C++ object), so that the end report can say how deep the
// run went.
__attribute__((noinline)) void paint_stack() {
  const auto sp = reinterpret_cast<std::uintptr_t>(stack_pointer());
  for (auto a = reinterpret_cast<std::uintptr_t>(&__stack_limit); a + 64 < sp; a += 4) word(a) = kPaint;
}

std::uint32_t stack_high_water() {
  auto a = reinterpret_cast<std::uintptr_t>(&__stack_limit);
  const auto top = reinterpret_cast<std::uintptr_t>(&__stack_top);
  while (a < top && word(a) == kPaint) a += 4;
  return static_cast<std::uint32_t>(top - a);
}

std::uint8_t frame[tendon::pil::link::kMaxFrame];

// One received byte through the target, and the frame it answers with:
// counted, so that the end report has the cost of a whole tick.
struct Job {
  std::size_t reply = 0;
};

void take_byte(void* j) {
  auto* job = static_cast<Job*>(j);
  job->reply = target.on_byte(fw::mps2::uart_read(), frame);
}

void send_reply(void* j) {
  const auto* job = static_cast<const Job*>(j);
  for (std::size_t i = 0; i < job->reply; ++i) (void)fw::mps2::uart_write(frame[i]);
}

}  // namespace

int main() {
  paint_stack();
  counter.calibrate();
  fw::board::disable_interrupts();  // WFI wakes on the UART's pending interrupt; no handler runs
  fw::mps2::uart_init();
  Job job;
  std::uint32_t tick_cost = 0;  // instructions since the last reply
  for (;;) {
    // The instruction counter's timer stops while the core sleeps: under
    // QEMU -icount sleep=off, a running timer would make idle time jump to
    // its next deadline.
    fw::board::reg(fw::mps2::kTimer0Ctrl) = 0;
    fw::mps2::uart_wait();
    fw::board::reg(fw::mps2::kTimer0Ctrl) = 1;
    tick_cost += counter.count(&take_byte, &job);
    if (job.reply == 0) continue;
    tick_cost += counter.count(&send_reply, &job);
    // frame[1] is the payload's first byte, its type (COBS's code byte first).
    if (frame[1] == static_cast<std::uint8_t>(tendon::pil::Type::reply)) target.note_tick_cost(tick_cost);
    tick_cost = 0;
  }
}
