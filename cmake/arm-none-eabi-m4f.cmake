# Toolchain file: Cortex-M4F (single-precision FPU), hard-float ABI.
# Use float on this core: double arithmetic becomes soft-float library calls.
# Runs under QEMU as the mps2-an386 board (Cortex-M4, flash at 0x0, RAM at
# 0x20000000).
#   cmake -S . -B build/fw --toolchain cmake/arm-none-eabi-m4f.cmake
set(TENDON_ARM_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(TENDON_QEMU_MACHINE mps2-an386)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
