# libFuzzer harnesses (clang only): map construction, each tension
# distribution algorithm, controller ticks. Each aborts on a broken
# invariant. A short run of each is a ctest test; docs/fuzzing.md explains
# long runs.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TENDON_BUILD_FUZZERS needs clang (libFuzzer); configure with the fuzz preset")
endif()

set(TENDON_FUZZ_SECONDS 15 CACHE STRING "Length of each harness's ctest run [s]")
# Long runs go four to seven times faster with UBSan alone (the harnesses check
# their invariants themselves): -DTENDON_FUZZ_SANITIZERS=undefined.
set(TENDON_FUZZ_SANITIZERS "address,undefined" CACHE STRING "Sanitizers besides fuzzer for the harnesses")
set(TENDON_FUZZ_FLAGS -fsanitize=fuzzer,${TENDON_FUZZ_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)

# tendon_add_fuzzer(<name> <sources> [definitions...]); <sources> a list.
function(tendon_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tendon::tendon tendon_warnings)
  target_compile_options(${name} PRIVATE ${TENDON_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${TENDON_FUZZ_FLAGS})
  target_compile_definitions(${name} PRIVATE ${ARGN})
  # The working corpus lives in the build tree and grows from run to run
  # (libFuzzer writes new inputs into the first directory only). Every run
  # also replays the seed corpus: fuzz/corpus/<name>_seed_corpus.tar.gz (the
  # minimised corpus of the long runs, docs/fuzzing.md), unpacked into the
  # build tree at build time and again whenever the archive changes.
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${corpus})
  set(archive ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}_seed_corpus.tar.gz)
  set(seeds)
  set(required)
  if(EXISTS ${archive})
    set(seeds ${CMAKE_CURRENT_BINARY_DIR}/seed_corpus/${name})
    set(stamp ${seeds}.stamp)
    add_custom_command(OUTPUT ${stamp}
      COMMAND ${CMAKE_COMMAND} -E rm -rf ${seeds}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${seeds}
      COMMAND ${CMAKE_COMMAND} -E chdir ${seeds} ${CMAKE_COMMAND} -E tar xf ${archive}
      COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
      DEPENDS ${archive}
      COMMENT "Unpacking the seed corpus of ${name}"
      VERBATIM)
    add_custom_target(${name}_seed_corpus ALL DEPENDS ${stamp})
    add_dependencies(${name} ${name}_seed_corpus)
    set(required REQUIRED_FILES ${stamp})
  endif()
  add_test(NAME fuzz.${name}
    COMMAND ${name} -max_total_time=${TENDON_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/${name}- ${corpus} ${seeds})
  set_tests_properties(fuzz.${name} PROPERTIES TIMEOUT 120 ${required})
endfunction()

tendon_add_fuzzer(fuzz_map fuzz_map.cpp)
# The three TDA harnesses share one object of fuzz_tda.cpp; each names its
# algorithm in a one-line object of its own.
add_library(tendon_fuzz_tda OBJECT fuzz_tda.cpp)
target_link_libraries(tendon_fuzz_tda PRIVATE tendon::tendon tendon_warnings)
target_compile_options(tendon_fuzz_tda PRIVATE ${TENDON_FUZZ_FLAGS})
foreach(alg exact paper simplex)
  tendon_add_fuzzer(fuzz_tda_${alg} "fuzz_tda_algorithm.cpp;$<TARGET_OBJECTS:tendon_fuzz_tda>"
                    TENDON_FUZZ_ALGORITHM=${alg})
endforeach()
tendon_add_fuzzer(fuzz_controller fuzz_controller.cpp)
