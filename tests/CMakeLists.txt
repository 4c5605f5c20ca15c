find_package(GTest REQUIRED)
include(GoogleTest)

# Support code shared by every test binary: the allocation probe (linked
# with --wrap=malloc) and a main that takes --tendon-cases / --tendon-seed.
add_library(tendon_test_support OBJECT support/alloc_probe.cpp support/test_main.cpp)
target_link_libraries(tendon_test_support PUBLIC tendon::tendon GTest::gtest tendon_warnings)
target_include_directories(tendon_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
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

tendon_add_test(test_support test_support.cpp)
tendon_add_test(test_map test_map.cpp test_instantiation.cpp)
tendon_add_test(test_controllers test_controllers.cpp)
tendon_add_test(test_plant test_plant.cpp)
target_link_libraries(test_plant PRIVATE tendon::sim)
tendon_add_test(test_bad_input test_bad_input.cpp)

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

# The experiments of section 8, against the analytic closed loops.
if(TARGET tendon_cli)
  tendon_add_test(test_closed_loop test_closed_loop.cpp)
  target_link_libraries(test_closed_loop PRIVATE tendon_cli)
  tendon_add_test(test_faults test_faults.cpp)
  target_link_libraries(test_faults PRIVATE tendon_cli)
endif()

# The program prints the default plant.
if(TARGET tendon-sim)
  add_test(NAME cli.plant COMMAND tendon-sim plant)
  set_tests_properties(cli.plant PROPERTIES PASS_REGULAR_EXPRESSION "G\\(0\\) \\[m/\\(s\\*V\\)\\]")
  add_test(NAME cli.plant_json COMMAND tendon-sim plant --json)
  set_tests_properties(cli.plant_json PROPERTIES PASS_REGULAR_EXPRESSION "\"dc_gain\": 0\\.0031")
  add_test(NAME cli.map
    COMMAND ${CMAKE_COMMAND} -DTENDON_SIM=$<TARGET_FILE:tendon-sim> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli-map
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/map.cmake)
endif()

# Tension distribution. GLPK (Debian's libglpk-dev) is the LP cross-check.
include(${PROJECT_SOURCE_DIR}/cmake/glpk.cmake)
tendon_add_test(test_tda test_tda.cpp)
tendon_add_test(test_tda_double test_tda_double.cpp)
tendon_add_test(test_tda_float test_tda_float.cpp)
foreach(t test_tda test_tda_double test_tda_float)
  target_link_libraries(${t} PRIVATE tendon_glpk)
endforeach()

# The tda and tda-grid subcommands of tendon-sim.
if(TARGET tendon-sim)
  add_test(NAME cli.tda
    COMMAND ${CMAKE_COMMAND} -DTENDON_SIM=$<TARGET_FILE:tendon-sim> -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/cli-tda
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/tda.cmake)
  set_tests_properties(cli.tda PROPERTIES TIMEOUT 120)
endif()
