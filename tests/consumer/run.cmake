# Configures, builds and runs the outside consumer against this build tree.
#   MODE        find_package | add_subdirectory
#   SOURCE_DIR  the tendon source tree
#   BINARY_DIR  the tendon build tree (installed from, for find_package)
#   WORK_DIR    scratch folder of this test
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}")
  endif()
endfunction()

set(args -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build -DTENDON_CONSUME=${MODE})
if(MODE STREQUAL "find_package")
  run(${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix)
  list(APPEND args -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
else()
  list(APPEND args -DTENDON_SOURCE_DIR=${SOURCE_DIR})
endif()
run(${CMAKE_COMMAND} ${args})
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
run(${WORK_DIR}/build/consumer_sim)
run(${WORK_DIR}/build/consumer_pil)
message(STATUS "consumer (${MODE}) built and ran, with tendon::tendon alone, with tendon::sim and with tendon::pil")
