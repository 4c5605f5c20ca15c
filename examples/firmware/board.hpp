#pragma once
/// \file
/// The few Cortex-M and MPS2 registers the firmware images touch. Addresses
/// are those of the ARMv7-M architecture (SCB, SysTick) and of the MPS2
/// boards QEMU models (CMSDK APB timer 0).

#include <cstdint>

namespace fw::board {

/// A 32-bit memory-mapped register.
inline volatile std::uint32_t& reg(std::uintptr_t address) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

/// Core clock of the board the images run on [Hz]: the MPS2 FPGA images
/// clock the core at 25 MHz. A port to a real part sets its own value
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

// CMSDK APB timer 0 of the MPS2 boards: a 32-bit down-counter on the 25 MHz
// peripheral clock. The self-test uses it to count instructions.
inline constexpr std::uintptr_t kTimer0Ctrl = 0x40000000u;
inline constexpr std::uintptr_t kTimer0Value = 0x40000004u;
inline constexpr std::uintptr_t kTimer0Reload = 0x40000008u;

// CMSDK APB UART 0 of the MPS2 boards (QEMU's first -serial): one byte of
// receive and one of transmit buffer, polled.
inline constexpr std::uintptr_t kUart0Data = 0x40004000u;
inline constexpr std::uintptr_t kUart0State = 0x40004004u;
inline constexpr std::uintptr_t kUart0Ctrl = 0x40004008u;
inline constexpr std::uintptr_t kUart0IntStatus = 0x4000400Cu;
inline constexpr std::uintptr_t kUart0BaudDiv = 0x40004010u;
inline constexpr std::uint32_t kUartRxInterrupt = 1u << 3;  // CTRL: RX interrupt enable; INTSTATUS: RX bit 1
inline constexpr std::uint32_t kUart0RxIrq = 0;             // its NVIC line on the MPS2 boards
// NVIC (ARMv7-M B3.4): set-enable and clear-pending of interrupts 0-31.
inline constexpr std::uintptr_t kNvicIser0 = 0xE000E100u;
inline constexpr std::uintptr_t kNvicIcpr0 = 0xE000E280u;
inline constexpr std::uint32_t kUartTxFull = 1u << 0;
inline constexpr std::uint32_t kUartRxFull = 1u << 1;
inline constexpr std::uint32_t kUartTxEnable = 1u << 0;
inline constexpr std::uint32_t kUartRxEnable = 1u << 1;

/// Enables UART 0's transmitter and receiver, and its receive interrupt
/// in the NVIC, so that a core with interrupts masked (PRIMASK) wakes from
/// WFI when a byte arrives (uart_wait()) without taking a handler. The
/// divisor (16, the least the UART accepts) sets the baud rate of a real
/// part; QEMU moves bytes as fast as its host does.
inline void uart_init() noexcept {
  reg(kUart0BaudDiv) = 16u;
  reg(kUart0Ctrl) = kUartTxEnable | kUartRxEnable | kUartRxInterrupt;
  reg(kNvicIser0) = 1u << kUart0RxIrq;
}
/// Sleeps (WFI) until a received byte waits; interrupts must be masked.
inline void uart_wait() noexcept {
  while ((reg(kUart0State) & kUartRxFull) == 0) asm volatile("wfi" ::: "memory");
  reg(kUart0IntStatus) = 1u << 1;  // clear the receive interrupt (write one to clear)
  reg(kNvicIcpr0) = 1u << kUart0RxIrq;
}
/// True when a received byte waits in the buffer.
inline bool uart_readable() noexcept { return (reg(kUart0State) & kUartRxFull) != 0; }
/// The received byte (call when uart_readable()).
inline std::uint8_t uart_read() noexcept { return static_cast<std::uint8_t>(reg(kUart0Data) & 0xFFu); }
/// Sends one byte once the transmit buffer is empty; gives up after
/// `polls` reads of a buffer that stays full (a stuck line) and returns false.
inline bool uart_write(std::uint8_t byte, std::uint32_t polls = 1000000u) noexcept {
  for (std::uint32_t i = 0; (reg(kUart0State) & kUartTxFull) != 0; ++i) {
    if (i >= polls) return false;
  }
  reg(kUart0Data) = byte;
  return true;
}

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
