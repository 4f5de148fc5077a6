#!/usr/bin/env bash
# The farm benchmark: the demo scene at --curves (default 1,000,000) x --frames (default 24)
# deformed by one `hairdeform deform` process, then by the SLURM job (jobs/hairdeform.slurm.sh)
# in chunks of 4 and of 8 frames on a single-node SLURM with 2 slots (scripts/slurm_local.sh)
# started for the run. For each: wall time from start to the last file, the chunks' start-up
# (reading the rest data and the cached capture, binding: `startup_s` of their reports), and the
# bytes every hairdeform process of the run read (`read_bytes`). Output: one .bgeo.sc per frame,
# with the demo's skin and v/accel; the job's first and last frame are compared with the single
# run's. Prints (and with --json writes) {"farm": {...}}.
# Usage: bench/farm_bench.sh [--curves N] [--frames N] [--chunks "4 8"] [--work DIR] [--json FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
curves=1000000 frames=24 chunk_sizes="4 8" work=build/farm_bench json_out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --curves) curves="$2"; shift 2 ;;
    --frames) frames="$2"; shift 2 ;;
    --chunks) chunk_sizes="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --json) json_out="$2"; shift 2 ;;
    *) echo "usage: bench/farm_bench.sh [--curves N] [--frames N] [--chunks \"4 8\"] [--work DIR] [--json FILE]" >&2
       exit 2 ;;
  esac
done
bash scripts/build.sh >/dev/null
hairdeform="$PWD/build/release/apps/hairdeform"
rm -rf "$work"
mkdir -p "$work"
work="$(cd "$work" && pwd)"
trap 'bash scripts/slurm_local.sh stop "$work/slurm" 2>/dev/null || true' EXIT

echo "farm_bench: writing the demo scene's inputs ($curves curves, $frames frames)" >&2
"$hairdeform" demo --inputs-only --curves "$curves" --frames "$frames" --out "$work/demo" >/dev/null
in="$work/demo/inputs"
now() { date +%s.%N; }

echo "farm_bench: one process" >&2
start=$(now)
"$hairdeform" deform --groom "$in/groom.bgeo.sc" --guides-rest "$in/guides_rest.bgeo.sc" \
  --guides-anim "$in/guides_anim.\$F4.bgeo.sc" --skin-rest "$in/skin_rest.obj" \
  --skin-anim "$in/skin_anim.\$F4.bgeo.sc" --frames "1-$frames" \
  --out "$work/one/groom.\$F4.bgeo.sc" --report "$work/one/report.json" 2>/dev/null
one_wall=$(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$start" "$(now)")
last=$(printf '%04d' "$frames")
# Only the first and last frame of the single run are kept to compare the jobs' with.
find "$work/one" -name 'groom.*.bgeo.sc' ! -name groom.0001.bgeo.sc ! -name "groom.$last.bgeo.sc" -delete

conf=$(bash scripts/slurm_local.sh start "$work/slurm" 2)
eval "$conf"
runs=()
for chunk in $chunk_sizes; do
  echo "farm_bench: SLURM job, chunks of $chunk frames on 2 slots" >&2
  out="$work/slurm_chunk$chunk"
  start=$(now)
  bash jobs/hairdeform.slurm.sh --hairdeform "$hairdeform" --groom "$in/groom.bgeo.sc" \
    --guides-rest "$in/guides_rest.bgeo.sc" --guides-anim "$in/guides_anim.\$F4.bgeo.sc" \
    --skin-rest "$in/skin_rest.obj" --skin-anim "$in/skin_anim.\$F4.bgeo.sc" \
    --frames "1-$frames" --chunk-size "$chunk" --formats bgeo.sc --out-dir "$out" --wait >/dev/null
  wall=$(python3 -c "import sys; print(float(sys.argv[2]) - float(sys.argv[1]))" "$start" "$(now)")
  for f in 0001 "$last"; do
    cmp -s "$work/one/groom.$f.bgeo.sc" "$out/groom.$f.bgeo.sc" ||
      { echo "farm_bench: frame $f of the chunk-$chunk job differs from the single run" >&2; exit 1; }
  done
  runs+=("$chunk" "$wall" "$out")
  find "$out" -name 'groom.*.bgeo.sc' -delete
done
bash scripts/slurm_local.sh stop "$work/slurm"

python3 - "$json_out" "$curves" "$frames" "$one_wall" "$work/one/report.json" "${runs[@]}" <<'PY'
import glob, json, os, sys
out, curves, frames, one_wall, one_report = sys.argv[1:6]
one = json.load(open(one_report))
points = None
farm = {"curves": int(curves), "frames": int(frames), "slots": 2,
        "one_process": {"wall_s": round(float(one_wall), 2), "startup_s": round(one["startup_s"], 2),
                        "read_bytes": one["read_bytes"]}}
rest = sys.argv[6:]
for i in range(0, len(rest), 3):
    chunk, wall, job = int(rest[i]), float(rest[i + 1]), rest[i + 2]
    shot = json.load(open(os.path.join(job, "shot.json")))
    check = json.load(open(os.path.join(job, "check.json")))
    capture = json.load(open(os.path.join(job, "slurm", "capture.json")))  # a fresh cache: it ran
    startups = [c["startup_s"] for c in shot["chunk_runs"]]
    read = shot["read_bytes"] + check["read_bytes"] + capture["read_bytes"]
    farm["slurm_chunk%d" % chunk] = {
        "wall_s": round(wall, 2), "chunks": len(startups),
        "prepare_s": round(check["seconds"] + capture["seconds"], 2),
        "chunk_startup_s": {"mean": round(sum(startups) / len(startups), 2),
                            "min": round(min(startups), 2), "max": round(max(startups), 2)},
        "chunk_seconds": round(shot["chunk_seconds"], 2),
        "read_bytes": read, "read_bytes_vs_one_process": round(read / one["read_bytes"], 3),
        "wall_vs_one_process": round(wall / float(one_wall), 3)}
text = json.dumps({"farm": farm}, indent=2)
print(text)
if out:
    with open(out, "w") as f:
        f.write(text + "\n")
PY
