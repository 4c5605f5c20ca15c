find_package(benchmark REQUIRED)

# tendon_add_benchmark(<name> <sources>...)
function(tendon_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE tendon::tendon benchmark::benchmark tendon_warnings)
endfunction()

tendon_add_benchmark(bench_map bench_map.cpp)
tendon_add_benchmark(bench_control bench_control.cpp)
tendon_add_benchmark(bench_plant bench_plant.cpp)
