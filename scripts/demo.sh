#!/usr/bin/env bash
# The main job: installs what is missing, builds the release tools and runs the built-in demo
# (50,000 curves, 48 frames) into out/demo, or the folder given as the first argument.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=${1:-out/demo}
build/release/apps/hairdeform demo --out "$out"
