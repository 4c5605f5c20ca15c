# A minimal outside project that uses tendon the way a firmware team would
# (tendon::tendon alone, and tendon::pil for a processor-in-the-loop
# target), and the way a desktop program would (tendon::sim).
cmake_minimum_required(VERSION 3.21)
project(tendon_consumer LANGUAGES CXX)

set(TENDON_CONSUME "find_package" CACHE STRING "find_package or add_subdirectory")
if(TENDON_CONSUME STREQUAL "find_package")
  find_package(tendon 2.0 REQUIRED COMPONENTS sim pil)
else()
  add_subdirectory(${TENDON_SOURCE_DIR} tendon)
  # add_subdirectory users get the libraries alone.
  foreach(t tendon-sim tendon_experiments test_map bench_tda)
    if(TARGET ${t})
      message(FATAL_ERROR "add_subdirectory pulled in the host target ${t}")
    endif()
  endforeach()
endif()
foreach(t tendon::tendon tendon::sim tendon::pil)
  if(NOT TARGET ${t})
    message(FATAL_ERROR "${TENDON_CONSUME}: no target ${t}")
  endif()
endforeach()

# The core, as firmware uses it; main.cpp also checks that no simulator or
# processor-in-the-loop header is visible through tendon::tendon.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tendon::tendon)
target_compile_options(consumer PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror)

# The host-only simulator, with exceptions and RTTI as a desktop program has them.
add_executable(consumer_sim sim_main.cpp)
target_link_libraries(consumer_sim PRIVATE tendon::sim)
target_compile_options(consumer_sim PRIVATE -Wall -Wextra -Wpedantic -Werror)

# The processor-in-the-loop link, as a target's firmware uses it: no exceptions, no RTTI.
add_executable(consumer_pil pil_main.cpp)
target_link_libraries(consumer_pil PRIVATE tendon::pil)
target_compile_options(consumer_pil PRIVATE -fno-exceptions -fno-rtti -Wall -Wextra -Wpedantic -Werror)
