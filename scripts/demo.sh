#!/usr/bin/env bash
# The main job: set-up, release build, then the demo. Until the deformer lands this describes
# and converts a real groom (the TressFX ratboy mohawk) into out/demo.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=${1:-out/demo}
mkdir -p "$out"
hairdeform=build/release/apps/hairdeform
groom=../shared/data/tressfx_ratboy/Ratboy_mohawk.tfx
"$hairdeform" info "$groom"
"$hairdeform" convert "$groom" "$out/ratboy_mohawk.bgeo.sc"
"$hairdeform" convert "$groom" "$out/ratboy_mohawk.vtp"
"$hairdeform" params > "$out/params.json"
echo "demo: wrote $out/ratboy_mohawk.bgeo.sc, $out/ratboy_mohawk.vtp and $out/params.json"
