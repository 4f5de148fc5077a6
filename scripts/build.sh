#!/usr/bin/env bash
# Release build of the tools into build/release (after installing what is missing).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHAIR_BUILD_TESTS=OFF -DHAIR_BUILD_PYTHON=OFF >/dev/null
cmake --build build/release
