# Toolchain file: Cortex-M7 with a double-precision FPU (fpv5-d16),
# hard-float ABI; double runs in hardware on this core. Runs under QEMU as
# the mps2-an500 board (Cortex-M7, same memory map as mps2-an386).
#   cmake -S . -B build/fw7 --toolchain cmake/arm-none-eabi-m7d.cmake
set(TENDON_ARM_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(TENDON_QEMU_MACHINE mps2-an500)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
