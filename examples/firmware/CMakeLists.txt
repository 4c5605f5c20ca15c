# The firmware image for a Cortex-M core (preset firmware-m4, or firmware-m7
# for the Cortex-M7 with double): what a firmware project copies.
#   fw_control, fw_control_os  the image a user would flash, at -O2 and -Os
#   fw_finger                  the same for a finger of your own, from the
#                              header of `tendon-sim tune --emit-cpp`
# Sources: startup.cpp (vector table, reset handler), mps2.ld (memory map),
# board.hpp (SysTick, timer), control_loop.hpp and sensor_log.hpp (one
# control tick), fw_control.cpp (the SysTick handler). The self-test, the
# symbol and stack checks around it are in tests/firmware/.
if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_CXX_COMPILER MATCHES "arm-none-eabi")
  message(FATAL_ERROR "TENDON_BUILD_FIRMWARE needs an arm-none-eabi toolchain file, "
    "e.g. --toolchain cmake/arm-none-eabi-m4f.cmake, or: cmake --workflow --preset firmware-m4")
endif()

set(TENDON_FIRMWARE_SCALAR float CACHE STRING "Scalar of the firmware images: float (Cortex-M4F) or double (Cortex-M7 fpv5-d16)")
set_property(CACHE TENDON_FIRMWARE_SCALAR PROPERTY STRINGS float double)

# tendon_fw_image(<name> [SEMIHOSTING] [OPT <flag>] SOURCES <files>...)
# An image: startup.cpp and mps2.ld of this directory, plus SOURCES.
# OPT (default -O2) comes after the configuration's flags, so it wins.
# tests/firmware/ builds its images with it too.
function(tendon_fw_image name)
  cmake_parse_arguments(arg "SEMIHOSTING" "OPT" "SOURCES" ${ARGN})
  if(NOT arg_OPT)
    set(arg_OPT -O2)
  endif()
  set(linker_script ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/mps2.ld)
  add_executable(${name} ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/startup.cpp ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE tendon::tendon tendon_warnings)
  target_compile_definitions(${name} PRIVATE TENDON_FW_SCALAR=${TENDON_FIRMWARE_SCALAR})
  target_compile_options(${name} PRIVATE ${arg_OPT})
  target_link_options(${name} PRIVATE -T${linker_script} -nostartfiles
    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
  if(arg_SEMIHOSTING)
    target_link_options(${name} PRIVATE --specs=rdimon.specs)
  endif()
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS ${linker_script})
endfunction()

# fw_control at -O2 and -Os.
tendon_fw_image(fw_control OPT -O2 SOURCES fw_control.cpp)
tendon_fw_image(fw_control_os OPT -Os SOURCES fw_control.cpp)
# fw_finger: finger_loop.hpp on fingers/two_joint.hpp, as tune emitted it.
tendon_fw_image(fw_finger OPT -O2 SOURCES fw_finger.cpp)
# fw_pil: the controller of a processor-in-the-loop run (tendon-sim pil),
# its configuration from the host, its ticks driven over UART 0. Building
# a controller for the configuration the host sends takes about 6 KiB of
# stack once (the tick about 1 KiB): 16 KiB reserved.
tendon_fw_image(fw_pil OPT -O2 SOURCES fw_pil.cpp icount.cpp)
target_link_options(fw_pil PRIVATE -Wl,--defsym=__stack_size=16384)
# fw_hand: two 3-joint fingers and a 4-joint thumb from one SysTick handler
# (hand_loop.hpp; the thumb's constants in fingers/thumb.hpp, from tune).
tendon_fw_image(fw_hand OPT -O2 SOURCES fw_hand.cpp)
