#!/usr/bin/env bash
# Builds everything and runs every test (GoogleTest suites, the sanitizer build of the
# corrupt-input tests, command-line and real-client checks) under ctest. Installs missing system
# packages first. Ends with ctest's summary line; exits non-zero if anything fails.
# The test build is instrumented with UBSan (HAIR_UBSAN): undefined behaviour anywhere in any
# test stops it with the report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build=build/test
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAIR_WERROR=ON -DHAIR_UBSAN=ON >/dev/null
cmake --build "$build"
cd "$build"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --output-on-failure -j "$(nproc)"
