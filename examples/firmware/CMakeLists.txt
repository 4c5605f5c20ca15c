# The firmware images for a Cortex-M core (preset firmware-m4, or firmware-m7
# for the Cortex-M7 with double): what a firmware project copies. Each links
# the real-time core alone (tendon::tendon).
#   fw_control, fw_control_os  the R2 index finger, at -O2 and -Os
#   fw_finger                  a finger of your own, from the header of
#                              `tendon-sim tune --emit-cpp` (fingers/)
#   fw_hand                    two 3-joint fingers and a 4-joint thumb
# Shared: startup.cpp (vector table, reset handler), mps2.ld (memory map),
# main.cpp (main and the SysTick handler, written once), board.hpp (SysTick),
# drivers.hpp and drivers.cpp (the board's sensors and motor drivers: stubs
# to fill in), finger_tick.hpp (one finger's tick: read, update, write).
# Each image supplies image.hpp's init() and tick(). The verification images
# (self-test, canary, the checks, the processor-in-the-loop image) and the
# symbol and stack checks are in tests/firmware/.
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

# tendon_fw_app(<name> [OPT <flag>] SOURCES <files>...): an image a user
# flashes: tendon_fw_image() with main.cpp and drivers.cpp; SOURCES define
# image.hpp's init() and tick().
function(tendon_fw_app name)
  cmake_parse_arguments(arg "" "OPT" "SOURCES" ${ARGN})
  if(NOT arg_OPT)
    set(arg_OPT -O2)
  endif()
  tendon_fw_image(${name} OPT ${arg_OPT} SOURCES ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/main.cpp
    ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/drivers.cpp ${arg_SOURCES})
endfunction()

# fw_control at -O2 and -Os: the R2 index finger (r2_finger.hpp).
tendon_fw_app(fw_control OPT -O2 SOURCES fw_control.cpp)
tendon_fw_app(fw_control_os OPT -Os SOURCES fw_control.cpp)
# tendon_fw_finger_app(<name> HEADER <file> [NAMESPACE <ns>]): fw_finger.cpp
# (finger_loop.hpp) on the header `tendon-sim tune --emit-cpp` wrote, whose
# constants are in namespace <ns> (tune's --emit-namespace; default
# tendon_finger).
function(tendon_fw_finger_app name)
  cmake_parse_arguments(arg "" "HEADER;NAMESPACE" "" ${ARGN})
  tendon_fw_app(${name} OPT -O2 SOURCES ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/fw_finger.cpp)
  get_filename_component(header ${arg_HEADER} ABSOLUTE)
  target_compile_definitions(${name} PRIVATE TENDON_FW_FINGER_HEADER="${header}")
  if(arg_NAMESPACE AND NOT arg_NAMESPACE STREQUAL "tendon_finger")
    target_compile_definitions(${name} PRIVATE TENDON_FW_FINGER_NAMESPACE=${arg_NAMESPACE})
  endif()
endfunction()

# fw_finger: a finger of your own, from the header of
#   tendon-sim tune --finger FILE --emit-cpp HEADER
# given at configure time, without an edit here:
#   cmake --preset firmware-m4 -DTENDON_FW_FINGER_HEADER=/path/HEADER
set(TENDON_FW_FINGER_HEADER "${CMAKE_CURRENT_SOURCE_DIR}/fingers/two_joint.hpp" CACHE FILEPATH
    "The header of tendon-sim tune --emit-cpp that fw_finger runs")
set(TENDON_FW_FINGER_NAMESPACE "tendon_finger" CACHE STRING "Its namespace (tune's --emit-namespace)")
tendon_fw_finger_app(fw_finger HEADER ${TENDON_FW_FINGER_HEADER} NAMESPACE ${TENDON_FW_FINGER_NAMESPACE})
# fw_hand: two 3-joint fingers and a 4-joint thumb from one SysTick handler
# (hand_loop.hpp; the thumb's constants in fingers/thumb.hpp, from tune).
tendon_fw_app(fw_hand OPT -O2 SOURCES fw_hand.cpp)
