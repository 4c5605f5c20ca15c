# Numbered examples; each is also run as a test so they cannot rot.
foreach(ex 01_tendon_map 02_tension_distribution)
  add_executable(example_${ex} ${ex}.cpp)
  target_link_libraries(example_${ex} PRIVATE tendon::tendon tendon_warnings)
  if(TENDON_BUILD_TESTS)
    add_test(NAME example.${ex} COMMAND example_${ex})
  endif()
endforeach()
