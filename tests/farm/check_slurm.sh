#!/usr/bin/env bash
# ctest farm.slurm: jobs/hairdeform.slurm.sh on a single-node SLURM that this test starts
# (scripts/slurm_local.sh: munged, slurmctld, slurmd with 2 worker slots) and stops by PID at
# the end, also on failure. The demo shot in chunks of 2 frames, with velocity from neighbouring
# frames: every file must be byte for byte what one `hairdeform deform` run writes. Then a shot
# with a broken frame: the prepare job fails naming it, the jobs after it are cancelled, and
# the submitter says so. If the daemons cannot start, the test fails with the reason.
# Usage: check_slurm.sh SOURCE_DIR HAIRDEFORM WORK_DIR
set -euo pipefail
source_dir="$1"; hairdeform="$2"; work="$3"
job="$source_dir/jobs/hairdeform.slurm.sh"
rm -rf "$work"
mkdir -p "$work"
source "$source_dir/tests/farm/shot.sh"

trap 'bash "$source_dir/scripts/slurm_local.sh" stop "$work/slurm"' EXIT
conf=$(bash "$source_dir/scripts/slurm_local.sh" start "$work/slurm" 2) ||
  { echo "farm.slurm: the single-node SLURM did not start (above: which daemon, and its log)"; exit 1; }
eval "$conf"
slots=$(scontrol show node localhost | grep -o 'CPUTot=[0-9]*')
[ "$slots" = "CPUTot=2" ] || { echo "farm.slurm: the node has $slots, expected 2 slots"; exit 1; }

make_shot
echo "$settings" > "$work/params.json"
submit() {
  local out="$1"; shift
  bash "$job" --hairdeform "$hairdeform" --groom "$in/groom.bgeo.sc" \
    --guides-rest "$in/guides_rest.bgeo.sc" --skin-rest "$in/skin_rest.obj" \
    --skin-anim "$in/skin_anim.\$F4.bgeo.sc" --frames 1-6 --chunk-size 2 \
    --params "$work/params.json" --out-dir "$out" --wait "$@"
}
submit "$work/job" --guides-anim "$in/guides_anim.\$F4.bgeo.sc" > "$work/submit.log" 2>&1 ||
  { cat "$work/submit.log"; tail -n 20 "$work/job/slurm/logs/"*.log; echo "farm.slurm: the job failed"; exit 1; }
grep -q "deform array job [0-9]* (3 chunks of 2 frames)" "$work/submit.log" ||
  { cat "$work/submit.log"; echo "farm.slurm: the job was not 3 chunks"; exit 1; }

one_run
same_as_one_run farm.slurm "$work/job"
chunks=$(ls "$work/job/reports" | wc -l)
[ "$chunks" -eq 3 ] || { echo "farm.slurm: $chunks chunk reports, expected 3"; exit 1; }
shot_report_covers_the_shot "$work/job/shot.json"
# Each chunk ran as its own array task of the deform job.
tasks=$(ls "$work/job/slurm/logs/" | grep -c '^deform\.[0-9]*_[0-2]\.log$')
[ "$tasks" -eq 3 ] || { echo "farm.slurm: $tasks deform task logs, expected 3"; exit 1; }

# A broken frame: check in the prepare job names it; deform and assemble never run.
broken="$work/broken"
mkdir -p "$broken"
cp "$in"/guides_anim.*.bgeo.sc "$broken/"
head -c 100 "$in/guides_anim.0004.bgeo.sc" > "$broken/guides_anim.0004.bgeo.sc"
if submit "$work/job_broken" --guides-anim "$broken/guides_anim.\$F4.bgeo.sc" > "$work/broken.log" 2>&1; then
  cat "$work/broken.log"; echo "farm.slurm: the job over a broken frame succeeded"; exit 1
fi
grep -q "the prepare step failed" "$work/broken.log" && grep -q "guides_anim.0004.bgeo.sc" "$work/broken.log" ||
  { cat "$work/broken.log"; echo "farm.slurm: the failure does not name the prepare step and frame"; exit 1; }
[ ! -e "$work/job_broken/groom.0001.bgeo.sc" ] && [ ! -e "$work/job_broken/shot.json" ] ||
  { echo "farm.slurm: jobs ran after the prepare job failed"; exit 1; }
echo "farm.slurm: 3 array tasks on 2 slots, 14 files byte-identical to one run; a broken frame stops the job at prepare"
