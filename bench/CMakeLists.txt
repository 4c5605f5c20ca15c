find_package(benchmark REQUIRED)

# tendon_add_benchmark(<name> <sources>...)
function(tendon_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tendon::tendon benchmark::benchmark tendon_warnings)
endfunction()

tendon_add_benchmark(bench_map bench_map.cpp)
# The full loop and the plant run the host-only simulator.
tendon_add_benchmark(bench_control bench_control.cpp)
tendon_add_benchmark(bench_plant bench_plant.cpp)
target_link_libraries(bench_control PRIVATE tendon::sim)
target_link_libraries(bench_plant PRIVATE tendon::sim)
# The loop on the native plant and on MuJoCo side by side (when MuJoCo is found).
if(TENDON_HAVE_MUJOCO)
  tendon_add_benchmark(bench_mujoco bench_mujoco.cpp)
  target_link_libraries(bench_mujoco PRIVATE tendon_experiments)
endif()

include(${PROJECT_SOURCE_DIR}/cmake/glpk.cmake)
tendon_add_benchmark(bench_tda bench_tda.cpp)
# The GLPK baseline and the random maps are shared with the tests.
target_include_directories(bench_tda PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(bench_tda PRIVATE tendon_glpk)
# The random maps of every shape, one object per N, compiled in parallel.
foreach(n RANGE 1 6)
  add_library(bench_tda_n${n} OBJECT bench_tda_random.cpp)
  target_compile_definitions(bench_tda_n${n} PRIVATE TENDON_BENCH_N=${n})
  target_include_directories(bench_tda_n${n} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(bench_tda_n${n} PRIVATE tendon::tendon benchmark::benchmark tendon_warnings)
  target_link_libraries(bench_tda PRIVATE bench_tda_n${n})
endforeach()
