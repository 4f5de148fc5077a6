#!/usr/bin/env bash
# hairdeform as a SLURM job: one prepare job (check the shot, capture once into a content-hashed
# cache), an array job whose tasks deform the shot's frame chunks (--dependency=afterok on the
# prepare job), and an assemble job after the array (afterok). A chunk's files do not depend on
# the chunking (docs/FARM.md); a requeued or resubmitted chunk skips the frames it finished.
#
# Usage (on a submit host; SLURM_CONF and the usual sbatch environment apply):
#   hairdeform.slurm.sh --groom G --guides-rest R --guides-anim 'sim/guides.$F4.bgeo.sc' \
#       --frames 1-240 --out-dir DIR [--skin-rest S --skin-anim 'skin.$F4.bgeo.sc'] \
#       [--params params.json] [--chunk-size 8] [--formats bgeo.sc,usda,vtp] \
#       [--hairdeform PROGRAM] [--wait] [--sbatch-arg ARG]...
#
# Writes, for the formats asked (all three by default), DIR/groom.$F4.bgeo.sc,
# DIR/usd/groom.$F4.usda and DIR/groom.usda (the whole shot), DIR/vtk/groom.$F4.vtp and
# groom.pvd; and DIR/reports/ (per chunk), DIR/shot.json, DIR/check.json, DIR/cache/ (the
# capture) and DIR/slurm/ (the job's settings and logs). Prints the three job ids. With --wait
# it returns when the assemble job ends, with its exit status; a failing job cancels the jobs
# that depend on it (--kill-on-invalid-dep), and the log to read is named.
set -euo pipefail

die() { echo "hairdeform.slurm: $*" >&2; exit 2; }

# --- The job steps (run by SLURM: the script submits itself with --step NAME SETTINGS). ---

run_step() {
  local step="$1" settings="$2"
  # shellcheck source=/dev/null
  source "$settings"
  local skin=() params=() outs=() threads=()
  # As many threads as SLURM gave the job's task CPUs (hairdeform would otherwise use the node's).
  local cpus="${SLURM_CPUS_PER_TASK:-${SLURM_CPUS_ON_NODE:-}}"
  [ -n "$cpus" ] && threads=(--threads "$cpus")
  [ -n "$SKIN_REST" ] && skin=(--skin-rest "$SKIN_REST" --skin-anim "$SKIN_ANIM")
  [ -n "$PARAMS" ] && params=(--params "$PARAMS")
  [[ ",$FORMATS," == *,bgeo.sc,* ]] && outs+=(--out "$OUT/groom.\$F4.bgeo.sc")
  [[ ",$FORMATS," == *,usda,* ]] && outs+=(--out "$OUT/usd/groom.\$F4.usda")
  [[ ",$FORMATS," == *,vtp,* ]] && outs+=(--out "$OUT/vtk/groom.\$F4.vtp")
  case "$step" in
    prepare)
      # check leaves the groom to capture, which reads it anyway and fails as cleanly.
      "$HAIRDEFORM" "${threads[@]}" check --guides-rest "$GUIDES_REST" \
        --guides-anim "$GUIDES_ANIM" --frames "$FRAMES" "${skin[@]}" --report "$OUT/check.json"
      "$HAIRDEFORM" "${threads[@]}" capture --groom "$GROOM" --guides-rest "$GUIDES_REST" "${params[@]}" \
        --out-dir "$OUT/cache" --report "$OUT/slurm/capture.json" > "$OUT/slurm/capture.path.tmp"
      mv "$OUT/slurm/capture.path.tmp" "$OUT/slurm/capture.path"
      ;;
    deform)
      local first=$((FIRST + SLURM_ARRAY_TASK_ID * CHUNK))
      local last=$((first + CHUNK - 1))
      [ "$last" -gt "$LAST" ] && last=$LAST
      mkdir -p "$OUT/reports"
      "$HAIRDEFORM" "${threads[@]}" deform --groom "$(cat "$OUT/slurm/capture.path")" --guides-rest "$GUIDES_REST" \
        --guides-anim "$GUIDES_ANIM" "${skin[@]}" "${params[@]}" --frames "$first-$last" \
        --shot-frames "$FRAMES" --skip-existing "${outs[@]}" \
        --report "$OUT/reports/chunk.$first-$last.json"
      ;;
    assemble)
      "$HAIRDEFORM" assemble --reports "$OUT"/reports/chunk.*.json --report "$OUT/shot.json"
      if [[ ",$FORMATS," == *,usda,* ]]; then
        "$HAIRDEFORM" assemble --frames "$FRAMES" "${params[@]}" \
          --in "$OUT/usd/groom.\$F4.usda" --out "$OUT/groom.usda"
      fi
      if [[ ",$FORMATS," == *,vtp,* ]]; then
        "$HAIRDEFORM" assemble --frames "$FRAMES" "${params[@]}" \
          --in "$OUT/vtk/groom.\$F4.vtp" --out "$OUT/vtk/groom.pvd"
      fi
      ;;
    *) die "unknown step '$step'" ;;
  esac
}

if [ "${1:-}" = "--step" ]; then
  [ $# -eq 3 ] || die "usage: --step prepare|deform|assemble SETTINGS"
  set +e
  (set -e; run_step "$2" "$3")
  status=$?
  [ "$status" -eq 0 ] || echo "hairdeform.slurm: the $2 step failed (exit $status)" >&2
  exit "$status"
fi

# --- Submission. ---

groom="" guides_rest="" guides_anim="" skin_rest="" skin_anim="" frames="" out="" params=""
chunk=8 formats=bgeo.sc,usda,vtp hairdeform=hairdeform wait=0 sbatch_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --groom) groom="$2"; shift 2 ;;
    --guides-rest) guides_rest="$2"; shift 2 ;;
    --guides-anim) guides_anim="$2"; shift 2 ;;
    --skin-rest) skin_rest="$2"; shift 2 ;;
    --skin-anim) skin_anim="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --out-dir) out="$2"; shift 2 ;;
    --params) params="$2"; shift 2 ;;
    --chunk-size) chunk="$2"; shift 2 ;;
    --formats) formats="$2"; shift 2 ;;
    --hairdeform) hairdeform="$2"; shift 2 ;;
    --sbatch-arg) sbatch_args+=("$2"); shift 2 ;;
    --wait) wait=1; shift ;;
    -h | --help) sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
for required in groom guides_rest guides_anim frames out; do
  [ -n "${!required}" ] || die "--${required//_/-} is required"
done
if { [ -n "$skin_rest" ] && [ -z "$skin_anim" ]; } || { [ -z "$skin_rest" ] && [ -n "$skin_anim" ]; }; then
  die "--skin-rest and --skin-anim go together"
fi
[[ "$frames" =~ ^(-?[0-9]+)-(-?[0-9]+)$ ]] || die "--frames must be A-B (the shot), not '$frames'"
first="${BASH_REMATCH[1]}" last="${BASH_REMATCH[2]}"
[ "$first" -le "$last" ] || die "--frames $frames: the first frame is after the last"
[[ "$chunk" =~ ^[1-9][0-9]*$ ]] || die "--chunk-size must be a positive integer, not '$chunk'"
[[ "$formats" =~ ^(bgeo\.sc|usda|vtp)(,(bgeo\.sc|usda|vtp))*$ ]] ||
  die "--formats is a comma-separated list of bgeo.sc, usda, vtp, not '$formats'"
command -v sbatch >/dev/null || die "sbatch is not on PATH"

# Every path the jobs use is absolute: they run in SLURM's working directory, maybe on another host.
absolute() { [ -z "$1" ] && return 0; case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
if [[ "$hairdeform" == */* ]]; then hairdeform="$(absolute "$hairdeform")"; else
  hairdeform="$(command -v "$hairdeform")" || die "'$hairdeform' is not on PATH (give --hairdeform)"
fi
mkdir -p "$out/slurm"
out="$(cd "$out" && pwd)"
settings="$out/slurm/job.env"
{
  printf 'HAIRDEFORM=%q\nGROOM=%q\nGUIDES_REST=%q\nGUIDES_ANIM=%q\n' "$hairdeform" \
    "$(absolute "$groom")" "$(absolute "$guides_rest")" "$(absolute "$guides_anim")"
  printf 'SKIN_REST=%q\nSKIN_ANIM=%q\nPARAMS=%q\n' "$(absolute "$skin_rest")" \
    "$(absolute "$skin_anim")" "$(absolute "$params")"
  printf 'FRAMES=%q\nFIRST=%q\nLAST=%q\nCHUNK=%q\nFORMATS=%q\nOUT=%q\n' "$frames" "$first" \
    "$last" "$chunk" "$formats" "$out"
} > "$settings.tmp"
mv "$settings.tmp" "$settings"

self="$(cd "$(dirname "$0")" && pwd)/$(basename "$0")"
logs="$out/slurm/logs"
mkdir -p "$logs"
submit() {
  sbatch --parsable --kill-on-invalid-dep=yes "${sbatch_args[@]}" "$@"
}
chunks=$(((last - first) / chunk + 1))
prepare=$(submit --job-name=hairdeform-prepare --output="$logs/prepare.%j.log" \
  "$self" --step prepare "$settings")
deform=$(submit --job-name=hairdeform-deform --array="0-$((chunks - 1))" \
  --dependency="afterok:$prepare" --output="$logs/deform.%A_%a.log" \
  "$self" --step deform "$settings")
assemble=$(submit --job-name=hairdeform-assemble --dependency="afterok:$deform" \
  --output="$logs/assemble.%j.log" "$self" --step assemble "$settings")
echo "hairdeform.slurm: prepare job $prepare, deform array job $deform ($chunks chunks of $chunk" \
  "frames), assemble job $assemble; logs in $logs"
[ "$wait" -eq 1 ] || exit 0

# --wait: poll the queue (sbatch --wait polls with growing pauses of up to half a minute), then
# ask for each job's final state; every task must have COMPLETED.
while squeue -h -j "$prepare,$deform,$assemble" -o %i 2>/dev/null | grep -q .; do sleep 1; done
failed=0
for id in "$prepare" "$deform" "$assemble"; do
  states=$(scontrol show job -o "$id" 2>/dev/null | grep -o 'JobState=[A-Z_]* Reason=[^ ]*' || true)
  if [ -z "$states" ]; then
    # SLURM has forgotten the job (MinJobAge): the shot report is written last, by assemble.
    [ "$out/shot.json" -nt "$settings" ] && continue
    echo "hairdeform.slurm: job $id: SLURM no longer knows its state" >&2
    failed=1
  elif grep -v -q '^JobState=COMPLETED' <<< "$states"; then
    echo "hairdeform.slurm: job $id: $(grep -v '^JobState=COMPLETED' <<< "$states" | sort -u | tr '\n' ' ')" >&2
    failed=1
  fi
done
if [ "$failed" -ne 0 ]; then
  for log in "$logs"/*.log; do
    if grep -q "^hairdeform.slurm: the .* step failed" "$log"; then
      echo "  $log:" >&2
      tail -n 2 "$log" | sed 's/^/    /' >&2
    fi
  done
  exit 1
fi
echo "hairdeform.slurm: done; the shot is in $out"
