# Runs tendon-sim on good and malformed finger files: the template of every
# N is accepted by finger, tune and map; every bad file exits with status 2
# and one line on stderr naming the file, the key path and the problem.
# Invoked by ctest as
#   cmake -DTENDON_SIM=<path> -DWORK_DIR=<dir> -P finger.cmake

file(MAKE_DIRECTORY ${WORK_DIR})

function(fail msg)
  message(FATAL_ERROR "${msg}")
endfunction()

# Templates for 1..6 joints run as they are.
foreach(n RANGE 1 6)
  set(path ${WORK_DIR}/template${n}.json)
  file(REMOVE ${path})
  execute_process(COMMAND ${TENDON_SIM} finger --template ${n} --out ${path} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("finger --template ${n}: exit ${rc}: ${err}")
  endif()
  execute_process(COMMAND ${TENDON_SIM} tune --finger ${path} --json RESULT_VARIABLE rc OUTPUT_VARIABLE js
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("tune --finger template${n}.json: exit ${rc}: ${err}")
  endif()
  string(JSON nwarn LENGTH "${js}" warnings)
  if(NOT nwarn EQUAL 0)
    fail("tune --finger template${n}.json: the template's own design warns:\n${js}")
  endif()
  string(JSON joints GET "${js}" finger joints)
  if(NOT joints EQUAL n)
    fail("tune --finger template${n}.json: ${joints} joints, expected ${n}")
  endif()
  execute_process(COMMAND ${TENDON_SIM} map --finger ${path} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "${n} joints, ")
    fail("map --finger template${n}.json: exit ${rc}: ${out}${err}")
  endif()
endforeach()
# The template is not overwritten without --force.
execute_process(COMMAND ${TENDON_SIM} finger --template 2 --out ${WORK_DIR}/template2.json RESULT_VARIABLE rc
                ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "exists; not overwritten")
  fail("finger --template over an existing file: exit ${rc}: ${err}")
endif()

# tune --emit-cpp writes constants that build the map, the TDA and both
# controllers as they are (compiled and run here with the host compiler).
if(CXX)
  set(hdr ${WORK_DIR}/two_joint_finger.hpp)
  file(REMOVE ${hdr})
  execute_process(COMMAND ${TENDON_SIM} tune --finger ${FINGERS}/examples/two-joint.json --emit-cpp ${hdr}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${hdr})
    fail("tune --emit-cpp: exit ${rc}: ${err}")
  endif()
  # The firmware examples' copies (examples/firmware/fingers/) are what tune
  # writes today, from the same file named the same way: two_joint.hpp
  # (fw_finger), fw_hand's thumb in its own namespace, and fw_finger_pose's
  # finger, whose moment arms change with the pose.
  function(expect_committed_header finger header namespace)
    set(fresh_hdr ${WORK_DIR}/fresh_${header})
    file(REMOVE ${fresh_hdr})
    set(ns_args "")
    set(ns_hint "")
    if(namespace)
      set(ns_args --emit-namespace ${namespace})
      set(ns_hint " --emit-namespace ${namespace}")
    endif()
    execute_process(COMMAND ${TENDON_SIM} tune --finger fingers/examples/${finger} --emit-cpp ${fresh_hdr} ${ns_args}
                    WORKING_DIRECTORY ${FINGERS}/.. RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
    file(READ ${fresh_hdr} fresh)
    file(READ ${FINGERS}/../examples/firmware/fingers/${header} committed)
    if(NOT rc EQUAL 0 OR NOT fresh STREQUAL committed)
      fail("examples/firmware/fingers/${header} is not what tune writes now (exit ${rc}): regenerate it with "
           "tendon-sim tune --finger fingers/examples/${finger} --emit-cpp examples/firmware/fingers/${header}${ns_hint}")
    endif()
  endfunction()
  expect_committed_header(two-joint.json two_joint.hpp "")
  expect_committed_header(thumb.json thumb.hpp thumb_finger)
  expect_committed_header(pose-dependent.json pose_dependent.hpp pose_finger)
  execute_process(COMMAND ${TENDON_SIM} tune --finger ${FINGERS}/examples/thumb.json --emit-cpp ${WORK_DIR}/x.hpp
                          --emit-namespace 9lives
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT err MATCHES "not a C\+\+ identifier")
    fail("tune --emit-namespace 9lives: expected exit 2 naming the identifier, got ${rc}: ${err}")
  endif()
  set(EMITTED ${hdr})
  set(JOINTS 2)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/emit_check.cpp.in ${WORK_DIR}/emit_check.cpp @ONLY)
  execute_process(COMMAND ${CXX} -std=c++17 -I${TENDON_INCLUDE} -isystem ${EIGEN_INCLUDE} -Wall -Wextra -Werror
                          ${WORK_DIR}/emit_check.cpp -o ${WORK_DIR}/emit_check
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("the header of tune --emit-cpp does not compile: ${err}")
  endif()
  execute_process(COMMAND ${WORK_DIR}/emit_check RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    fail("the constants of tune --emit-cpp were refused (step ${rc} of emit_check.cpp)")
  endif()
endif()

# A finger that leaves everything optional out is told what it took.
file(WRITE ${WORK_DIR}/minimal.json
  "{\"R\": [[0.008, -0.008, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]}")
execute_process(COMMAND ${TENDON_SIM} finger ${WORK_DIR}/minimal.json RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "took the R2 index finger's values for: joints, step_deg, actuators, tendons")
  fail("finger minimal.json: exit ${rc}: stderr '${err}'")
endif()

# expect_refusal(<name> <file text> <stderr pattern>)
function(expect_refusal name text pattern)
  set(path ${WORK_DIR}/${name}.json)
  file(WRITE ${path} "${text}")
  execute_process(COMMAND ${TENDON_SIM} finger ${path} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    fail("finger ${name}.json: exit ${rc}, expected 2 (stderr: ${err})")
  endif()
  if(NOT out STREQUAL "")
    fail("finger ${name}.json: printed to stdout: ${out}")
  endif()
  string(REGEX REPLACE "\n$" "" line "${err}")
  if(line MATCHES "\n")
    fail("finger ${name}.json: more than one line on stderr:\n${err}")
  endif()
  if(NOT line MATCHES "${name}\\.json: ${pattern}")
    fail("finger ${name}.json: stderr '${line}' does not match '${pattern}'")
  endif()
endfunction()

set(good_r "\"R\": [[0.008, -0.008, 0.0], [0.0, 0.006, -0.006]]")
set(good "${good_r}, \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]")
expect_refusal(not_json "{\"R\": [[0.008, -0.008, 0.0],, }" "not valid JSON: parse error at line 1, column")
expect_refusal(not_object "[1, 2]" "the file must hold one JSON object, got a list")
expect_refusal(no_r "{\"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]}" "R: missing")
expect_refusal(ragged "{\"R\": [[0.008, -0.008, 0.0], [0.0, 0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [1, 1]}"
               "R\\[1\\]: expected 3 radii .*got 2 values")
expect_refusal(radius_text "{\"R\": [[0.008, \"x\", 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [1, 1]}"
               "R\\[0\\]\\[1\\]: expected a number, got a string")
expect_refusal(rank_deficient "{\"R\": [[0.008, -0.008, 0.0], [0.016, -0.016, 0.0]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [1, 1]}"
               "R is not full row rank")
expect_refusal(not_controllable "{\"R\": [[0.008, 0.008, 0.004], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [1, 1]}"
               "not tendon-controllable")
expect_refusal(no_stiffness "{${good_r}, \"f_min\": 5, \"f_max\": 100}" "stiffness: missing")
expect_refusal(short_stiffness "{${good_r}, \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2]}"
               "stiffness: expected 2 values \\(one per joint\\), got 1")
expect_refusal(zero_stiffness "{${good_r}, \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0]}"
               "stiffness\\[1\\]: must be positive, got 0")
expect_refusal(limits_reversed "{${good_r}, \"f_min\": 50, \"f_max\": 10, \"stiffness\": [0.2, 0.12]}"
               "f_max: must be above f_min")
expect_refusal(negative_fmin "{${good_r}, \"f_min\": -1, \"f_max\": 10, \"stiffness\": [0.2, 0.12]}"
               "f_min: must be at least 0 N")
expect_refusal(breaks_15 "{\"R\": [[0.008, -0.004, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 10, \"f_max\": 15, \"stiffness\": [0.2, 0.12]}"
               "f_max: condition \\(15\\) needs f_max / f_min >= max w_i / w_j = 2 ")
expect_refusal(unknown_key "{${good}, \"stifness\": [1, 1]}" "stifness: unknown key \\(known: name, joints, R,")
expect_refusal(bad_voltage "{${good}, \"actuators\": [{}, {}, {\"rated_voltage\": -24}]}"
               "actuators\\[2\\]\\.rated_voltage: must be positive, got -24")
expect_refusal(actuator_count "{${good}, \"actuators\": [{}, {}]}"
               "actuators: expected one object for all tendons or a list of 3, got 2 entries")
expect_refusal(ramp_joint "{${good}, \"torque_ramp\": {\"joint\": \"knuckle\"}}"
               "torque_ramp\\.joint: 'knuckle' is not one of the finger's joints")
expect_refusal(ramp_limits "{${good}, \"torque_ramp\": {\"f_min\": 150}}"
               "torque_ramp\\.f_max: must be above f_min \\(150 N\\), got 100")
expect_refusal(faults_tendon "{${good}, \"faults\": {\"tendon\": 7}}"
               "faults\\.tendon: expected a tendon index 0\\.\\.2, got 7")
expect_refusal(faults_joint "{${good}, \"faults\": {\"joint\": \"wrist\"}}"
               "faults\\.joint: 'wrist' is not one of the finger's joints")
expect_refusal(actuator_key "{${good}, \"actuators\": {\"voltage\": 24}}"
               "actuators\\.voltage: unknown key \\(known in actuators: resistance,")
expect_refusal(joint_limit "{${good}, \"finger\": {\"q_min_deg\": [5, -10]}}"
               "finger\\.q_min_deg\\[0\\]: must be <= 0")
expect_refusal(sensors_bool "{${good}, \"sensors\": {\"ideal\": 1}}" "sensors\\.ideal: expected true or false")
expect_refusal(gains_both "{${good}, \"gains\": {\"pole\": 4, \"joint\": {}}}"
               "gains: give either design targets .* or explicit gains")
expect_refusal(gains_half "{${good}, \"gains\": {\"joint\": {\"kp\": [1, 1], \"kp_internal\": 1, \"kd\": 1}}}"
               "gains: explicit gains need both blocks")
expect_refusal(gains_pole "{${good}, \"gains\": {\"pole\": 0}}" "gains\\.pole: must be positive, got 0")
expect_refusal(too_many_joints
  "{\"R\": [[1,0,0,0,0,0,0,0],[0,1,0,0,0,0,0,0],[0,0,1,0,0,0,0,0],[0,0,0,1,0,0,0,0],[0,0,0,0,1,0,0,0],[0,0,0,0,0,1,0,0],[0,0,0,0,0,0,1,0]], \"f_min\": 1, \"f_max\": 2, \"stiffness\": 1}"
  "R: 7 rows \\(joints\\); tendon-sim handles 1 to 6")

# Radii in millimetres make a valid map but no finger: refused, with the hint;
# the same command that ran ten minutes on them before now stops at once.
expect_refusal(millimetres "{\"R\": [[8, -8, 0.0], [0.0, 6, -6]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]}"
               "R\\[0\\]\\[0\\]: 8 m is not a finger's moment arm \\(the bound is 0\\.1 m\\); radii are in metres: are these millimetres\\?")
expect_refusal(spool_and_screw "{${good}, \"actuators\": {\"spool_radius\": 0.006, \"screw_lead\": 0.001}}"
               "actuators\\.spool_radius: give screw_lead \\(a ball screw\\) or spool_radius \\(a spool\\), not both")
message(STATUS "tendon-sim refuses every malformed finger file with one line")

# expect_warning(<name> <file text> <stderr pattern>): accepted (exit 0), and
# stderr holds a warning that names the key.
function(expect_warning name text pattern)
  set(path ${WORK_DIR}/${name}.json)
  file(WRITE ${path} "${text}")
  execute_process(COMMAND ${TENDON_SIM} finger ${path} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT err MATCHES "warning: [^\n]*${name}\\.json: ${pattern}")
    fail("finger ${name}.json: exit ${rc}, no warning matching '${pattern}' in stderr '${err}'")
  endif()
endfunction()
expect_warning(radians_range "{${good}, \"finger\": {\"q_min_deg\": [-0.5, -0.2], \"q_max_deg\": [1.2, 90]}}"
               "finger\\.q_min_deg\\[0\\] \\.\\. finger\\.q_max_deg\\[0\\] span 1\\.7 deg; keys ending in _deg are in degrees: are these radians\\?")
expect_warning(radians_step "{${good}, \"step_deg\": [0.5, 0.8]}"
               "step_deg\\[0\\] = 0\\.5 deg; keys ending in _deg are in degrees: are these radians\\?")
expect_warning(step_outside "{${good}, \"step_deg\": [30, 120], \"finger\": {\"q_min_deg\": [-10, -10], \"q_max_deg\": [90, 90]}}"
               "step_deg\\[1\\] = 120 deg is outside joint 1's range \\[-10, 90\\] deg")
expect_warning(full_scale "{${good}, \"sensors\": {\"tension_full_scale\": 50}}"
               "sensors\\.tension_full_scale = 50 N is below f_max = 100 N")
# A spool of radius r is a screw of lead 2 pi r: the same actuator.
file(WRITE ${WORK_DIR}/spool.json "{${good}, \"actuators\": {\"gear_ratio\": 20, \"spool_radius\": 0.006}}")
file(WRITE ${WORK_DIR}/screw.json "{${good}, \"actuators\": {\"gear_ratio\": 20, \"screw_lead\": 0.037699111843077518}}")
execute_process(COMMAND ${TENDON_SIM} tune --finger ${WORK_DIR}/spool.json --json RESULT_VARIABLE rc1 OUTPUT_VARIABLE spool_js
                ERROR_QUIET)
execute_process(COMMAND ${TENDON_SIM} tune --finger ${WORK_DIR}/screw.json --json RESULT_VARIABLE rc2 OUTPUT_VARIABLE screw_js
                ERROR_QUIET)
if(NOT rc1 EQUAL 0 OR NOT rc2 EQUAL 0)
  fail("tune on spool.json / screw.json: exit ${rc1} / ${rc2}")
endif()
string(JSON g_spool GET "${spool_js}" actuator dc_gain)
string(JSON g_screw GET "${screw_js}" actuator dc_gain)
if(NOT g_spool STREQUAL g_screw)
  fail("spool_radius 6 mm gives G(0) = ${g_spool}, the screw of lead 2 pi 6 mm ${g_screw}")
endif()
message(STATUS "tendon-sim warns of _deg keys in radians, a step outside the range, load cells below f_max; spools")

# torque-ramp on a file's finger: the JSON names the finger and the joint
# ramped; a joint the finger lacks is refused in one line.
execute_process(COMMAND ${TENDON_SIM} torque-ramp --finger ${FINGERS}/examples/two-joint.json --duration 1
                        --settle 0.2 --json --no-plots --out ${WORK_DIR}/ramp
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("torque-ramp --finger two-joint.json: exit ${rc}: ${err}")
endif()
string(JSON ramp_finger GET "${js}" finger name)
string(JSON ramp_joint GET "${js}" joint)
if(NOT ramp_finger STREQUAL "two-joint" OR NOT ramp_joint STREQUAL "proximal")
  fail("torque-ramp --finger two-joint.json: finger '${ramp_finger}', joint '${ramp_joint}'")
endif()
execute_process(COMMAND ${TENDON_SIM} torque-ramp --finger ${FINGERS}/examples/two-joint.json --joint knuckle
                        --no-plots --out ${WORK_DIR}/ramp
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--joint: 'knuckle' is not a joint of 'two-joint' \\(proximal, distal, or 0\\.\\.1\\)")
  fail("torque-ramp --joint knuckle: exit ${rc}: ${err}")
endif()

# faults on a file's finger: the JSON names the finger and its step.
execute_process(COMMAND ${TENDON_SIM} faults --finger ${FINGERS}/examples/two-joint.json --scenario baseline --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("faults --finger two-joint.json: exit ${rc}: ${err}")
endif()
string(JSON faults_finger GET "${js}" settings finger name)
string(JSON faults_target GET "${js}" settings target_deg 1)
string(JSON faults_slack GET "${js}" scenarios 0 slack_ms)
if(NOT faults_finger STREQUAL "two-joint" OR NOT faults_target MATCHES "^(59\\.99999|60)" OR NOT faults_slack EQUAL 0)
  fail("faults --finger two-joint.json: finger '${faults_finger}', target ${faults_target}, slack ${faults_slack}")
endif()

# compare names its one-joint figure after the finger's joint, not R2's.
execute_process(COMMAND ${TENDON_SIM} compare --finger ${FINGERS}/examples/two-joint.json --duration 1
                        --out ${WORK_DIR}/compare
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR err MATCHES "step_proximal")
  fail("compare --finger two-joint.json: exit ${rc}: ${err}")
endif()
if(err MATCHES "step_compare.png" AND (NOT err MATCHES "step_distal.png" OR NOT EXISTS ${WORK_DIR}/compare/step_distal.png))
  fail("compare --finger two-joint.json: no step_distal.png: ${err}")
endif()

# step --out DIR writes the CSV and the report.
execute_process(COMMAND ${TENDON_SIM} step --finger ${FINGERS}/examples/two-joint.json --duration 0.5
                        --out ${WORK_DIR}/step
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/step/step.csv OR NOT EXISTS ${WORK_DIR}/step/step.json)
  fail("step --out: exit ${rc}: ${err}")
endif()
file(READ ${WORK_DIR}/step/step.json js)
string(JSON step_finger GET "${js}" finger name)
if(NOT step_finger STREQUAL "two-joint")
  fail("step --out: step.json names '${step_finger}'")
endif()

# hand: two fingers in one loop; a CSV per finger with step's columns, and
# the report of each as step gives it.
execute_process(COMMAND ${TENDON_SIM} hand --finger r2-index --finger ${FINGERS}/examples/thumb.json
                        --duration 0.4 --out ${WORK_DIR}/hand --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("hand: exit ${rc}: ${err}")
endif()
string(JSON hand_n LENGTH "${js}" fingers)
string(JSON hand_1 GET "${js}" fingers 1 finger name)
string(JSON hand_faults GET "${js}" fingers 0 fault_ticks)
string(JSON hand_ticks GET "${js}" ticks)
if(NOT hand_n EQUAL 2 OR NOT hand_1 STREQUAL "thumb" OR NOT hand_faults EQUAL 0 OR NOT hand_ticks EQUAL 400)
  fail("hand: ${hand_n} fingers, the second '${hand_1}', ${hand_faults} fault ticks, ${hand_ticks} ticks")
endif()
file(STRINGS ${WORK_DIR}/hand/hand_1_thumb.csv header LIMIT_COUNT 1)
if(NOT header MATCHES "^t,q0,q1,q2,q3,qref0,.*,u4,alpha,x0,x1,x2,x3,x4$" OR NOT EXISTS ${WORK_DIR}/hand/hand_0_r2_index.csv)
  fail("hand: the CSVs are not step's (${header})")
endif()
execute_process(COMMAND ${TENDON_SIM} hand --duration 0.4 RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  fail("hand without --finger: exit ${rc}: ${err}")
endif()
message(STATUS "tendon-sim compare, step --out and hand on a file's fingers")

# A finger whose plant needs far smaller sub-steps than the integrator's own
# says so before the run starts.
file(WRITE ${WORK_DIR}/stiff.json "{\"R\": [[0.08, -0.08, 0.04], [0, 0.06, -0.06]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.5, 0.3], \"tendons\": {\"stiffness\": 7e6}, \"finger\": {\"inertia\": [1e-6, 1e-6]}}")
execute_process(COMMAND ${TENDON_SIM} step --finger ${WORK_DIR}/stiff.json --duration 0.01
                RESULT_VARIABLE rc OUTPUT_VARIABLE step_out ERROR_VARIABLE err)
# (Exit 1: the run's tensions leave the limits, which this finger's are
# free to do; what matters here is the warning.)
if(rc GREATER 1 OR NOT err MATCHES "warning: [^\n]*stiff.json: the plant's fastest mode needs sub-steps of 0\\.6[0-9]* us \\(the integrator's own: 25 us\\)")
  fail("step on a stiff finger: exit ${rc}, no warning before the run: ${err}")
endif()
# In 10 ms nothing settles: said as "never", with no unit after it.
if(NOT step_out MATCHES "settling never \\(analytic [0-9.]+ s\\)" OR step_out MATCHES "never s")
  fail("step on a stiff finger: the settling times read '${step_out}'")
endif()

# A block given in part names each key it took from R2.
file(WRITE ${WORK_DIR}/partial.json "{${good}, \"actuators\": {\"rated_voltage\": 12}}")
execute_process(COMMAND ${TENDON_SIM} finger ${WORK_DIR}/partial.json RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "took the R2 index finger's values for: [^\n]*actuators\\.current_limit"
   OR err MATCHES "actuators\\.rated_voltage")
  fail("finger partial.json: exit ${rc}: ${err}")
endif()

# tune's warnings give the values they compared.
execute_process(COMMAND ${TENDON_SIM} tune --finger ${FINGERS}/examples/two-joint.json --pole 20
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_QUIET)
if(NOT rc EQUAL 0 OR NOT out MATCHES "warning: force loop near the actuator's mechanical pole: fastest force loop 480\\.6 rad/s > 341\\.3 rad/s / 2 = 170\\.7 rad/s"
   OR NOT out MATCHES "torque loop \\(33\\), its modes, slowest first \\(not per joint\\)")
  fail("tune --pole 20: exit ${rc}: ${out}")
endif()

# faults --out DIR (and the 1.x --csv-dir) write one CSV per scenario.
foreach(opt --out --csv-dir)
  file(REMOVE_RECURSE ${WORK_DIR}/faults${opt})
  execute_process(COMMAND ${TENDON_SIM} faults --scenario baseline --duration 4 --fault-start 1 --fault-end 2
                          ${opt} ${WORK_DIR}/faults${opt}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/faults${opt}/faults_baseline.csv)
    fail("faults ${opt} DIR: exit ${rc}: ${err}")
  endif()
endforeach()
message(STATUS "tendon-sim names partial blocks' keys, tune's warnings carry their values, faults --out")

# Moment arms that change with the pose: a polynomial entry is read, a map
# refused within the joint range names the pose, (15) is checked at the
# worst pose, map --pose-deg prints the map there, the commands that run
# constant arms refuse such a finger in one line.
set(pose_good "\"R\": [[[0.008, -0.002], -0.008, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]")
expect_refusal(pose_uncontrollable
  "{\"R\": [[[0.008, -0.02], -0.008, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12], \"finger\": {\"q_min_deg\": -5, \"q_max_deg\": 90}}"
  "R: the moment arms at q = \\(2[0-9.]+, -5\\) deg are refused \\(not_tendon_controllable\\) within the joint range")
expect_refusal(pose_condition_15
  "{\"R\": [[[0.008, -0.006], -0.008, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 20, \"stiffness\": [0.2, 0.12], \"finger\": {\"q_min_deg\": -5, \"q_max_deg\": 70}}"
  "f_max: condition \\(15\\) over the joint range needs f_max / f_min >= ")
expect_refusal(pose_too_many "{\"R\": [[[0.008, 0, 0, 0, 1e-4], -0.008, 0.0], [0.0, 0.006, -0.006]], \"f_min\": 5, \"f_max\": 100, \"stiffness\": [0.2, 0.12]}"
  "R\\[0\\]\\[0\\]: expected a number \\[m\\] or 1 to 4 polynomial coefficients")
set(pose_file ${FINGERS}/examples/pose-dependent.json)
execute_process(COMMAND ${TENDON_SIM} map --finger ${pose_file} --pose-deg 60,30 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("map --pose-deg 60,30: exit ${rc}: ${err}")
endif()
# R_00 = 0.007 + 0.0015 q_0, q_0 = 60 deg; R_12 = -0.006 + 0.0012 q_1 - 0.0004 q_1^2, q_1 = 30 deg.
string(JSON r00 GET "${js}" R 0 0)
string(JSON r12 GET "${js}" R 1 2)
if(NOT r00 MATCHES "^0\\.008570796" OR NOT r12 MATCHES "^-0\\.005481")
  fail("map --pose-deg 60,30: R[0][0] = ${r00} (expected 0.0085708), R[1][2] = ${r12} (expected -0.0054812)")
endif()
execute_process(COMMAND ${TENDON_SIM} map --finger ${pose_file} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err MATCHES "change with the pose; this is the map at q = 0")
  fail("map of a pose-dependent finger without --pose-deg: exit ${rc}: ${err}")
endif()
execute_process(COMMAND ${TENDON_SIM} map --finger ${pose_file} --pose-deg 60 RESULT_VARIABLE rc OUTPUT_QUIET
                ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--pose-deg takes 2 angles")
  fail("map --pose-deg with one angle for two joints: exit ${rc}: ${err}")
endif()
# A realtime run takes constant arms only: one line, exit 2.
execute_process(COMMAND ${TENDON_SIM} step --finger ${pose_file} --realtime --duration 0.1 --out ${WORK_DIR}/pose_rt
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
# After the line naming what the file took from R2, one line: the refusal.
string(REGEX REPLACE "\n$" "" err "${err}")
string(REGEX REPLACE "^.*\n" "" line "${err}")
if(NOT rc EQUAL 2 OR NOT line MATCHES "^tendon-sim: .*pose-dependent.json: step --realtime runs constant moment arms, and this finger's change with the pose")
  fail("step --realtime on a pose-dependent finger: exit ${rc}, expected 2 and the refusal last: ${err}")
endif()
# The torque ramp follows the pose: its JSON names the pose it predicts at.
execute_process(COMMAND ${TENDON_SIM} torque-ramp --finger ${pose_file} --out ${WORK_DIR}/pose_ramp --no-plots --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("torque-ramp on a pose-dependent finger: exit ${rc}: ${err}")
endif()
string(JSON pose_len LENGTH "${js}" prediction_pose_deg)
if(NOT pose_len EQUAL 2)
  fail("torque-ramp on a pose-dependent finger: prediction_pose_deg has ${pose_len} angles: ${js}")
endif()
execute_process(COMMAND ${TENDON_SIM} step --finger ${pose_file} --duration 2 --out ${WORK_DIR}/pose_step
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS ${WORK_DIR}/pose_step/step.csv)
  fail("step on a pose-dependent finger: exit ${rc}: ${err}")
endif()
message(STATUS "tendon-sim reads, checks and runs moment arms that change with the pose")

# The workspace of the pose-dependent finger, and templates whose arms change with the pose.
execute_process(COMMAND ${TENDON_SIM} workspace --finger ${pose_file} --json --no-plots --out ${WORK_DIR}/ws
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("workspace --finger pose-dependent.json: exit ${rc}: ${err}")
endif()
string(JSON poses GET "${js}" poses)
string(JSON ok GET "${js}" condition_15)
if(NOT poses EQUAL 484 OR NOT ok EQUAL 484 OR NOT EXISTS ${WORK_DIR}/ws/workspace.csv)
  fail("workspace: ${poses} poses (expected 22 x 22 = 484 on 5 deg), (15) at ${ok}:\n${js}")
endif()
foreach(n RANGE 1 6)
  set(path ${WORK_DIR}/pose_template${n}.json)
  file(REMOVE ${path})
  execute_process(COMMAND ${TENDON_SIM} finger --template ${n} --pose-dependent --out ${path} RESULT_VARIABLE rc
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("finger --template ${n} --pose-dependent: exit ${rc}: ${err}")
  endif()
  execute_process(COMMAND ${TENDON_SIM} map --finger ${path} --pose-deg 0 RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE err)
  # --pose-deg takes one angle per joint: 0 is one angle, right for n = 1 only.
  if(n EQUAL 1 AND NOT rc EQUAL 0)
    fail("map --pose-deg 0 on the 1-joint pose-dependent template: exit ${rc}: ${err}")
  endif()
  execute_process(COMMAND ${TENDON_SIM} step --finger ${path} --duration 1 --out ${WORK_DIR}/pose_template_step${n}
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("step on the ${n}-joint pose-dependent template: exit ${rc}: ${err}")
  endif()
endforeach()
message(STATUS "tendon-sim workspace, and pose-dependent templates of 1 to 6 joints")

# tune over the joint range: the poles of (35) do not depend on R (every
# joint at the file's 5 rad/s at every pose), those of (27) do, and the
# tendon-space gain is designed at the worst pose: the fastest pole of (27)
# over the range at the file's 5 rad/s, the others slower.
execute_process(COMMAND ${TENDON_SIM} tune --finger ${pose_file} --json RESULT_VARIABLE rc OUTPUT_VARIABLE js
                ERROR_QUIET)
string(JSON jlo GET "${js}" over_joint_range joint_space_poles 0)
string(JSON jhi GET "${js}" over_joint_range joint_space_poles 1)
string(JSON tlo GET "${js}" over_joint_range tendon_space_poles 0)
string(JSON thi GET "${js}" over_joint_range tendon_space_poles 1)
string(JSON at_len LENGTH "${js}" over_joint_range tendon_space_designed_at_deg)
if(NOT rc EQUAL 0 OR NOT jlo MATCHES "^(5|4\\.99999)" OR NOT jhi MATCHES "^(5|5\\.00000)" OR NOT thi MATCHES
   "^(5|4\\.99999)" OR NOT tlo LESS 4.0 OR NOT at_len EQUAL 2)
  fail("tune over the joint range: exit ${rc}; (35) ${jlo} .. ${jhi} (expected 5 .. 5), (27) ${tlo} .. ${thi} "
       "(expected the fastest at 5), designed at ${at_len} angles")
endif()
