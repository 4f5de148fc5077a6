#!/usr/bin/env bash
# Formats every C++ file of the repository with its .clang-format (what the ctest
# format.clang_format checks).
set -euo pipefail
cd "$(dirname "$0")/.."
find apps bench core io python tests viewer \( -name '*.cc' -o -name '*.h' \) -print0 | xargs -0 clang-format -i --style=file
