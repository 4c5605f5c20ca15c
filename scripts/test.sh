#!/usr/bin/env bash
# Builds and runs the whole test suite: the layout check (.clang-format),
# the release build (g++), the sanitizer build (clang), then the Cortex-M4F firmware images under
# QEMU (when the arm-none-eabi toolchain is installed, which setup.sh does unless
# TENDON_FIRMWARE=0), then a short run of each libFuzzer harness (unless
# TENDON_FUZZ=0; each run lasts TENDON_FUZZ_SECONDS, 15 s by default, starting
# from the seed corpus in fuzz/corpus). Each step stops the run if it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/check_format.sh
cmake --workflow --preset release
cmake --workflow --preset asan
if command -v arm-none-eabi-g++ >/dev/null && command -v qemu-system-arm >/dev/null; then
  cmake --workflow --preset firmware-m4
else
  echo "test: arm-none-eabi-g++ or qemu-system-arm missing, firmware-m4 skipped" >&2
fi
if [ "${TENDON_FUZZ:-1}" = 1 ]; then
  cmake --preset fuzz -DTENDON_FUZZ_SECONDS="${TENDON_FUZZ_SECONDS:-15}"
  cmake --build --preset fuzz
  ctest --preset fuzz
else
  echo "test: TENDON_FUZZ=0, fuzz harnesses skipped" >&2
fi
