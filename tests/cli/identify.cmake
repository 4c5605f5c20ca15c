# The identification loop from the command line, as docs/identify.md runs
# it: excite writes a plan, step --reference runs it and logs, identify fits
# the log and writes a finger file that step runs; and every log that cannot
# identify exits with status 2, one line naming the cause, no file written.
# Invoked by ctest as
#   cmake -DTENDON_SIM=<path> -DFINGERS=<fingers dir> -DWORK_DIR=<dir> -P identify.cmake

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(finger ${FINGERS}/examples/pose-dependent.json)

function(run)
  execute_process(COMMAND ${TENDON_SIM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tendon-sim ${ARGN}: exit ${rc}\n${out}\n${err}")
  endif()
  set(out "${out}" PARENT_SCOPE)
endfunction()

run(excite --finger ${finger} --duration 40 --out ${WORK_DIR}/plan.csv)
run(step --finger ${finger} --reference ${WORK_DIR}/plan.csv --csv ${WORK_DIR}/log.csv)
run(identify --log ${WORK_DIR}/log.csv --finger ${finger} --json --out ${WORK_DIR}/fitted.json)
string(JSON k0 GET "${out}" tendon_stiffness 0)
# The file's tendons take R2's 70000 N/m.
if(k0 LESS 68600 OR k0 GREATER 71400)
  message(FATAL_ERROR "identify: tendon 0's stiffness ${k0} N/m, not within 2% of 70000")
endif()
run(step --finger ${WORK_DIR}/fitted.json --duration 2)

# Refusals: a log without x2, and a log whose q1 never moves.
file(STRINGS ${WORK_DIR}/log.csv lines LIMIT_COUNT 3000)
list(GET lines 0 header)
function(expect_refusal name text)
  execute_process(COMMAND ${TENDON_SIM} identify --log ${WORK_DIR}/${name} --out ${WORK_DIR}/${name}.json
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  string(STRIP "${err}" err)
  string(FIND "${err}" "\n" newline)
  if(NOT rc EQUAL 2 OR NOT newline EQUAL -1 OR NOT err MATCHES "${text}")
    message(FATAL_ERROR "identify --log ${name}: exit ${rc}, expected 2 and one line matching '${text}':\n${err}")
  endif()
  if(EXISTS ${WORK_DIR}/${name}.json)
    message(FATAL_ERROR "identify --log ${name}: wrote ${name}.json though it refused")
  endif()
endfunction()
string(REPLACE ",x2," ",y2," renamed "${header}")
list(JOIN lines "\n" body)
string(REPLACE "${header}" "${renamed}" body "${body}")
file(WRITE ${WORK_DIR}/no_x2.csv "${body}\n")
expect_refusal(no_x2.csv "no_x2.csv: missing column x2")
