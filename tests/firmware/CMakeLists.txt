# Verification of the firmware images of examples/firmware/ (preset
# firmware-m4, or firmware-m7), run under QEMU:
#   fw.control_*.stack, .symbols  stack bound and symbol table of fw_control, fw_control_os
#                                 (no heap, exceptions, stdio, double helpers, PIL or simulator code)
#   fw_selftest                   semihosting self-test against host-computed values,
#                                 on the canned sensor log (control_loop.hpp, sensor_log.hpp)
#   fw.finger.symbols, fw.finger  fw_finger's symbol table, and its controller under QEMU
#   fw.finger_3/4.symbols         the same image on emitted 3- and 4-joint fingers
#   fw.hand.*                     fw_hand's symbol table and size, its controllers under QEMU
#   fw_canary                     links what fw_control must not, so the checks are seen to fail
#   pil/                          the processor-in-the-loop image fw_pil and its runs
# Added after examples/firmware/, whose tendon_fw_image() and images it uses.
if(NOT CMAKE_CROSSCOMPILING_EMULATOR)
  message(FATAL_ERROR "TENDON_BUILD_FIRMWARE runs its tests under QEMU: install qemu-system-arm "
    "(./scripts/setup.sh does) or set CMAKE_CROSSCOMPILING_EMULATOR")
endif()
set(image_dir ${PROJECT_SOURCE_DIR}/examples/firmware)

# fw_finger on emitted fingers of three and four joints: any finger tune
# emits links as the two-joint one does (no double helper, whatever N): the
# thumb's header (four joints, in its own namespace) and the R2 index
# finger's (three), which the host's tendon-sim (the release tree's, as for
# the processor-in-the-loop runs) emits at build time, through the function
# behind the configure option TENDON_FW_FINGER_HEADER.
find_program(TENDON_SIM_EXECUTABLE tendon-sim PATHS ${PROJECT_SOURCE_DIR}/build/release/src NO_DEFAULT_PATH
  DOC "The host's tendon-sim, for the processor-in-the-loop tests and the emitted 3-joint finger")
tendon_fw_finger_app(fw_finger_4 HEADER ${image_dir}/fingers/thumb.hpp NAMESPACE thumb_finger)
# A finger whose moment arms change with the pose: fw_finger on its header.
tendon_fw_finger_app(fw_finger_pose HEADER ${image_dir}/fingers/pose_dependent.hpp NAMESPACE pose_finger)
set(user_images fw_control fw_control_os fw_finger fw_finger_4 fw_finger_pose fw_hand)
if(TENDON_SIM_EXECUTABLE)
  set(r2_header ${CMAKE_CURRENT_BINARY_DIR}/fingers/r2_index.hpp)
  add_custom_command(OUTPUT ${r2_header}
    COMMAND ${TENDON_SIM_EXECUTABLE} tune --finger r2-index --emit-cpp ${r2_header} --force
    DEPENDS ${TENDON_SIM_EXECUTABLE} COMMENT "tendon-sim tune --finger r2-index --emit-cpp (fw_finger_3)" VERBATIM)
  add_custom_target(tendon_fw_r2_header DEPENDS ${r2_header})
  tendon_fw_finger_app(fw_finger_3 HEADER ${r2_header})
  add_dependencies(fw_finger_3 tendon_fw_r2_header)
  list(APPEND user_images fw_finger_3)
else()
  message(STATUS "tendon: fw_finger_3 and fw.finger_3.symbols skipped: no host tendon-sim in build/release/src")
endif()

# The images a user copies link the real-time core alone: not tendon::pil,
# not tendon::sim (their symbol checks below also look for their code).
foreach(image IN LISTS user_images)
  get_target_property(libs ${image} LINK_LIBRARIES)
  foreach(lib IN LISTS libs)
    if(lib MATCHES "^tendon(::|_)(pil|sim|mujoco|experiments)$")
      message(FATAL_ERROR "${image} links ${lib}: the images of examples/firmware/ link tendon::tendon alone")
    endif()
  endforeach()
endforeach()

# ------------------------------------------------ expected values, from the host
# A host program built with the host compiler and this library computes the
# scenario; the self-test must reproduce it. It is configured now and rebuilt
# and rerun whenever the library or the scenario changes.
find_program(TENDON_HOST_CXX NAMES c++ g++ clang++ DOC "Host C++ compiler for the expected-values generator")
if(NOT TENDON_HOST_CXX)
  message(FATAL_ERROR "no host C++ compiler found; set TENDON_HOST_CXX")
endif()
set(gen_bin ${CMAKE_CURRENT_BINARY_DIR}/host)
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR}/host -B ${gen_bin}
    -G ${CMAKE_GENERATOR} -DCMAKE_MAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
    -DCMAKE_CXX_COMPILER=${TENDON_HOST_CXX} -DCMAKE_BUILD_TYPE=Release
    -DTENDON_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DTENDON_WERROR=${TENDON_WERROR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring the host generator failed:\n${out}")
endif()

file(GLOB_RECURSE tendon_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/tendon/*.hpp)
set(shared_headers scenario.hpp values.hpp control_loop.hpp sensor_log.hpp ${image_dir}/r2_finger.hpp)
set(expected_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(expected ${expected_dir}/tendon_fw_expected.hpp)
add_custom_command(OUTPUT ${expected}
  COMMAND ${CMAKE_COMMAND} --build ${gen_bin}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${expected_dir}
  COMMAND ${gen_bin}/generate_expected ${expected}
  DEPENDS host/generate_expected.cpp host/CMakeLists.txt ${shared_headers} ${tendon_headers}
  COMMENT "Computing the firmware self-test's expected values on the host"
  VERBATIM)
add_custom_target(tendon_fw_expected DEPENDS ${expected})

# ------------------------------------------------ fw_control: stack and symbols
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(TENDON_ARM_SIZE NAMES arm-none-eabi-size REQUIRED)
# The main stack that mps2.ld reserves (its __stack_size default).
set(stack_size 8192)

# -fstack-usage and -fcallgraph-info give each function's frame and the call
# graph, from which stack_report.py bounds the stack of one SysTick tick.
foreach(variant IN ITEMS O2 Os)
  if(variant STREQUAL "O2")
    set(name fw_control)
  else()
    set(name fw_control_os)
  endif()
  target_compile_options(${name} PRIVATE -fstack-usage -fcallgraph-info=su)
  get_target_property(name_bin ${name} BINARY_DIR)

  add_test(NAME fw.control_${variant}.stack
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/stack_report.py --name ${name}
      --root SysTick_Handler --elf $<TARGET_FILE:${name}> --objdump ${CMAKE_OBJDUMP} --size ${TENDON_ARM_SIZE}
      --stack-size ${stack_size} ${name_bin}/CMakeFiles/${name}.dir/main.cpp.ci
      ${name_bin}/CMakeFiles/${name}.dir/fw_control.cpp.ci ${name_bin}/CMakeFiles/${name}.dir/drivers.cpp.ci)
endforeach()

# No heap, no exceptions, no stdio or semihosting, and no double-precision
# soft-float helper: on the M4F float stays in the FPU; on the M7 (double)
# double runs in its FPU, so the helpers must be absent there too. And no
# code of the processor in the loop or of the simulator, in the symbols or
# the map file: the images link the real-time core alone.
function(user_image_symbols test image)
  get_target_property(image_bin ${image} BINARY_DIR)
  add_test(NAME ${test}
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:${image}> -DFORBID_DOUBLE=ON
      -DFORBID_PIL=ON -DMAP=${image_bin}/${image}.map -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
endfunction()
user_image_symbols(fw.control_O2.symbols fw_control)
user_image_symbols(fw.control_Os.symbols fw_control_os)

# ------------------------------------------------ self-test
set(TENDON_FIRMWARE_SELFTEST_OPT -O2 CACHE STRING "Optimisation level of fw_selftest (its instruction counts are at this level)")
tendon_fw_image(fw_selftest SEMIHOSTING OPT ${TENDON_FIRMWARE_SELFTEST_OPT} SOURCES fw_selftest.cpp semihosted.cpp icount.cpp ${expected})
# board.hpp and r2_finger.hpp come from the images' directory.
target_include_directories(fw_selftest PRIVATE ${expected_dir} ${image_dir})
add_dependencies(fw_selftest tendon_fw_expected)
# Runs through CMAKE_CROSSCOMPILING_EMULATOR (qemu-system-arm, see the
# toolchain file); the image's exit code is the test's. FAIL_REGULAR_EXPRESSION
# also catches a failure whose exit code got lost.
add_test(NAME fw.selftest COMMAND fw_selftest)
set_tests_properties(fw.selftest PROPERTIES TIMEOUT 60 FAIL_REGULAR_EXPRESSION "FAIL|MISMATCH")

# ------------------------------------------------ a finger of your own
# fw_finger (examples/firmware/fw_finger.cpp) links what fw_control may, and
# fw_finger_check runs its controller, built from the emitted constants of
# fingers/two_joint.hpp, on the target (semihosting).
user_image_symbols(fw.finger.symbols fw_finger)
if(TARGET fw_finger_3)
  user_image_symbols(fw.finger_3.symbols fw_finger_3)
endif()
user_image_symbols(fw.finger_4.symbols fw_finger_4)
user_image_symbols(fw.finger_pose.symbols fw_finger_pose)
add_test(NAME fw.finger_pose.size COMMAND ${TENDON_ARM_SIZE} $<TARGET_FILE:fw_finger_pose>)
set_tests_properties(fw.finger_pose.size PROPERTIES PASS_REGULAR_EXPRESSION "fw_finger_pose")
# fw_pose_check runs that finger's controller on the target, along a path of poses.
tendon_fw_image(fw_pose_check SEMIHOSTING SOURCES fw_pose_check.cpp semihosted.cpp icount.cpp)
target_include_directories(fw_pose_check PRIVATE ${image_dir})
# The tick's budget: 1497 instructions measured at two joints.
target_compile_definitions(fw_pose_check PRIVATE TENDON_FW_TICK_BUDGET=1600)
add_test(NAME fw.finger_pose COMMAND fw_pose_check)
set_tests_properties(fw.finger_pose PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "1000 ticks on the arms at the measured pose ok"
  FAIL_REGULAR_EXPRESSION "FAIL")
# And a three-joint one (the template of finger --template 3 --pose-dependent,
# emitted at build time by the host's tendon-sim), for the tick's count at
# three joints.
if(TENDON_SIM_EXECUTABLE)
  set(pose3_file ${CMAKE_CURRENT_BINARY_DIR}/fingers/pose_3.json)
  set(pose3_header ${CMAKE_CURRENT_BINARY_DIR}/fingers/pose_3.hpp)
  add_custom_command(OUTPUT ${pose3_header}
    COMMAND ${TENDON_SIM_EXECUTABLE} finger --template 3 --pose-dependent --out ${pose3_file} --force
    COMMAND ${TENDON_SIM_EXECUTABLE} tune --finger ${pose3_file} --emit-cpp ${pose3_header} --emit-namespace pose_finger_3
      --force
    DEPENDS ${TENDON_SIM_EXECUTABLE} COMMENT "tendon-sim finger --template 3 --pose-dependent, tune --emit-cpp"
    VERBATIM)
  add_custom_target(tendon_fw_pose3_header DEPENDS ${pose3_header})
  tendon_fw_image(fw_pose_check_3 SEMIHOSTING SOURCES fw_pose_check.cpp semihosted.cpp icount.cpp)
  target_include_directories(fw_pose_check_3 PRIVATE ${image_dir})
  target_compile_definitions(fw_pose_check_3 PRIVATE TENDON_FW_FINGER_HEADER="${pose3_header}"
    TENDON_FW_FINGER_NAMESPACE=pose_finger_3 TENDON_FW_TICK_BUDGET=2500)  # the issue's goal at three joints
  add_dependencies(fw_pose_check_3 tendon_fw_pose3_header)
  add_test(NAME fw.finger_pose_3 COMMAND fw_pose_check_3)
  set_tests_properties(fw.finger_pose_3 PROPERTIES TIMEOUT 120
    PASS_REGULAR_EXPRESSION "3 joints, 1000 ticks on the arms at the measured pose ok" FAIL_REGULAR_EXPRESSION "FAIL")
endif()
tendon_fw_image(fw_finger_check SEMIHOSTING SOURCES fw_finger_check.cpp semihosted.cpp)
target_include_directories(fw_finger_check PRIVATE ${image_dir})
add_test(NAME fw.finger COMMAND fw_finger_check)
set_tests_properties(fw.finger PROPERTIES TIMEOUT 60 PASS_REGULAR_EXPRESSION "1000 ticks ok" FAIL_REGULAR_EXPRESSION "FAIL")

# ------------------------------------------------ canary
# The canary links malloc and double arithmetic, prints a line and returns 1:
# the symbol check must reject it, and QEMU must hand back its output and
# its exit code (which fw.selftest relies on).
tendon_fw_image(fw_canary SEMIHOSTING SOURCES canary.cpp semihosted.cpp)
add_test(NAME fw.canary.symbol_check_rejects_it
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:fw_canary> -DFORBID_DOUBLE=ON
    "-DEXPECT_FORBIDDEN=malloc|free|_sbrk|__aeabi_d2lz|printf|initialise_monitor_handles"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
set_tests_properties(fw.canary.symbol_check_rejects_it PROPERTIES TIMEOUT 30)
string(REPLACE ";" "|" emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
add_test(NAME fw.canary.exit_code_reaches_ctest
  COMMAND ${CMAKE_COMMAND} "-DEMULATOR=${emulator}" -DELF=$<TARGET_FILE:fw_canary>
    -DEXPECT_EXIT=1 "-DEXPECT_OUTPUT=canary: allocated and computed 4" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_run.cmake)
set_tests_properties(fw.canary.exit_code_reaches_ctest PROPERTIES TIMEOUT 30)

# ------------------------------------------------ processor in the loop
# fw_pil and its runs with the host's tendon-sim (pil/CMakeLists.txt).
add_subdirectory(pil)

# ------------------------------------------------ a whole hand
# fw_hand (examples/firmware/fw_hand.cpp): its symbols as fw_control's and
# its size; fw_hand_check runs its three controllers under QEMU and counts
# the instructions of each finger's tick and of the hand's.
user_image_symbols(fw.hand.symbols fw_hand)
add_test(NAME fw.hand.size COMMAND ${TENDON_ARM_SIZE} $<TARGET_FILE:fw_hand>)
set_tests_properties(fw.hand.size PROPERTIES PASS_REGULAR_EXPRESSION "fw_hand")
tendon_fw_image(fw_hand_check SEMIHOSTING SOURCES fw_hand_check.cpp semihosted.cpp icount.cpp)
target_include_directories(fw_hand_check PRIVATE ${image_dir})
add_test(NAME fw.hand COMMAND fw_hand_check)
set_tests_properties(fw.hand PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION "1000 ticks of 3 fingers ok"
  FAIL_REGULAR_EXPRESSION "FAIL")
