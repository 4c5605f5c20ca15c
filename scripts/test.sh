#!/usr/bin/env bash
# Builds and runs the whole test suite: the release build, then the
# sanitizer build. Each step stops the run if it fails.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
cmake --workflow --preset release
cmake --workflow --preset asan
