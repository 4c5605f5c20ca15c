# src/experiments: the experiments library (tendon::experiments), host only,
# with its public headers in src/experiments/include/tendon/experiments. The
# tests link it. src/cli: the tendon-sim program, a thin client of it (the
# only place that includes CLI11 or sets an exit status).
add_subdirectory(experiments)
if(TENDON_BUILD_TOOLS)
  add_subdirectory(cli)
endif()
