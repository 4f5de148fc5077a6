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
source "$source_dir/tests/farm/shot.sh"
make_shot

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

one_run
same_as_one_run farm.openjd "$work/job"
chunks=$(ls "$work/job/reports" | wc -l)
[ "$chunks" -ge 3 ] || { echo "farm.openjd: $chunks chunk reports, expected 3 or more"; exit 1; }
shot_report_covers_the_shot "$work/job/shot.json"

# A retry: every chunk finds its frames written and cooks nothing; the files stay as they were.
before=$(cd "$work/job" && find . -name 'groom.*.bgeo.sc' -printf '%p %T@\n' | sort)
run_job retry
after=$(cd "$work/job" && find . -name 'groom.*.bgeo.sc' -printf '%p %T@\n' | sort)
[ "$before" = "$after" ] || { echo "farm.openjd: the retry rewrote frames"; exit 1; }
grep -q "skipping 2 of 2 frames" "$work/openjd.retry.log" ||
  { echo "farm.openjd: the retry did not skip"; exit 1; }
echo "farm.openjd: $chunks chunks, 14 files byte-identical to one run; the retry skipped every frame"
