#!/usr/bin/env bash
# Builds the readers' libFuzzer targets (clang, AddressSanitizer + UBSan: tests/fuzz) into
# build/fuzz and runs them: each first replays its regression corpus (tests/fuzz/corpus/<reader>/,
# every input that ever crashed a reader, kept with its fix), then fuzzes from the seeds
# (fuzz_seeds: data/ and files hairdeform writes) and its working corpus (build/fuzz/corpus/).
# A crash, sanitizer report, leak, timeout (10 s) or out-of-memory (2 GB) stops the target with
# status 1 and leaves the input in build/fuzz/artifacts/<reader>/: add it to the regression
# corpus with the fix.
#
# Usage: scripts/fuzz.sh [--seconds N | --minutes N] [--targets "geo usda ..."] [--replay-only]
#                        [--build-only] [--json FILE]
# Default: 60 seconds per target, every target. Prints per target the executions, executions per
# second and coverage (edges) reached; --json writes them.
set -euo pipefail
cd "$(dirname "$0")/.."
all_targets="geo bgeo bgeo_sc usda obj tfx tfxmesh hair pc2 params"
seconds=60 targets="$all_targets" replay_only=0 build_only=0 json_out=""
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --minutes) seconds=$(($2 * 60)); shift 2 ;;
    --targets) targets="$2"; shift 2 ;;
    --replay-only) replay_only=1; shift ;;
    --build-only) build_only=1; shift ;;
    --json) json_out="$2"; shift 2 ;;
    *) echo "usage: scripts/fuzz.sh [--seconds N | --minutes N] [--targets LIST] [--replay-only] [--build-only] [--json FILE]" >&2
       exit 2 ;;
  esac
done
for t in $targets; do
  [[ " $all_targets " == *" $t "* ]] || { echo "fuzz: unknown target '$t' (one of: $all_targets)" >&2; exit 2; }
done

bash scripts/setup.sh
build=build/fuzz
if [ ! -f "$build/build.ninja" ]; then
  # -O1 with line tables: what libFuzzer builds usually use, and half the compile time of -O2.
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=None \
    -DCMAKE_CXX_FLAGS="-O1 -gline-tables-only" -DCMAKE_C_FLAGS="-O1 -gline-tables-only" \
    -DHAIR_BUILD_FUZZ=ON -DHAIR_WITH_VTK=OFF -DHAIR_WITH_OPENEXR=OFF -DHAIR_BUILD_VIEWER=OFF \
    -DHAIR_BUILD_APPS=OFF -DHAIR_BUILD_TESTS=OFF -DHAIR_BUILD_BENCH=OFF -DHAIR_BUILD_PYTHON=OFF >/dev/null
fi
cmake --build "$build" >/dev/null
seeds="$build/seeds"
if [ ! -d "$seeds" ] || [ "$build/tests/fuzz/fuzz_seeds" -nt "$seeds" ]; then
  rm -rf "$seeds"
  "$build/tests/fuzz/fuzz_seeds" data "$seeds" >/dev/null
fi
[ "$build_only" -eq 1 ] && exit 0

export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
results=()
status=0
for t in $targets; do
  bin="$build/tests/fuzz/fuzz_$t"
  regression="tests/fuzz/corpus/$t"
  artifacts="$build/artifacts/$t"
  mkdir -p "$artifacts" "$build/corpus/$t"
  log="$build/fuzz_$t.log"
  # Replay: every committed input once (files given one by one run exactly once each).
  if [ -d "$regression" ] && [ -n "$(ls -A "$regression")" ]; then
    if ! "$bin" -rss_limit_mb=2048 -timeout=10 "$regression"/* > "$log.replay" 2>&1; then
      tail -n 30 "$log.replay" >&2
      echo "fuzz: $t: an input of the regression corpus fails again ($log.replay)" >&2
      status=1
      continue
    fi
  fi
  [ "$replay_only" -eq 1 ] && continue
  if ! "$bin" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=100000 \
      -print_final_stats=1 -artifact_prefix="$artifacts/" "$build/corpus/$t" "$seeds/$t" \
      > "$log" 2>&1; then
    tail -n 40 "$log" >&2
    echo "fuzz: $t: found a failing input, in $artifacts/ (log $log)" >&2
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  speed=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  edges=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | grep -o '[0-9]*' || echo 0)
  printf 'fuzz: %-8s %9s runs  %6s/s  %5s edges\n' "$t" "$runs" "$speed" "$edges"
  results+=("$t" "$runs" "$speed" "$edges")
done
if [ -n "$json_out" ]; then
  python3 - "$json_out" "$seconds" "${results[@]}" <<'PY'
import json, sys
out, seconds, rest = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
targets = {rest[i]: {"runs": int(rest[i + 1]), "exec_per_s": int(rest[i + 2]),
                     "edges": int(rest[i + 3])} for i in range(0, len(rest), 4)}
json.dump({"seconds_per_target": seconds, "targets": targets}, open(out, "w"), indent=2)
PY
fi
exit "$status"
