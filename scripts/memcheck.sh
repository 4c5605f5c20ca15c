#!/usr/bin/env bash
# Runs the release build's GoogleTest binaries under valgrind memcheck
# (not part of test.sh: about ten minutes). Fails on any error or leak.
# valgrind replaces malloc, so the allocation probe's own self-tests (which
# count through the project's malloc hook) are left out; the tests that
# assert no allocation still run, and the probe then sees none.
#   cmake --workflow --preset release && ./scripts/memcheck.sh [test_name...]
set -euo pipefail
cd "$(dirname "$0")/.."
bin=build/release/tests
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(test_map test_tda test_tda_double test_tda_float test_controllers
                                 test_plant test_bad_input test_closed_loop test_faults)
for t in "${tests[@]}"; do
  echo "memcheck: $t" >&2
  valgrind --tool=memcheck --error-exitcode=3 --leak-check=full --errors-for-leak-kinds=definite,indirect \
    --quiet "$bin/$t" --gtest_brief=1 --gtest_filter='-AllocationProbe.*' >/dev/null ||
    { echo "memcheck: $t failed (valgrind errors exit with 3, a failing test with 1)" >&2; exit 1; }
done
echo "memcheck: clean (${#tests[@]} binaries)" >&2
