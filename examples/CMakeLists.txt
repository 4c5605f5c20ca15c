# Numbered examples; each is also run as a test so they cannot rot.
# 01 and 02 use the real-time core alone, as firmware does; 03 closes the
# loop on the simulated finger and so also links the simulator.
foreach(ex 01_tendon_map 02_tension_distribution 03_controller_loop)
  add_executable(example_${ex} ${ex}.cpp)
  target_link_libraries(example_${ex} PRIVATE tendon::tendon tendon_warnings)
  if(TENDON_BUILD_TESTS)
    add_test(NAME example.${ex} COMMAND example_${ex})
  endif()
endforeach()
target_link_libraries(example_03_controller_loop PRIVATE tendon::sim)
