# The Python package `tendon` (pybind11): the map, the tension distribution
# in batches, finger files and the step, for /usr/bin/python3 by default.
# `cmake --install <build> --component python` puts it in that
# interpreter's site directory.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "tendon: the Python package is off: pybind11 not found (Debian: pybind11-dev python3-pybind11)")
  return()
endif()
message(STATUS "tendon: the Python package for ${Python_EXECUTABLE} (pybind11 ${pybind11_VERSION})")
pybind11_add_module(_tendon NO_EXTRAS src/module.cpp src/control.cpp)  # no LTO: the link stays quick
target_link_libraries(_tendon PRIVATE tendon_experiments)
# The project's warnings, but for one: g++ 12 at -O2 sees a null
# dereference inside pybind11's own clear_patients() (std::unordered_map::
# erase, inlined), not in this code.
target_compile_options(_tendon PRIVATE $<TARGET_PROPERTY:tendon_warnings,INTERFACE_COMPILE_OPTIONS>
  $<$<CXX_COMPILER_ID:GNU>:-Wno-null-dereference>)
# The controller and plant wrappers instantiate both laws and the plant for
# 1..6 joints: at -O2 this one file took 214 s of the test command's build, at
# -O1 102 s. Its speed is the binding's (a tick from Python costs ~11 us, almost
# all of it crossing into Python); the batch TDA (module.cpp) keeps -O2.
set_source_files_properties(src/control.cpp PROPERTIES COMPILE_OPTIONS
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<NOT:$<CONFIG:Debug>>>:-O1>)
set_target_properties(tendon_experiments PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The package beside the module in the build tree, so that the tests import it from there.
set(pkg ${CMAKE_CURRENT_BINARY_DIR}/tendon)
set_target_properties(_tendon PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${pkg})
foreach(py __init__.py sim.py)
  configure_file(tendon/${py} ${pkg}/${py} COPYONLY)
endforeach()
add_custom_target(tendon_python ALL DEPENDS _tendon)
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib'))"
                OUTPUT_VARIABLE site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(TENDON_PYTHON_SITE "${site}" CACHE PATH "Where `cmake --install --component python` puts the package")
install(TARGETS _tendon LIBRARY DESTINATION ${TENDON_PYTHON_SITE}/tendon COMPONENT python EXCLUDE_FROM_ALL)
install(FILES tendon/__init__.py tendon/sim.py DESTINATION ${TENDON_PYTHON_SITE}/tendon COMPONENT python EXCLUDE_FROM_ALL)
if(TENDON_BUILD_TESTS)
  add_test(NAME python.pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME python.example_design_study
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/design_study.py
      ${CMAKE_CURRENT_BINARY_DIR}/design_study.png)
  add_test(NAME python.example_loop
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/loop.py r2-index
      ${CMAKE_CURRENT_BINARY_DIR}/loop.png)
  add_test(NAME python.example_finger_step
    COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/finger_step.py
      ${PROJECT_SOURCE_DIR}/fingers/examples/two-joint.json ${CMAKE_CURRENT_BINARY_DIR}/finger_step.png)
  set(env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};TENDON_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg")
  if(TARGET tendon-sim)  # the tests compare with the program's output
    list(APPEND env "TENDON_SIM=$<TARGET_FILE:tendon-sim>")
  endif()
  set_tests_properties(python.pytest python.example_design_study python.example_loop python.example_finger_step
    PROPERTIES ENVIRONMENT "${env}" TIMEOUT 300)
endif()
