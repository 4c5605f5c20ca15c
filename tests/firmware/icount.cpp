/// \file
/// The calibration functions of icount.hpp, in assembly so that their
/// instruction counts are known exactly: 1, 1001 and 10001 (with the return).
extern "C" {
__attribute__((naked, noinline, used)) void tendon_fw_empty_function(void*) { asm volatile("bx lr\n"); }
__attribute__((naked, noinline, used)) void tendon_fw_thousand_nops(void*) {
  asm volatile(
      ".rept 1000\n"
      "nop\n"
      ".endr\n"
      "bx lr\n");
}
__attribute__((naked, noinline, used)) void tendon_fw_ten_thousand_nops(void*) {
  asm volatile(
      ".rept 10000\n"
      "nop\n"
      ".endr\n"
      "bx lr\n");
}
}
