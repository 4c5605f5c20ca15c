find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# The program's parts that the tests also use.
add_library(tendon_cli STATIC
  common.cpp
  analysis.cpp
  experiments.cpp
  faults.cpp)
target_include_directories(tendon_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tendon_cli PUBLIC tendon::sim CLI11::CLI11 nlohmann_json::nlohmann_json PRIVATE tendon_warnings)

add_executable(tendon-sim
  main.cpp
  cmd_map.cpp
  cmd_plant.cpp
  cmd_experiments.cpp
  cmd_tda.cpp
  cmd_tda_grid.cpp
  cmd_faults.cpp)

# The plotting script travels inside the program (it is fed to python3 on
# stdin), so an installed tendon-sim needs no data files.
file(READ ${PROJECT_SOURCE_DIR}/scripts/plot.py TENDON_PLOT_SCRIPT)
configure_file(plot_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/plot_script.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot.py)
target_link_libraries(tendon-sim PRIVATE tendon_cli tendon_warnings)
install(TARGETS tendon-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
