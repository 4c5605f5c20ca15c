/// \file
/// The C runtime hooks of the semihosting test images (semihosted.hpp).
#include "semihosted.hpp"

#include <cstdio>
#include <cstdlib>

extern "C" {
// newlib's exit() runs __libc_fini_array, which calls _fini; the C runtime
// here has no crti/crtn, so both hooks are empty.
void _init() {}
void _fini() {}
// startup.cpp hands main's value here: the exit code QEMU returns.
__attribute__((noreturn)) void tendon_fw_after_main(int rc) { std::exit(rc); }
__attribute__((noreturn)) void HardFault_Handler() {
  std::printf("%s: HardFault\n", tendon_fw_image_name);
  std::fflush(stdout);
  std::_Exit(3);
}
}
