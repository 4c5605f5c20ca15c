#pragma once
/// \file
/// The few Cortex-M registers main.cpp touches: SysTick and the interrupt
/// mask, at the addresses of the ARMv7-M architecture (any Cortex-M3/M4/M7
/// part), and the core clock. A port sets its clock and keeps the rest; its
/// sensors and drivers go behind drivers.hpp.

#include <cstdint>

namespace fw::board {

/// A 32-bit memory-mapped register.
inline volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

/// Core clock of the board the images run on [Hz]: the MPS2 FPGA images
/// that QEMU models clock the core at 25 MHz. A port to a real part sets its own value
/// (e.g. 168000000).
#ifndef TENDON_FW_CORE_CLOCK_HZ
#define TENDON_FW_CORE_CLOCK_HZ 25000000u
#endif
inline constexpr std::uint32_t kCoreClockHz = TENDON_FW_CORE_CLOCK_HZ;

// SysTick (ARMv7-M B3.3).
inline constexpr std::uintptr_t kSysTickCtrl = 0xE000E010u;
inline constexpr std::uintptr_t kSysTickLoad = 0xE000E014u;
inline constexpr std::uintptr_t kSysTickVal = 0xE000E018u;
inline constexpr std::uint32_t kSysTickEnable = 1u << 0;
inline constexpr std::uint32_t kSysTickInterrupt = 1u << 1;
inline constexpr std::uint32_t kSysTickCoreClock = 1u << 2;

// System control block: priority of SysTick (SHPR3 bits 31:24).
inline constexpr std::uintptr_t kShpr3 = 0xE000ED20u;

/// Starts SysTick on the core clock with an interrupt every `period_ticks`
/// core cycles (1 .. 2^24).
inline void start_systick(std::uint32_t period_ticks) noexcept {
  reg(kSysTickCtrl) = 0;
  reg(kSysTickLoad) = period_ticks - 1u;
  reg(kSysTickVal) = 0;
  reg(kSysTickCtrl) = kSysTickEnable | kSysTickInterrupt | kSysTickCoreClock;
}

inline void stop_systick() noexcept { reg(kSysTickCtrl) = 0; }

inline void enable_interrupts() noexcept { asm volatile("cpsie i" ::: "memory"); }
inline void disable_interrupts() noexcept { asm volatile("cpsid i" ::: "memory"); }
inline void wait_for_interrupt() noexcept { asm volatile("wfi" ::: "memory"); }

}  // namespace fw::board
