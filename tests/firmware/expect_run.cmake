# Runs an image under the emulator and checks its exit code and output.
#   cmake "-DEMULATOR=qemu-system-arm|-M|...|-kernel" -DELF=img.elf
#         -DEXPECT_EXIT=<code> -DEXPECT_OUTPUT=<substring> -P expect_run.cmake
string(REPLACE "|" ";" emulator "${EMULATOR}")
execute_process(COMMAND ${emulator} ${ELF} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 20)
if(NOT "${rc}" STREQUAL "${EXPECT_EXIT}")
  message(FATAL_ERROR "${ELF}: exit code '${rc}', expected ${EXPECT_EXIT}\nstdout:\n${out}\nstderr:\n${err}")
endif()
string(FIND "${out}" "${EXPECT_OUTPUT}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${ELF}: output lacks '${EXPECT_OUTPUT}'\nstdout:\n${out}\nstderr:\n${err}")
endif()
message(STATUS "${ELF}: exit code ${rc} and output as expected")
