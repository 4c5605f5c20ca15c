# Configures, builds and runs the outside consumer against this build tree.
#   MODE        find_package | add_subdirectory | source_install
#               (source_install: configure the source tree the way a user
#               does, plain Release with an install prefix and no preset,
#               build it, install it, then consume it with find_package)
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
if(MODE STREQUAL "source_install")
  # The standard source install, as a user types it, with the parts the
  # release tree builds and runs left out (they take minutes). A plain
  # configure must leave warnings as warnings.
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/tendon -DCMAKE_BUILD_TYPE=Release
      -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix -DTENDON_BUILD_TESTS=OFF -DTENDON_BUILD_TOOLS=OFF
      -DTENDON_BUILD_BENCHMARKS=OFF -DTENDON_BUILD_EXAMPLES=OFF)
  file(STRINGS ${WORK_DIR}/tendon/CMakeCache.txt werror REGEX "^TENDON_WERROR:BOOL=")
  if(NOT werror STREQUAL "TENDON_WERROR:BOOL=OFF")
    message(FATAL_ERROR "a plain configure turned warnings into errors: ${werror}")
  endif()
  run(${CMAKE_COMMAND} --build ${WORK_DIR}/tendon)
  run(${CMAKE_COMMAND} --install ${WORK_DIR}/tendon)
  list(APPEND args -DTENDON_CONSUME=find_package -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
elseif(MODE STREQUAL "find_package")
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
