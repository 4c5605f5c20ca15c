# GLPK from Debian's libglpk-dev: the LP cross-check of the tests and the
# LP baseline of the benchmarks (host only; the library never uses it).
if(NOT TARGET tendon_glpk)
  find_path(GLPK_INCLUDE_DIR glpk.h REQUIRED)
  find_library(GLPK_LIBRARY glpk REQUIRED)
  add_library(tendon_glpk INTERFACE)
  target_include_directories(tendon_glpk SYSTEM INTERFACE ${GLPK_INCLUDE_DIR})
  target_link_libraries(tendon_glpk INTERFACE ${GLPK_LIBRARY})
endif()
