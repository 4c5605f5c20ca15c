# Shared part of the arm-none-eabi toolchain files (Debian's gcc-arm-none-eabi
# and libstdc++-arm-none-eabi-newlib). The including file sets
#   TENDON_ARM_CPU_FLAGS  -mcpu/-mfpu/-mfloat-abi of the core
#   TENDON_QEMU_MACHINE   the qemu-system-arm board that runs such a core
# Everything here applies to the whole build, on purpose: the Eigen macros
# change the layout of fixed-size types, so every translation unit of an image
# must see the same values.

set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
# No operating system to link a test program against: compiler checks build
# static libraries instead of executables.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Programs (qemu, python, the host compiler) come from the host; there is no
# sysroot, so headers and packages (Eigen, header-only) come from the host too.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)

# -ffunction-sections/-fdata-sections with --gc-sections: unreferenced code
#   (and what it would pull from newlib) stays out of the image.
# -fno-threadsafe-statics: otherwise a function-local static in Eigen pulls
#   __cxa_guard_acquire, the exception machinery and malloc.
# EIGEN_MAX_STATIC_ALIGN_BYTES=0: natural alignment (Eigen would pad
#   fixed-size types to 16 bytes for SIMD the core does not have).
# NDEBUG and EIGEN_NO_DEBUG in every configuration: newlib's __assert_func
#   pulls fiprintf and malloc.
# -fno-math-errno: the library never reads errno; with it sqrt is one
#   VSQRT instruction instead of a call into newlib, whose errno drags in
#   its 1 KiB reentrancy structure (.data).
set(_tendon_arm_common "${TENDON_ARM_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno")
set(_tendon_arm_defs "-DNDEBUG -DEIGEN_NO_DEBUG -DEIGEN_MAX_STATIC_ALIGN_BYTES=0")
set(CMAKE_C_FLAGS_INIT "${_tendon_arm_common} ${_tendon_arm_defs} -Wdouble-promotion")
set(CMAKE_CXX_FLAGS_INIT "${_tendon_arm_common} ${_tendon_arm_defs} -Wdouble-promotion -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${TENDON_ARM_CPU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${TENDON_ARM_CPU_FLAGS} -Wl,--gc-sections")
set(CMAKE_EXECUTABLE_SUFFIX_C .elf)
set(CMAKE_EXECUTABLE_SUFFIX_CXX .elf)

# ctest runs target programs (semihosting images) under QEMU: exit code and
# output come back through semihosting. -icount shift=10 makes the virtual
# clock advance by exactly 1024 ns per instruction, so timers count
# instructions deterministically; sleep=off lets an idle core (WFI) skip to
# the next timer event instead of waiting in real time.
if(NOT DEFINED CMAKE_CROSSCOMPILING_EMULATOR)
  find_program(TENDON_QEMU_SYSTEM_ARM qemu-system-arm)
  if(TENDON_QEMU_SYSTEM_ARM)
    set(CMAKE_CROSSCOMPILING_EMULATOR
      ${TENDON_QEMU_SYSTEM_ARM} -M ${TENDON_QEMU_MACHINE} -nographic -monitor none -serial none
      -semihosting-config enable=on,target=native -icount shift=10,sleep=off -kernel)
  endif()
endif()
