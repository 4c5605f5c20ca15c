/// \file
/// A deliberately bad image: it allocates, computes in double and returns 1.
/// The firmware tests run their checks on it and expect them to fail, which
/// shows the checks can fail.
#include <cstdio>
#include <cstdlib>

#include "semihosted.hpp"

extern "C" const char tendon_fw_image_name[] = "fw_canary";

volatile double tendon_fw_canary_value = 1.5;

int main() {
  initialise_monitor_handles();
  void* p = std::malloc(16);
  // double to 64-bit integer is a library call (__aeabi_d2lz) on both
  // cores, even the M7 whose FPU does double arithmetic.
  const long long x = static_cast<long long>(tendon_fw_canary_value * 3.0);
  std::printf("canary: %s and computed %d\n", p != nullptr ? "allocated" : "failed to allocate", static_cast<int>(x));
  std::free(p);
  return 1;
}
