find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_executable(tendon-sim
  main.cpp
  common.cpp
  cmd_map.cpp
  cmd_tda.cpp
  cmd_tda_grid.cpp)
target_include_directories(tendon-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tendon-sim PRIVATE tendon::tendon CLI11::CLI11 nlohmann_json::nlohmann_json tendon_warnings)
install(TARGETS tendon-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
