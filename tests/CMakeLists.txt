find_package(GTest REQUIRED)
include(GoogleTest)

# Support code shared by every test binary: the allocation probe (linked
# with --wrap=malloc), a main that takes --tendon-cases / --tendon-seed, and
# the random maps of every shape, compiled here once
# (TENDON_TEST_COMPILED_SUPPORT: support/random_maps.hpp declares them).
add_library(tendon_test_support OBJECT support/alloc_probe.cpp support/test_main.cpp support/random_maps.cpp)
target_link_libraries(tendon_test_support PUBLIC tendon::tendon GTest::gtest tendon_warnings)
target_include_directories(tendon_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(tendon_test_support PUBLIC TENDON_TEST_COMPILED_SUPPORT)
# Eigen's own allocation check needs asserts on, whatever the build type.
target_compile_definitions(tendon_test_support PUBLIC EIGEN_RUNTIME_NO_MALLOC)
target_compile_options(tendon_test_support PUBLIC -UNDEBUG -fno-builtin-malloc -fno-builtin-free
  -fno-builtin-calloc -fno-builtin-realloc)
target_link_options(tendon_test_support PUBLIC
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)

# tendon_add_test(<name> <sources>...): one GoogleTest binary, discovered by ctest.
function(tendon_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tendon_test_support)
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
endfunction()

# Every class template of the core for N = 3 in float and double, compiled
# once for the binaries that link it; their files include
# support/instances.hpp, which keeps them from instantiating these again.
add_library(tendon_test_instances OBJECT support/instances.cpp)
target_link_libraries(tendon_test_instances PRIVATE tendon_test_support)

# tendon_add_shape_objects(<test> <source> [libraries...]): <source> holds
# the per-shape half of a typed suite's properties and is compiled once per
# N = 1..6 (TENDON_TEST_SHAPE_N), one object each, linked into <test>: no
# single translation unit instantiates every shape, and the objects build
# in parallel.
function(tendon_add_shape_objects test source)
  foreach(n RANGE 1 6)
    add_library(${test}_n${n} OBJECT ${source})
    target_link_libraries(${test}_n${n} PRIVATE tendon_test_support ${ARGN})
    target_compile_definitions(${test}_n${n} PRIVATE TENDON_TEST_SHAPE_N=${n})
    target_link_libraries(${test} PRIVATE ${test}_n${n})
  endforeach()
endfunction()

tendon_add_test(test_support test_support.cpp)
# The map, its random properties (map_shapes.cpp per N) and its bad input.
tendon_add_test(test_map test_map.cpp map_properties.cpp)
tendon_add_shape_objects(test_map map_shapes.cpp)
# Both control laws, their configuration and their bad input.
tendon_add_test(test_controllers test_controllers.cpp test_controllers_bad_input.cpp)
foreach(t test_map test_controllers)
  target_link_libraries(${t} PRIVATE tendon_test_instances)
endforeach()
tendon_add_test(test_plant test_plant.cpp)
target_link_libraries(test_plant PRIVATE tendon::sim)

option(TENDON_TEST_CONSUMER "Test that outside projects consume the package (find_package, add_subdirectory)" ON)
if(TENDON_TEST_CONSUMER)
  # An outside project consumes the package both ways, compiled with
  # -fno-exceptions -fno-rtti -Werror.
  add_test(NAME consumer.find_package
    COMMAND ${CMAKE_COMMAND}
      -DMODE=find_package -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-find_package
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
  add_test(NAME consumer.add_subdirectory
    COMMAND ${CMAKE_COMMAND}
      -DMODE=add_subdirectory -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-add_subdirectory
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
  set_tests_properties(consumer.find_package consumer.add_subdirectory PROPERTIES TIMEOUT 300)
endif()

# The experiments of section 8, against the analytic closed loops, and the
# fault scenarios: tendon_experiments (src/) is built whenever the tests are.
tendon_add_test(test_closed_loop test_closed_loop.cpp)
target_link_libraries(test_closed_loop PRIVATE tendon_experiments)
tendon_add_test(test_faults test_faults.cpp)
target_link_libraries(test_faults PRIVATE tendon_experiments)
target_compile_definitions(test_faults PRIVATE TENDON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Finger files: the shipped R2 file against the simulated R2 finger, the
# defaults, and the step on fingers of our own design.
tendon_add_test(test_finger test_finger.cpp)
target_link_libraries(test_finger PRIVATE tendon_experiments)
target_compile_definitions(test_finger PRIVATE TENDON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Gain design (gain_design.hpp), against the paper's formulas, the
# experiments' gain rules and the simulated R2 finger; its random-map
# properties compiled per N (gain_design_shapes.cpp), the reference
# (support/gain_reference.cpp) once.
add_library(tendon_test_gain_reference OBJECT support/gain_reference.cpp)
target_link_libraries(tendon_test_gain_reference PUBLIC tendon_test_support)
tendon_add_test(test_gain_design test_gain_design.cpp)
target_link_libraries(test_gain_design PRIVATE tendon_experiments tendon_test_gain_reference)
tendon_add_shape_objects(test_gain_design gain_design_shapes.cpp tendon_test_gain_reference)

# The program prints the default plant.
if(TARGET tendon-sim)
  add_test(NAME cli.plant COMMAND tendon-sim plant)
  set_tests_properties(cli.plant PROPERTIES PASS_REGULAR_EXPRESSION "G\\(0\\) \\[m/\\(s\\*V\\)\\]")
  add_test(NAME cli.plant_json COMMAND tendon-sim plant --json)
  set_tests_properties(cli.plant_json PROPERTIES PASS_REGULAR_EXPRESSION "\"dc_gain\": 0\\.0031")
  add_test(NAME cli.map
    COMMAND ${CMAKE_COMMAND} -DTENDON_SIM=$<TARGET_FILE:tendon-sim> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli-map
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/map.cmake)
  # Finger files: the template of every N, one-line errors for bad files.
  add_test(NAME cli.finger
    COMMAND ${CMAKE_COMMAND} -DTENDON_SIM=$<TARGET_FILE:tendon-sim> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli-finger
      -DFINGERS=${PROJECT_SOURCE_DIR}/fingers -DCXX=${CMAKE_CXX_COMPILER} -DTENDON_INCLUDE=${PROJECT_SOURCE_DIR}/include
      "-DEIGEN_INCLUDE=$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/finger.cmake)
  set_tests_properties(cli.finger PROPERTIES TIMEOUT 120)
else()
  message(STATUS "tendon: cli tests skipped: TENDON_BUILD_TOOLS is OFF")
endif()

# Tension distribution: the R2 finger, edge cases and bad input
# (test_tda), and the random properties of every shape (test_tda_random,
# tda_shapes.cpp per N). GLPK (Debian's libglpk-dev) is the LP cross-check;
# the references are compiled once.
include(${PROJECT_SOURCE_DIR}/cmake/glpk.cmake)
add_library(tendon_test_tda_reference OBJECT support/tda_reference.cpp)
target_link_libraries(tendon_test_tda_reference PUBLIC tendon_test_support tendon_glpk)
tendon_add_test(test_tda test_tda.cpp)
tendon_add_test(test_tda_random test_tda_random.cpp tda_properties.cpp)
target_link_libraries(test_tda_random PRIVATE tendon_test_tda_reference)
tendon_add_shape_objects(test_tda_random tda_shapes.cpp tendon_glpk)
foreach(t test_tda test_tda_random)
  target_link_libraries(${t} PRIVATE tendon_test_instances)
endforeach()

# The tda and tda-grid subcommands of tendon-sim.
if(TARGET tendon-sim)
  add_test(NAME cli.tda
    COMMAND ${CMAKE_COMMAND} -DTENDON_SIM=$<TARGET_FILE:tendon-sim> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli-tda
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/tda.cmake)
  set_tests_properties(cli.tda PROPERTIES TIMEOUT 120)
endif()  # without the program, the message above says that every cli test is skipped
