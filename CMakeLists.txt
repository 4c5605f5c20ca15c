cmake_minimum_required(VERSION 3.21)
project(tendon VERSION 2.0.0 LANGUAGES CXX
        DESCRIPTION "Header-only real-time control for n+1 tendon-driven fingers")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(TENDON_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(TENDON_BUILD_BENCHMARKS "Build the Google Benchmark executables" ${PROJECT_IS_TOP_LEVEL})
option(TENDON_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(TENDON_BUILD_TOOLS "Build the tendon-sim command-line program" ${PROJECT_IS_TOP_LEVEL})
option(TENDON_BUILD_FIRMWARE "Build the Cortex-M firmware images (needs an arm-none-eabi toolchain file)" OFF)
# Off in a plain configure: a user's own build and install must not fail on
# a new compiler's new warning. The presets and CI turn it on.
option(TENDON_WERROR "Treat warnings as errors in the project's own targets (the presets turn it on)" OFF)
option(TENDON_BUILD_PYTHON "Build the Python package (needs pybind11; off with a message when it is missing)" ${PROJECT_IS_TOP_LEVEL})
option(TENDON_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only; the fuzz preset)" OFF)

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
endif()

# ---------------------------------------------------------------- the library
add_library(tendon INTERFACE)
add_library(tendon::tendon ALIAS tendon)
target_compile_features(tendon INTERFACE cxx_std_17)
target_include_directories(tendon INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tendon INTERFACE Eigen3::Eigen)

# tendon_add_component(<name>): the header-only target tendon::<name> over
# <name>/include, installed to include/tendon-<name>, on the core. Its
# headers live apart from the core's so that a target linking
# tendon::tendon alone, a firmware image, cannot include them; the
# spelling stays <tendon/<name>/...>, after the namespace tendon::<name>.
function(tendon_add_component name)
  add_library(tendon_${name} INTERFACE)
  add_library(tendon::${name} ALIAS tendon_${name})
  set_target_properties(tendon_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(tendon_${name} INTERFACE
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${name}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/tendon-${name}>)
  target_link_libraries(tendon_${name} INTERFACE tendon::tendon)
endfunction()

# tendon::sim: the host-only plant and loop runner (standard library,
# exceptions, POSIX clocks).
tendon_add_component(sim)
# tendon::pil: the frames (COBS + CRC-16) and messages of the link between
# tendon-sim pil and a target running the controller, and the target's side
# of it (docs/firmware.md). Host and target code, no heap and no exceptions
# like the core, but not the core.
tendon_add_component(pil)

# ---------------------------------------------------------------- MuJoCo
# tendon::mujoco: MuJoCo as a second physics engine for the simulated plant
# (mujoco/include; header-only over libmujoco). Optional: found when
# libmujoco-dev is installed (its CMake config also needs libqhull-dev and
# the GL headers of libgl-dev); without it the program's MuJoCo plants and
# their tests are left out.
option(TENDON_WITH_MUJOCO "Build tendon::mujoco and the MuJoCo plants when MuJoCo is found" ON)
set(TENDON_HAVE_MUJOCO OFF)
if(TENDON_WITH_MUJOCO AND (TENDON_BUILD_TOOLS OR TENDON_BUILD_TESTS OR TENDON_BUILD_BENCHMARKS))
  find_package(mujoco 2.2 QUIET)
  if(mujoco_FOUND)
    set(TENDON_HAVE_MUJOCO ON)
    add_library(tendon_mujoco INTERFACE)
    add_library(tendon::mujoco ALIAS tendon_mujoco)
    target_include_directories(tendon_mujoco INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/mujoco/include>)
    target_link_libraries(tendon_mujoco INTERFACE tendon::sim mujoco::mujoco)
    message(STATUS "tendon: MuJoCo ${mujoco_VERSION} found: tendon::mujoco and the MuJoCo plants are built")
  else()
    message(STATUS "tendon: MuJoCo not found (libmujoco-dev, libqhull-dev, libgl-dev): the MuJoCo plants and "
                   "their tests are left out")
  endif()
endif()

# Warning set for the project's own targets (never pushed onto consumers).
add_library(tendon_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(tendon_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference
    $<$<BOOL:${TENDON_WERROR}>:-Werror>)
endif()
# clang's -Wpedantic flags GoogleTest's TYPED_TEST_SUITE(Name, Types), whose
# macro leaves its `...` empty; nothing of the project's own is affected.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(tendon_warnings INTERFACE -Wno-gnu-zero-variadic-macro-arguments)
endif()

# ---------------------------------------------------------------- install
install(TARGETS tendon EXPORT tendonTargets)
install(DIRECTORY include/tendon DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(TENDON_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/tendon/cmake)
install(EXPORT tendonTargets NAMESPACE tendon:: DESTINATION ${TENDON_CMAKE_DIR})
# Component sim, with its own export file: find_package(tendon COMPONENTS
# sim) requires it, a plain find_package(tendon) loads it when installed.
install(TARGETS tendon_sim EXPORT tendonSimTargets COMPONENT sim)
install(DIRECTORY sim/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tendon-sim COMPONENT sim)
install(EXPORT tendonSimTargets NAMESPACE tendon:: DESTINATION ${TENDON_CMAKE_DIR} COMPONENT sim)
# Component pil, likewise: find_package(tendon COMPONENTS pil).
install(TARGETS tendon_pil EXPORT tendonPilTargets COMPONENT pil)
install(DIRECTORY pil/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tendon-pil COMPONENT pil)
install(EXPORT tendonPilTargets NAMESPACE tendon:: DESTINATION ${TENDON_CMAKE_DIR} COMPONENT pil)
configure_package_config_file(cmake/tendonConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/tendonConfig.cmake
  INSTALL_DESTINATION ${TENDON_CMAKE_DIR})
# ARCH_INDEPENDENT: a header-only package installed from a 64-bit host must
# still be accepted by a 32-bit firmware build.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tendonConfigVersion.cmake
  COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tendonConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/tendonConfigVersion.cmake
        DESTINATION ${TENDON_CMAKE_DIR})

# ---------------------------------------------------------------- host parts
# src/ holds the experiments library (tendon_experiments), which the tests
# link, and, with TENDON_BUILD_TOOLS, the tendon-sim program built on it.
if(TENDON_BUILD_TOOLS OR TENDON_BUILD_TESTS)
  add_subdirectory(src)
endif()
if(TENDON_BUILD_TESTS OR TENDON_BUILD_FIRMWARE)
  enable_testing()
endif()
if(TENDON_BUILD_PYTHON AND TARGET tendon_experiments)
  add_subdirectory(python)
endif()
if(TENDON_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(TENDON_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(TENDON_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(TENDON_BUILD_FIRMWARE)
  add_subdirectory(examples/firmware)  # the images a user copies (fw_control, fw_finger, fw_hand)
  add_subdirectory(tests/firmware)     # their checks, the self-test, the canary, the PIL image
endif()
if(TENDON_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(fuzz)
endif()
