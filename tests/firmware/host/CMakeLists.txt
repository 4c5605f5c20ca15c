# Host program that computes the values the firmware self-test must
# reproduce, with the host compiler and the same library. Configured and
# built by tests/firmware/CMakeLists.txt inside the firmware build tree.
cmake_minimum_required(VERSION 3.21)
project(tendon_fw_expected LANGUAGES CXX)
if(NOT TENDON_SOURCE_DIR)
  message(FATAL_ERROR "set TENDON_SOURCE_DIR to the tendon source tree")
endif()
# The library alone (tests, tools and examples default to off below the top level).
add_subdirectory(${TENDON_SOURCE_DIR} tendon EXCLUDE_FROM_ALL)
add_executable(generate_expected generate_expected.cpp)
# scenario.hpp, values.hpp, control_loop.hpp and sensor_log.hpp
# (tests/firmware), r2_finger.hpp (examples/firmware, the images' directory).
target_include_directories(generate_expected PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${TENDON_SOURCE_DIR}/examples/firmware)
target_link_libraries(generate_expected PRIVATE tendon::tendon tendon_warnings)
