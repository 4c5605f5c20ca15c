# Runs tendon-sim map on good and malformed map files: a good one prints
# the map, every bad one exits with status 2 and one line on stderr that
# names the file, the line and the problem. Invoked by ctest as
#   cmake -DTENDON_SIM=<path> -DWORK_DIR=<dir> -P map.cmake

file(MAKE_DIRECTORY ${WORK_DIR})

function(fail msg)
  message(FATAL_ERROR "${msg}")
endfunction()

# expect_map_refusal(<name> <file text> <stderr pattern>)
function(expect_map_refusal name text pattern)
  set(path ${WORK_DIR}/${name}.csv)
  if(NOT text STREQUAL "<none>")
    file(WRITE ${path} "${text}")
  else()
    file(REMOVE ${path})
  endif()
  execute_process(COMMAND ${TENDON_SIM} map --map ${path} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    fail("map --map ${name}.csv: exit ${rc}, expected 2 (stderr: ${err})")
  endif()
  if(NOT out STREQUAL "")
    fail("map --map ${name}.csv: printed to stdout: ${out}")
  endif()
  string(REGEX REPLACE "\n$" "" line "${err}")
  if(line MATCHES "\n")
    fail("map --map ${name}.csv: more than one line on stderr:\n${err}")
  endif()
  if(NOT line MATCHES "${name}\\.csv.*${pattern}")
    fail("map --map ${name}.csv: stderr '${line}' does not match '${pattern}'")
  endif()
endfunction()

# A good two-joint map, as text and as JSON.
file(WRITE ${WORK_DIR}/good.csv "# two joints\n0.01, -0.01, 0.005\n0.0, 0.008, -0.008\n")
execute_process(COMMAND ${TENDON_SIM} map --map ${WORK_DIR}/good.csv --json RESULT_VARIABLE rc OUTPUT_VARIABLE js
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("map --map good.csv --json: exit ${rc}: ${err}")
endif()
string(JSON status ERROR_VARIABLE jerr GET "${js}" status)
if(jerr OR NOT status STREQUAL "ok")
  fail("map --map good.csv --json: status '${status}' ${jerr}:\n${js}")
endif()

expect_map_refusal(not_a_number "0.01, -0.01, abc\n0.0, 0.008, -0.008\n" ":1: column 3 is not a number: 'abc'")
expect_map_refusal(not_finite "0.01, -0.01, 0.005\n0.0, inf, -0.008\n" ":2: column 2 is not finite")
expect_map_refusal(ragged "0.01, -0.01, 0.005\n0.0, 0.008\n" ":2: ragged row")
expect_map_refusal(empty "# only a comment\n" "holds no rows")
expect_map_refusal(missing "<none>" "cannot open")
expect_map_refusal(rank_deficient "0.01, -0.01, 0.005\n0.02, -0.02, 0.01\n" ":2: R is not full row rank: row 2")
expect_map_refusal(not_controllable "0.01, 0.01, 0.005\n0.0, 0.008, -0.008\n"
                   ":1-2: not tendon-controllable")
expect_map_refusal(huge "1e200, -1e200, 5e199\n0.0, 8e199, -8e199\n" ":1-2: radii out of range.*overflows")
expect_map_refusal(tiny "1e-200, -1e-200, 5e-201\n0.0, 8e-201, -8e-201\n" ":1-2: radii out of range.*underflows")
message(STATUS "tendon-sim map refuses every malformed file with one line")
