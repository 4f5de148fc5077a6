#!/usr/bin/env bash
# ctest farm.openjd: jobs/hairdeform.openjd.yaml validated by `openjd check` and run locally by
# `openjd run` (openjd-cli from PyPI, in .venv) on a small demo shot in chunks of 2 frames, with
# velocity from the neighbouring frames; every file must be byte for byte what one
# `hairdeform deform` run writes. A second run of the job (a retry) must skip every frame.
# Usage: check_openjd.sh SOURCE_DIR HAIRDEFORM WORK_DIR
set -euo pipefail
source_dir="$1"; hairdeform="$2"; work="$3"
openjd="$source_dir/.venv/bin/openjd"
template="$source_dir/jobs/hairdeform.openjd.yaml"
rm -rf "$work"
mkdir -p "$work"
"$hairdeform" demo --curves 800 --frames 6 --out "$work/demo" >/dev/null
in="$work/demo/inputs"
settings='{"mode": "swing_pinned", "velocity_source": "frames"}'

"$openjd" check "$template"
run_job() {
  "$openjd" run "$template" --step Assemble --run-dependencies \
    -p "Hairdeform=$hairdeform" -p "Groom=$in/groom.bgeo.sc" -p "GuidesRest=$in/guides_rest.bgeo.sc" \
    -p "GuidesAnim=$in/guides_anim.\$F4.bgeo.sc" -p "SkinRest=$in/skin_rest.obj" \
    -p "SkinAnim=$in/skin_anim.\$F4.bgeo.sc" -p Frames=1-6 -p ChunkSize=2 \
    -p "Settings=$settings" -p "OutDir=$work/job" > "$work/openjd.$1.log" 2>&1 ||
    { tail -40 "$work/openjd.$1.log"; echo "openjd run failed (log: $work/openjd.$1.log)"; exit 1; }
}
run_job first

# One process over the whole shot, from the groom itself (not the cached capture).
"$hairdeform" deform --groom "$in/groom.bgeo.sc" --guides-rest "$in/guides_rest.bgeo.sc" \
  --guides-anim "$in/guides_anim.\$F4.bgeo.sc" --skin-rest "$in/skin_rest.obj" \
  --skin-anim "$in/skin_anim.\$F4.bgeo.sc" --frames 1-6 --set mode=swing_pinned \
  --set velocity_source=frames --out "$work/one/groom.\$F4.bgeo.sc" --out "$work/one/groom.usda" \
  --out "$work/one/vtk/groom.\$F4.vtp" 2>/dev/null

compared=0
while IFS= read -r file; do
  cmp "$work/one/$file" "$work/job/$file" || { echo "farm.openjd: $file differs from one run"; exit 1; }
  compared=$((compared + 1))
done < <(cd "$work/one" && find . -type f | sort)
[ "$compared" -eq 14 ] || { echo "farm.openjd: compared $compared files, expected 14"; exit 1; }
chunks=$(ls "$work/job/reports" | wc -l)
[ "$chunks" -ge 3 ] || { echo "farm.openjd: $chunks chunk reports, expected 3 or more"; exit 1; }
python3 - "$work/job/shot.json" <<'PY'
import json, sys
shot = json.load(open(sys.argv[1]))
frames = [f["frame"] for f in shot["frames"]]
assert frames == [1, 2, 3, 4, 5, 6], frames
assert shot["params"]["velocity_source"] == "frames" and shot["velocity"] == "centred", shot["velocity"]
PY

# A retry: every chunk finds its frames written and cooks nothing; the files stay as they were.
before=$(cd "$work/job" && find . -name 'groom.*.bgeo.sc' -printf '%p %T@\n' | sort)
run_job retry
after=$(cd "$work/job" && find . -name 'groom.*.bgeo.sc' -printf '%p %T@\n' | sort)
[ "$before" = "$after" ] || { echo "farm.openjd: the retry rewrote frames"; exit 1; }
grep -q "skipping 2 of 2 frames" "$work/openjd.retry.log" ||
  { echo "farm.openjd: the retry did not skip"; exit 1; }
echo "farm.openjd: $chunks chunks, $compared files byte-identical to one run; the retry skipped every frame"
