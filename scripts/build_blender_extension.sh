#!/usr/bin/env bash
# Packs the Blender extension: builds the hairdeform wheel (pip, the repository's pyproject.toml),
# bundles it with blender/hairdeform_blender/ and builds the extension .zip with Blender's own
# extension tool (from bpy in .venv), which also validates the manifest.
# Usage: scripts/build_blender_extension.sh [OUT_DIR]   (default build/blender)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-build/blender}"
bash scripts/setup.sh
# Blender's extension command line, shipped in the bpy wheel (found without importing bpy).
blender_ext=$(.venv/bin/python -c "
import importlib.util, pathlib
root = pathlib.Path(importlib.util.find_spec('bpy').origin).parent
print(next(root.glob('*/scripts/addons_core/bl_pkg/cli/blender_ext.py')))")
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
mkdir -p "$out" "$stage/hairdeform/wheels"
.venv/bin/pip wheel -q --disable-pip-version-check --no-deps -w "$stage/hairdeform/wheels" .
cp blender/hairdeform_blender/*.py blender/hairdeform_blender/blender_manifest.toml "$stage/hairdeform/"
wheel=$(cd "$stage/hairdeform" && ls wheels/*.whl)
sed -i "s|^wheels = \[\]|wheels = [\"./$wheel\"]|" "$stage/hairdeform/blender_manifest.toml"
grep -q "^wheels = \[\"./wheels/" "$stage/hairdeform/blender_manifest.toml" || {
  echo "build_blender_extension: could not list the wheel in the manifest" >&2; exit 1; }
.venv/bin/python "$blender_ext" build --source-dir "$stage/hairdeform" --output-dir "$out"
.venv/bin/python "$blender_ext" validate "$out"/hairdeform-*.zip
