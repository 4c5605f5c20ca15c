# tendon::experiments: the paper's experiments (section 8), the fault
# scenarios and the closed-loop analysis they are checked against, on the
# simulated finger; finger files (finger_file.hpp) and the per-N work of the
# map and tension-distribution commands (shapes.hpp). The program is built on
# it and the tests link it, so it is built whenever either is. It needs
# nlohmann_json (finger files are JSON), not CLI11.
find_package(nlohmann_json 3 REQUIRED)
add_library(tendon_experiments STATIC
  campaign.cpp
  campaign_record.cpp
  common.cpp
  csv.cpp
  analysis.cpp
  experiments.cpp
  faults.cpp
  finger_file.cpp
  identify.cpp
  latency.cpp
  pil.cpp
  plan.cpp
  plants.cpp
  shapes.cpp
  workspace.cpp)
# The MuJoCo plants (tendon::mujoco) when MuJoCo is found, else their refusal.
if(TENDON_HAVE_MUJOCO)
  target_sources(tendon_experiments PRIVATE mujoco_plants.cpp)
  target_link_libraries(tendon_experiments PRIVATE tendon::mujoco)
else()
  target_sources(tendon_experiments PRIVATE mujoco_plants_none.cpp)
endif()
# The fixed-size work, one source per N = 1..6 (kMaxJoints), generated:
# shapes_<N>.cpp (map, tda, tda-grid, gain design) and experiments_<N>.cpp
# (setup and step). Each N is instantiated once, and the sources build in
# parallel.
# TENDON_EXPERIMENT_JOINTS chooses the N the step experiment is compiled for
# (all six by default; the sanitizer preset takes the fingers its tests run:
# 2, 3 and 4 joints); run_step refuses another N with a message.
set(TENDON_EXPERIMENT_JOINTS "1;2;3;4;5;6" CACHE STRING "The N (1..6) the step experiment is built for")
set(TENDON_EXPERIMENT_FLAGS "")
foreach(n RANGE 1 6)
  set(TENDON_SHAPE_N ${n})
  configure_file(shapes_n.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/shapes_${n}.cpp @ONLY)
  target_sources(tendon_experiments PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/shapes_${n}.cpp)
  if(n IN_LIST TENDON_EXPERIMENT_JOINTS)
    configure_file(experiments_n.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/experiments_${n}.cpp @ONLY)
    target_sources(tendon_experiments PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/experiments_${n}.cpp)
    string(APPEND TENDON_EXPERIMENT_FLAGS "true, ")
  else()
    string(APPEND TENDON_EXPERIMENT_FLAGS "false, ")
  endif()
endforeach()
if(NOT 3 IN_LIST TENDON_EXPERIMENT_JOINTS)
  message(FATAL_ERROR "TENDON_EXPERIMENT_JOINTS must hold 3: the R2 finger's experiments and faults need it")
endif()
configure_file(experiment_joints.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/experiment_joints.hpp @ONLY)
# The built-in finger is fingers/r2-index.json, compiled in.
file(READ ${PROJECT_SOURCE_DIR}/fingers/r2-index.json TENDON_R2_FINGER_JSON)
configure_file(finger_r2_index.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/finger_r2_index.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fingers/r2-index.json)
# The late-tick scenarios' built-in latency: cyclictest on the development machine.
file(READ ${PROJECT_SOURCE_DIR}/data/latency/cyclictest-1khz.hist TENDON_LATENCY_HIST)
configure_file(latency_cyclictest.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/latency_cyclictest.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/latency/cyclictest-1khz.hist)
target_include_directories(tendon_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
add_library(tendon::experiments ALIAS tendon_experiments)
find_package(Threads REQUIRED)
target_link_libraries(tendon_experiments PUBLIC tendon::sim tendon::pil nlohmann_json::nlohmann_json Threads::Threads PRIVATE tendon_warnings)
