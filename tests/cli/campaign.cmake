# Runs tendon-sim campaign the way a scheduler would: three slices, merged,
# against one run of the whole with the same seed; a missing slice and a
# bad --shard refused with exit status 2; a worst run replayed by its seed.
# Invoked by ctest as
#   cmake -DTENDON_SIM=<path> -DWORK_DIR=<dir> -P campaign.cmake

file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
set(common --runs 12 --seed 5 --duration 1.5 --settle 1 --no-plots --json)

function(run_ok out_var)
  execute_process(COMMAND ${TENDON_SIM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "tendon-sim ${ARGN}: exit ${rc}\n${err}")
  endif()
  set(${out_var} "${out}" PARENT_SCOPE)
endfunction()

function(run_refused label)
  execute_process(COMMAND ${TENDON_SIM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    message(FATAL_ERROR "${label}: exit ${rc}, expected 2\n${err}")
  endif()
  string(STRIP "${err}" err)
  string(REGEX MATCHALL "\n" lines "${err}")
  list(LENGTH lines n)
  if(n GREATER 0)
    message(FATAL_ERROR "${label}: more than one line on stderr:\n${err}")
  endif()
endfunction()

run_ok(whole campaign ${common} --out ${WORK_DIR}/whole)
foreach(k 1 2 3)
  run_ok(part campaign ${common} --shard ${k}/3 --out ${WORK_DIR}/slice-${k})
  if(NOT EXISTS ${WORK_DIR}/slice-${k}/runs-${k}-of-3.csv)
    message(FATAL_ERROR "slice ${k}: no runs-${k}-of-3.csv")
  endif()
endforeach()
run_ok(merged campaign merge ${WORK_DIR}/slice-1 ${WORK_DIR}/slice-2 ${WORK_DIR}/slice-3 --out ${WORK_DIR}/merged
       --no-plots --json)

# The summaries agree in every figure but the wall-clock times.
foreach(key runs nonfinite_commands requests_outside_limits slack_runs lowest_tension_N recovered_fraction)
  string(JSON a GET "${whole}" ${key})
  string(JSON b GET "${merged}" ${key})
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "${key}: ${a} in one run, ${b} merged")
  endif()
endforeach()
foreach(group slack_ms tracking_rms_deg)
  foreach(q p50 p99 max)
    string(JSON a GET "${whole}" ${group} ${q})
    string(JSON b GET "${merged}" ${group} ${q})
    if(NOT a STREQUAL b)
      message(FATAL_ERROR "${group}.${q}: ${a} in one run, ${b} merged")
    endif()
  endforeach()
endforeach()
string(JSON worst_seed GET "${whole}" worst 0 seed)
string(JSON merged_seed GET "${merged}" worst 0 seed)
if(NOT worst_seed STREQUAL merged_seed)
  message(FATAL_ERROR "worst run: ${worst_seed} in one run, ${merged_seed} merged")
endif()

# A slice missing, and a slice of another campaign, are refused.
run_refused("missing slice" campaign merge ${WORK_DIR}/slice-1 ${WORK_DIR}/slice-2 --out ${WORK_DIR}/m2 --no-plots)
run_ok(other campaign --runs 12 --seed 6 --duration 1.5 --settle 1 --no-plots --json --shard 3/3 --out ${WORK_DIR}/other)
run_refused("another campaign" campaign merge ${WORK_DIR}/slice-1 ${WORK_DIR}/slice-2 ${WORK_DIR}/other
            --out ${WORK_DIR}/m3 --no-plots)
run_refused("bad shard" campaign ${common} --shard 4/3 --out ${WORK_DIR}/bad)
# Runs shorter than the default settling, without one of their own.
run_refused("settle past the run" campaign --runs 2 --duration 4 --no-plots --out ${WORK_DIR}/bad)
run_refused("not a shard" campaign ${common} --shard half --out ${WORK_DIR}/bad)

# The worst run replays by its seed (and the duration and settling it ran with).
run_ok(replay campaign --replay ${worst_seed} --duration 1.5 --settle 1 --json --out ${WORK_DIR}/replay)
string(JSON a GET "${whole}" worst 0 lowest_tension)
string(JSON b GET "${replay}" lowest_tension)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "replay of ${worst_seed}: lowest tension ${b}, the campaign's ${a}")
endif()
string(JSON hint GET "${whole}" worst 0 replay)
if(NOT hint MATCHES "--duration 1.5 --settle 1")
  message(FATAL_ERROR "the replay hint '${hint}' leaves out --duration 1.5 --settle 1")
endif()
if(NOT EXISTS ${WORK_DIR}/replay/replay-${worst_seed}.csv)
  message(FATAL_ERROR "no replay trace")
endif()
