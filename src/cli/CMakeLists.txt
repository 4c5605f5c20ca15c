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
  cmd_campaign.cpp
  cmd_finger.cpp
  cmd_identify.cpp)

# The plotting script travels inside the program (it is fed to python3 on
# stdin), so an installed tendon-sim needs no data files.
file(READ ${PROJECT_SOURCE_DIR}/scripts/plot.py TENDON_PLOT_SCRIPT)
configure_file(plot_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/plot_script.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot.py)
target_include_directories(tendon-sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
# build/<preset>/src/tendon-sim, where the docs and the tests look for it.
set_target_properties(tendon-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/src)
target_link_libraries(tendon-sim PRIVATE tendon_experiments CLI11::CLI11 nlohmann_json::nlohmann_json tendon_warnings)
install(TARGETS tendon-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The program's sources share their heavy headers (Eigen, nlohmann_json,
# CLI11, the experiments library): compiled as two translation units of seven
# sources (and six), they are parsed twice instead of thirteen times.
set_target_properties(tendon-sim PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 7)
