/// \file
/// Vector table and reset handler shared by the firmware images.
///
/// The reset handler enables the FPU before anything compiled with
/// -mfloat-abi=hard can run (it is naked: its body is the assembly below and
/// nothing else), then copies .data, clears .bss, runs static constructors
/// and calls main(). Symbols come from mps2.ld.

#include <cstdint>

extern "C" {

extern std::uint32_t __stack_top;
extern std::uint32_t __data_load[];
extern std::uint32_t __data_start[];
extern std::uint32_t __data_end[];
extern std::uint32_t __bss_start[];
extern std::uint32_t __bss_end[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

/// Called with main's return value. The default parks the core; the
/// semihosting image replaces it with exit().
__attribute__((weak, noreturn)) void tendon_fw_after_main(int) {
  for (;;) asm volatile("wfi");
}

/// Any exception without its own handler parks the core.
void Default_Handler() {
  for (;;) asm volatile("wfi");
}

void NMI_Handler() __attribute__((weak, alias("Default_Handler")));
void HardFault_Handler() __attribute__((weak, alias("Default_Handler")));
void MemManage_Handler() __attribute__((weak, alias("Default_Handler")));
void BusFault_Handler() __attribute__((weak, alias("Default_Handler")));
void UsageFault_Handler() __attribute__((weak, alias("Default_Handler")));
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));

/// Runs after the FPU is on: the C runtime set-up before main().
__attribute__((used)) void tendon_fw_init_runtime() {
  const std::uint32_t* src = __data_load;
  for (std::uint32_t* dst = __data_start; dst < __data_end; ++dst, ++src) *dst = *src;
  for (std::uint32_t* dst = __bss_start; dst < __bss_end; ++dst) *dst = 0u;
  for (auto* fn = __preinit_array_start; fn < __preinit_array_end; ++fn) (*fn)();
  for (auto* fn = __init_array_start; fn < __init_array_end; ++fn) (*fn)();
}

/// Reset entry. CPACR (0xE000ED88) bits 20-23 give CP10 and CP11 (the FPU)
/// full access; DSB/ISB make the change visible before the next instruction.
/// Then the runtime set-up, main(), and main's value to tendon_fw_after_main
/// (C++ code may not call main itself).
__attribute__((naked, noreturn)) void Reset_Handler() {
  asm volatile(
      "ldr r0, =0xE000ED88\n"
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n"
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "bl tendon_fw_init_runtime\n"
      "bl main\n"
      "b tendon_fw_after_main\n");
}

using Handler = void (*)();

/// The ARMv7-M vector table: initial stack pointer, then the 15 system
/// exceptions. The images enable no external interrupt, so the table stops
/// there.
__attribute__((used, section(".isr_vector"))) const Handler tendon_fw_vectors[16] = {
    reinterpret_cast<Handler>(&__stack_top),
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    SVC_Handler,
    DebugMon_Handler,
    nullptr,
    PendSV_Handler,
    SysTick_Handler,
};

}  // extern "C"
