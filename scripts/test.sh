#!/usr/bin/env bash
# Builds everything and runs every test (GoogleTest suites, the sanitizer build of the
# corrupt-input tests, command-line and real-client checks) under ctest. Installs missing system
# packages first. Ends with ctest's summary line; exits non-zero if anything fails.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build=build/test
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHAIR_WERROR=ON >/dev/null
cmake --build "$build"
cd "$build"
ctest --output-on-failure -j "$(nproc)"
