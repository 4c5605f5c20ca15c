# The processor in the loop (docs/firmware.md, "Processor in the loop"):
# fw_pil, the target that `tendon-sim pil` drives over UART 0 under QEMU,
# built from tendon::pil's Target, the MPS2 UART (uart.hpp) and the
# instruction counter (../icount.hpp); its symbol table as fw_control's;
# then closed-loop runs of the step through it, with the host's tendon-sim
# (the release build, which scripts/test.sh builds first) running the
# plant: the trace against the host's float run, the instruction budget,
# and the watchdog under lost, corrupt and late frames.

# Building a controller for the configuration the host sends takes about
# 6 KiB of stack once (the tick about 1 KiB): 16 KiB reserved.
tendon_fw_image(fw_pil OPT -O2 SOURCES fw_pil.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../icount.cpp)
target_link_libraries(fw_pil PRIVATE tendon::pil)
target_include_directories(fw_pil PRIVATE ${image_dir} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_options(fw_pil PRIVATE -Wl,--defsym=__stack_size=16384)

set(check_symbols ${CMAKE_CURRENT_SOURCE_DIR}/../check_symbols.cmake)
add_test(NAME fw.pil.symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:fw_pil> -DFORBID_DOUBLE=ON -P ${check_symbols})
# The check that keeps the PIL out of the user images must see it where it is.
add_test(NAME fw.pil.symbol_check_finds_the_link
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:fw_pil> -DFORBID_PIL=ON
    -DMAP=${CMAKE_CURRENT_BINARY_DIR}/fw_pil.map "-DEXPECT_FORBIDDEN=tendon::pil::link::detail::kCrc16Table|map"
    -P ${check_symbols})

find_program(TENDON_SIM_EXECUTABLE tendon-sim PATHS ${PROJECT_SOURCE_DIR}/build/release/src NO_DEFAULT_PATH
  DOC "The host's tendon-sim, for the processor-in-the-loop tests")
# tendon-sim pil runs the Cortex-M4F board (mps2-an386) and the budget is
# the M4F's: the runs belong to the firmware-m4 build.
string(JOIN " " emulator_line ${CMAKE_CROSSCOMPILING_EMULATOR})
if(NOT emulator_line MATCHES "mps2-an386" OR NOT TENDON_FIRMWARE_SCALAR STREQUAL "float")
  message(STATUS "the processor-in-the-loop runs need the Cortex-M4F build (firmware-m4): skipped")
elseif(TENDON_SIM_EXECUTABLE)
  set(pil_check ${CMAKE_CURRENT_SOURCE_DIR}/pil_check.cmake)
  set(pil_safe "commands_outside_limits=0;nonfinite_commands=0")
  # pil_test(<name> <tendon-sim pil arguments> <expectations> [<instruction budget>]):
  # lists with ';'; the budget of a tick's controller, 1200 unless given.
  function(pil_test name args expect)
    set(budget 1200)
    if(ARGC GREATER 3)
      set(budget ${ARGV3})
    endif()
    add_test(NAME fw.pil.${name}
      COMMAND ${CMAKE_COMMAND} -DSIM=${TENDON_SIM_EXECUTABLE} -DIMAGE=$<TARGET_FILE:fw_pil> "-DARGS=${args}"
        "-DEXPECT=${expect};${pil_safe};instructions_max<=${budget}" -P ${pil_check})
    set_tests_properties(fw.pil.${name} PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
  endfunction()
  # A 2 s step out and back: the trace within 0.05 deg and 0.1 N of the host's.
  pil_test(step "--duration;2"
    "ticks=2000;max_angle_diff_deg<=0.05;max_tension_diff_N<=0.1;target.lost=0;holds=0;recovered=true")
  # A finger whose moment arms change with the pose: the target gets the
  # polynomials and follows the measured pose, the trace as close to the
  # host's; the map rebuilt each tick (in closed form: 1404 instructions
  # measured) raises the budget.
  pil_test(step_pose "--finger;${PROJECT_SOURCE_DIR}/fingers/examples/pose-dependent.json;--duration;2"
    "ticks=2000;max_angle_diff_deg<=0.05;max_tension_diff_N<=0.1;target.lost=0;holds=0;recovered=true" 1500)
  # Two lost frames: the target coasts, never holds.
  pil_test(drop_2 "--duration;2;--drop-frames;2" "frames_lost_injected=2;target.lost=2;target.missing=2;holds=0;recovered=true")
  # Five: the third lost tick holds, good frames resume the law.
  pil_test(drop_5 "--duration;2;--drop-frames;5" "frames_lost_injected=5;target.lost=5;holds=1;recovered=true")
  pil_test(corrupt_5 "--duration;2;--corrupt-frames;5"
    "frames_lost_injected=5;target.corrupt_frames=5;target.lost=5;holds=1;recovered=true")
  # A 20 ms stall: 20 ticks lost, their 20 frames arrive late and are dropped.
  pil_test(stall_20ms "--duration;2;--stall-ms;20"
    "frames_lost_injected=20;target.lost=20;target.late_frames=20;holds=1;recovered=true")
  # An image that is not fw_pil never answers: exit 1, one line, after --timeout.
  add_test(NAME fw.pil.wrong_image
    COMMAND ${CMAKE_COMMAND} -DSIM=${TENDON_SIM_EXECUTABLE} -DIMAGE=$<TARGET_FILE:fw_control> "-DARGS=--timeout;2"
      -DEXPECT_EXIT=1 "-DEXPECT_ERROR=no answer from the image.*is it fw_pil" -P ${pil_check})
  # A file that is no ELF: exit 2 before QEMU starts.
  add_test(NAME fw.pil.not_an_image
    COMMAND ${CMAKE_COMMAND} -DSIM=${TENDON_SIM_EXECUTABLE} -DIMAGE=${pil_check}
      -DEXPECT_EXIT=2 "-DEXPECT_ERROR=not an ELF file" -P ${pil_check})
  set_tests_properties(fw.pil.wrong_image fw.pil.not_an_image PROPERTIES TIMEOUT 60)
else()
  message(STATUS "tendon-sim not found (build the release preset first): the processor-in-the-loop runs are skipped")
  add_test(NAME fw.pil.step COMMAND ${CMAKE_COMMAND} -E echo "skipped: no tendon-sim (build the release preset first)")
  set_tests_properties(fw.pil.step PROPERTIES SKIP_REGULAR_EXPRESSION "skipped")
endif()
