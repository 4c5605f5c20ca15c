#pragma once
/// \file
/// UART 0 of the MPS2 boards QEMU models, polled: the link of the
/// processor-in-the-loop image (fw_pil.cpp) to `tendon-sim pil`, which puts
/// QEMU's `-serial stdio` on a pipe. A port to its own board uses its own
/// UART driver (or DMA) and feeds the bytes to tendon::pil::Target alike.

#include <cstdint>

#include "board.hpp"

namespace fw::mps2 {

using board::reg;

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

}  // namespace fw::mps2
