#!/usr/bin/env bash
# ctest blender.extension: packs the extension (scripts/build_blender_extension.sh), then has
# headless Blender install it into an empty user folder and deform with it (check_extension.py).
# Usage: check_extension.sh SOURCE_DIR HAIRDEFORM_CLI WORK_DIR
set -euo pipefail
source_dir="$1"; cli="$2"; work="$3"
rm -rf "$work"
mkdir -p "$work/user"
bash "$source_dir/scripts/build_blender_extension.sh" "$work/package"
unset PYTHONPATH
BLENDER_USER_RESOURCES="$work/user" "$source_dir/.venv/bin/python" "$source_dir/blender/tests/check_extension.py" \
  "$work/package/hairdeform-0.1.0.zip" "$cli" "$work/run"
