# tendon_experiments: the paper's experiments (section 8), the fault
# scenarios and the closed-loop analysis they are checked against, on the
# simulated finger. The program is built on it and the tests link it, so
# it is built whenever either is; it needs neither CLI11 nor JSON.
add_library(tendon_experiments STATIC
  common.cpp
  csv.cpp
  analysis.cpp
  experiments.cpp
  faults.cpp)
target_include_directories(tendon_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tendon_experiments PUBLIC tendon::sim PRIVATE tendon_warnings)

if(NOT TENDON_BUILD_TOOLS)
  return()
endif()

# tendon-sim: the command line, the JSON output and the plots around the library.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_executable(tendon-sim
  main.cpp
  options.cpp
  json.cpp
  plot.cpp
  cmd_map.cpp
  cmd_plant.cpp
  cmd_experiments.cpp
  cmd_tda.cpp
  cmd_tda_grid.cpp
  cmd_faults.cpp
  shapes.cpp)

# The fixed-size work of map, tda and tda-grid, one source per N (shapes.hpp):
# each N's map and solvers are instantiated once, in parallel, not in every
# command's source.
foreach(n RANGE 1 6)
  set(TENDON_SHAPE_N ${n})
  configure_file(shapes_n.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/shapes_${n}.cpp @ONLY)
  target_sources(tendon-sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/shapes_${n}.cpp)
endforeach()

# The plotting script travels inside the program (it is fed to python3 on
# stdin), so an installed tendon-sim needs no data files.
file(READ ${PROJECT_SOURCE_DIR}/scripts/plot.py TENDON_PLOT_SCRIPT)
configure_file(plot_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/plot_script.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot.py)
target_include_directories(tendon-sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tendon-sim PRIVATE tendon_experiments CLI11::CLI11 nlohmann_json::nlohmann_json tendon_warnings)
install(TARGETS tendon-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
