# tendon-sim on MuJoCo: step --plant mujoco and mujoco-serial name their
# plant in JSON; step and map --mjcf run and read the hand-written model of
# examples/mujoco; a model that cannot be bound exits 2 with one line naming
# the file and the element; compare-plants writes its files. Invoked by
# ctest as
#   cmake -DTENDON_SIM=<path> -DWORK_DIR=<dir> -DSOURCE=<source dir> -P mujoco.cmake

file(MAKE_DIRECTORY ${WORK_DIR})
set(model ${SOURCE}/examples/mujoco/two-joint-finger.xml)
set(bind --mjcf-joints mcp,pip --mjcf-motors drive_flex,drive_mid,drive_ext --mjcf-tendons flexor,middle,extensor)

function(fail msg)
  message(FATAL_ERROR "${msg}")
endfunction()

foreach(plant mujoco mujoco-serial)
  execute_process(COMMAND ${TENDON_SIM} step --plant ${plant} --ideal-sensors --duration 2 --json
                  RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    fail("step --plant ${plant}: exit ${rc}: ${err}")
  endif()
  string(JSON name GET "${js}" plant)
  if(NOT name STREQUAL plant)
    fail("step --plant ${plant}: the report names the plant '${name}'")
  endif()
endforeach()

# The map of the model: R from its tendons' coefficients.
execute_process(COMMAND ${TENDON_SIM} map --mjcf ${model} ${bind} --json RESULT_VARIABLE rc OUTPUT_VARIABLE js
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("map --mjcf: exit ${rc}: ${err}")
endif()
string(JSON r01 GET "${js}" R 0 1)
string(JSON r12 GET "${js}" R 1 2)
if(NOT r01 EQUAL -0.006 OR NOT r12 EQUAL -0.006)
  fail("map --mjcf: R[0][1] = ${r01}, R[1][2] = ${r12}; the model's coefficients give -0.006 and -0.006")
endif()

# The controllers on the model.
execute_process(COMMAND ${TENDON_SIM} step --mjcf ${model} ${bind} --finger ${SOURCE}/fingers/examples/two-joint.json
                        --duration 2 --json RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
# Exit 1 says the run finished with its true tensions outside the limits
# (the model's actuators dip below f_min at the jump back, by 0.8 N): then
# the report must say so too.
if(rc EQUAL 1 AND err MATCHES "the true tensions left")
  string(JSON within GET "${js}" tensions_within_limits)
  if(within)
    fail("step --mjcf: exit 1 for tensions outside the limits, but the report says they stayed within")
  endif()
elseif(NOT rc EQUAL 0)
  fail("step --mjcf: exit ${rc}: ${err}")
endif()
string(JSON name GET "${js}" plant)
if(NOT name STREQUAL "mjcf:${model}")
  fail("step --mjcf: the report names the plant '${name}'")
endif()

# expect_refusal(<what> <pattern> <args>...): exit 2, nothing on stdout, one
# line on stderr matching the pattern.
function(expect_refusal what pattern)
  execute_process(COMMAND ${TENDON_SIM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2)
    fail("${what}: exit ${rc}, expected 2 (stderr: ${err})")
  endif()
  if(NOT out STREQUAL "")
    fail("${what}: printed to stdout: ${out}")
  endif()
  string(REGEX REPLACE "\n$" "" line "${err}")
  if(line MATCHES "\n")
    fail("${what}: more than one line on stderr:\n${err}")
  endif()
  if(NOT line MATCHES "${pattern}")
    fail("${what}: stderr '${line}' does not match '${pattern}'")
  endif()
endfunction()

expect_refusal("a missing name" "two-joint-finger\\.xml: joint 'dip': no such element" step --mjcf ${model}
               --mjcf-joints mcp,dip --mjcf-motors drive_flex,drive_mid,drive_ext --mjcf-tendons flexor,middle,extensor)
expect_refusal("too few motors" "names 2 motor sliders; 2 joints need 3" map --mjcf ${model} --mjcf-joints mcp,pip
               --mjcf-motors drive_flex,drive_mid --mjcf-tendons flexor,middle,extensor)
expect_refusal("a slider as a joint" "joint 'drive_ext': is not a hinge" step --mjcf ${model}
               --mjcf-joints mcp,drive_ext --mjcf-motors drive_flex,drive_mid,pip --mjcf-tendons flexor,middle,extensor)
expect_refusal("--plant with --mjcf" "--plant mujoco is not taken with it" step --plant mujoco --mjcf ${model} ${bind})

# The spatial-tendon model: MuJoCo's moment arms at a pose and the fit's
# beside them; the controllers run on it.
set(spatial ${SOURCE}/examples/mujoco/spatial-finger.xml)
execute_process(COMMAND ${TENDON_SIM} map --mjcf ${spatial} ${bind} --pose-deg 60,45 --json RESULT_VARIABLE rc
                OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("map --mjcf spatial --pose-deg: exit ${rc}: ${err}")
endif()
string(JSON r01 GET "${js}" R 0 1)
string(JSON r00 GET "${js}" R 0 0)
string(JSON f00 GET "${js}" fit R_fitted 0 0)
string(JSON rel GET "${js}" fit largest_difference_relative)
if(NOT r01 EQUAL -0.006 OR NOT r00 GREATER 0.0125 OR NOT r00 LESS 0.0135 OR NOT rel LESS 0.001)
  fail("map --mjcf spatial at (60, 45) deg: R[0][1] = ${r01} (the cylinder's -0.006), R[0][0] = ${r00} (12.9 mm), "
       "fit ${f00}, relative difference ${rel}")
endif()
expect_refusal("a pose of the wrong count" "--pose-deg takes 2 angles" map --mjcf ${spatial} ${bind} --pose-deg 10)
execute_process(COMMAND ${TENDON_SIM} step --mjcf ${spatial} ${bind} --ideal-sensors --duration 2 --json
                RESULT_VARIABLE rc OUTPUT_VARIABLE js ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("step --mjcf spatial: exit ${rc}: ${err}")
endif()
if(NOT err MATCHES "fitted as polynomials")
  fail("step --mjcf spatial: stderr does not state the fit: ${err}")
endif()

execute_process(COMMAND ${TENDON_SIM} compare-plants --duration 2 --out ${WORK_DIR}/plants --no-plots
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("compare-plants: exit ${rc}: ${err}")
endif()
foreach(f plant_native.csv plant_mujoco.csv plant_mujoco-serial.csv compare_plants.json)
  if(NOT EXISTS ${WORK_DIR}/plants/${f})
    fail("compare-plants: no ${f}")
  endif()
endforeach()
file(READ ${WORK_DIR}/plants/compare_plants.json js)
string(JSON dq GET "${js}" plants mujoco max_angle_diff_deg)
if(NOT dq LESS 0.01)
  fail("compare-plants: the twin differs from the native plant by ${dq} deg")
endif()
message(STATUS "tendon-sim runs on MuJoCo and refuses what it cannot bind")
