#!/usr/bin/env bash
# Installs the dependencies, builds the CI preset (release, warnings as errors) and runs
# every test with CTest. Usage: tools/run-tests.sh [extra ctest arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
cmake --preset ci
cmake --build --preset ci
ctest --preset ci "$@"
