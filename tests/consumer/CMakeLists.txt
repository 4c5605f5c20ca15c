# A minimal outside project that uses tendon the way a firmware team would.
cmake_minimum_required(VERSION 3.21)
project(tendon_consumer LANGUAGES CXX)

set(TENDON_CONSUME "find_package" CACHE STRING "find_package or add_subdirectory")
if(TENDON_CONSUME STREQUAL "find_package")
  find_package(tendon 0.1 REQUIRED)
else()
  add_subdirectory(${TENDON_SOURCE_DIR} tendon)
  # add_subdirectory users get the library alone.
  foreach(t tendon-sim test_map bench_tda)
    if(TARGET ${t})
      message(FATAL_ERROR "add_subdirectory pulled in the host target ${t}")
    endif()
  endforeach()
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tendon::tendon)
target_compile_options(consumer PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror)
