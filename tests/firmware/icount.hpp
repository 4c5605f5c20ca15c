#pragma once
/// \file
/// Deterministic instruction counts under QEMU (target only; the
/// verification images: fw_selftest, fw_hand_check, fw_pil).
///
/// Under `qemu-system-arm -icount shift=S` the virtual clock advances by
/// exactly 2^S ns per executed instruction, so a timer on that clock counts
/// instructions. The counter here is the MPS2 board's CMSDK timer 0 (25 MHz,
/// 32 bits). It does not rely on knowing S or the timer's rate: it times a
/// block of exactly 10000 NOPs against an empty function and scales by that.
/// With shift=10 an instruction lasts 1024 ns and a timer tick 40 ns, so a
/// reading is off by less than one tick (1/25.6 instruction) and the counts,
/// rounded, are exact. Counts are instructions executed beyond a call of an
/// empty function. Without -icount the virtual clock follows the host's and
/// the counts mean nothing; deterministic() tells the two apart.

#include <cstdint>

#include "board.hpp"

namespace fw {

namespace mps2 {
// CMSDK APB timer 0 of the MPS2 boards: a 32-bit down-counter on the 25 MHz
// peripheral clock.
inline constexpr std::uintptr_t kTimer0Ctrl = 0x40000000u;
inline constexpr std::uintptr_t kTimer0Value = 0x40000004u;
inline constexpr std::uintptr_t kTimer0Reload = 0x40000008u;
}  // namespace mps2

extern "C" void tendon_fw_empty_function(void*);
extern "C" void tendon_fw_thousand_nops(void*);
extern "C" void tendon_fw_ten_thousand_nops(void*);

class InstructionCounter {
 public:
  /// Starts timer 0 free-running and calibrates.
  void calibrate() noexcept {
    board::reg(mps2::kTimer0Ctrl) = 0;
    board::reg(mps2::kTimer0Reload) = 0xFFFFFFFFu;
    board::reg(mps2::kTimer0Value) = 0xFFFFFFFFu;
    board::reg(mps2::kTimer0Ctrl) = 1u;  // enable, no interrupt
    empty_ticks_ = ticks(&tendon_fw_empty_function, nullptr);
    const std::uint32_t t = ticks(&tendon_fw_ten_thousand_nops, nullptr);
    per_ten_thousand_ = t > empty_ticks_ ? t - empty_ticks_ : 1u;
    deterministic_ = true;
    for (int i = 0; i < 3; ++i) {
      deterministic_ = deterministic_ && count(&tendon_fw_thousand_nops, nullptr) == 1000u &&
                       count(&tendon_fw_empty_function, nullptr) == 0u;
    }
  }

  /// True when repeated counts of known code came out exact (QEMU with -icount).
  bool deterministic() const noexcept { return deterministic_; }
  /// Timer ticks per 10000 instructions (256000 with -icount shift=10).
  std::uint32_t ticks_per_ten_thousand() const noexcept { return per_ten_thousand_; }

  /// Instructions executed by fn(context), rounded to the nearest. The
  /// call goes through a laundered pointer, so the compiler can neither
  /// inline it nor move its work outside the two timer reads.
  std::uint32_t count(void (*fn)(void*), void* context) const noexcept {
    const std::uint32_t t = ticks(fn, context);
    const std::uint32_t net = t > empty_ticks_ ? t - empty_ticks_ : 0u;
    return static_cast<std::uint32_t>((std::uint64_t{net} * 10000u + per_ten_thousand_ / 2u) / per_ten_thousand_);
  }

 private:
  /// Calls fn(context) between two reads of the timer.
  static std::uint32_t ticks(void (*fn)(void*), void* context) noexcept {
    asm volatile("" : "+r"(fn), "+r"(context));
    const std::uint32_t before = board::reg(mps2::kTimer0Value);
    asm volatile("" ::: "memory");
    fn(context);
    asm volatile("" ::: "memory");
    const std::uint32_t after = board::reg(mps2::kTimer0Value);
    return before - after;  // a down-counter; unsigned arithmetic survives one wrap
  }

  std::uint32_t empty_ticks_ = 0;
  std::uint32_t per_ten_thousand_ = 1;
  bool deterministic_ = false;
};

}  // namespace fw
