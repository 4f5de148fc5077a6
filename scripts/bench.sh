#!/usr/bin/env bash
# Builds the benchmarks (Release) and prints the deformer's figures on the generated 150,000 x 32
# groom with 1,000 guides: capture time, per-frame deform time per mode, velocity, points per
# second, peak memory, and a stream copy of the same bytes as the hardware floor; the node's
# cook as the command line runs it, each writer with its floors (memcpy, blosc, a plain file
# write of the same bytes), and the whole `hairdeform deform` frame at 150,000 and 1,000,000
# curves (bench/frame_bench.py).
# Usage: scripts/bench.sh [--json FILE] [--threads N]
set -euo pipefail
cd "$(dirname "$0")/.."
json_out=""
threads=""
while [ $# -gt 0 ]; do
  case "$1" in
    --json) json_out="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    *) echo "usage: scripts/bench.sh [--json FILE] [--threads N]" >&2; exit 2 ;;
  esac
done
bash scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DHAIR_BUILD_TESTS=OFF -DHAIR_BUILD_PYTHON=OFF >/dev/null
cmake --build build/release --target deform_bench >/dev/null
raw=$(mktemp)
trap 'rm -f "$raw"' EXIT
taskset_cores=""
cmd=(build/release/bench/deform_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
     --benchmark_format=json --benchmark_out="$raw" --benchmark_out_format=json)
if [ -n "$threads" ]; then
  taskset_cores=$(seq -s, 0 $((threads - 1)))
  cmd=(taskset -c "$taskset_cores" "${cmd[@]}")
fi
"${cmd[@]}" >/dev/null

# The Python module and the Blender add-on on the same scene, against cook_frame in the same
# position-independent build the module needs (bench/python_bench.py, bench/blender_bench.py).
cmake -S . -B build/release-python -G Ninja -DCMAKE_BUILD_TYPE=Release -DHAIR_BUILD_TESTS=OFF \
  -DHAIR_BUILD_PYTHON=ON >/dev/null
cmake --build build/release-python --target deform_bench hairdeform_python >/dev/null
scene=$(mktemp -d)
raw_py=$(mktemp)
trap 'rm -rf "$raw" "$raw_py"* "$scene"' EXIT
prefix=()
[ -n "$threads" ] && prefix=(taskset -c "$taskset_cores")
# The shared machine's speed drifts by tens of percent between runs: the C++ cook_frame and the
# module's cook are timed alternately, three rounds, and the fastest of each compared.
HAIR_BENCH_WRITE_SCENE="$scene" build/release-python/bench/deform_bench --benchmark_filter=BM_PeakMemory >/dev/null
py_rounds=()
for round in 1 2 3; do
  "${prefix[@]}" build/release-python/bench/deform_bench --benchmark_filter=BM_CookFrame \
    --benchmark_repetitions=3 --benchmark_report_aggregates_only=true --benchmark_format=json \
    --benchmark_out="$raw_py.$round" --benchmark_out_format=json >/dev/null
  py_rounds+=("$(PYTHONPATH=build/release-python/python "${prefix[@]}" .venv/bin/python bench/python_bench.py "$scene")")
done
py_json=$(printf '%s\n' "${py_rounds[@]}" | python3 -c "
import json, sys
rounds = [json.loads(l) for l in sys.stdin if l.strip()]
print(json.dumps({k: min(r[k] for r in rounds) for k in ('cook_ms', 'cook_into_ms')}))")
blender_json=$(PYTHONPATH=build/release-python/python:blender "${prefix[@]}" .venv/bin/python \
  bench/blender_bench.py "$scene" | tail -n 1)

# The whole frame of `hairdeform deform` (skin, v / accel, one .bgeo.sc out, --report) at
# 150,000 curves and, for the scale block, 1,000,000 (bench/frame_bench.py).
cmake --build build/release --target hairdeform >/dev/null
frame_json=$("${prefix[@]}" python3 bench/frame_bench.py build/release/apps/hairdeform \
  --curves 150000 1000000 --frames 6 | tail -n 1)

python3 - "$raw" "$json_out" "$(nproc)" "${threads:-$(nproc)}" "$raw_py" "$py_json" "$blender_json" \
  "$frame_json" <<'PY'
import json, sys
raw, out, cores, threads = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
raw_py, py, blender = sys.argv[5], json.loads(sys.argv[6]), json.loads(sys.argv[7])
frames = json.loads(sys.argv[8])
data = json.load(open(raw))
med = {b["run_name"]: b for b in data["benchmarks"] if b.get("aggregate_name") == "median"}
def ms(name):
    b = med[name]
    scale = {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]
    return b["real_time"] * scale
find = lambda prefix: next(k for k in med if k.startswith(prefix))
deform = {m: ms(find(f"BM_Deform/mode:{i}")) for i, m in enumerate(["translate", "swing_pinned", "swing_slide"])}
cap = med[find("BM_Capture")]
stream = ms(find("BM_StreamCopy"))
velocity = ms(find("BM_Velocity"))
peak = max(b.get("peak_rss_mb", 0) for b in data["benchmarks"])
result = {
    "curves": int(cap["curves"]), "points": int(cap["points"]), "guides": int(cap["guides"]),
    "threads": threads, "capture_s": ms(find("BM_Capture")) / 1e3, "deform_ms": deform,
    "velocity_ms": velocity, "stream_ms": stream, "peak_rss_mb": peak,
    "motion_writes_ms": ms(find("BM_MotionWrites")),
    "swing_slide_with_stats_ms": ms(find("BM_DeformWithStats")),
    "twisted_ms": ms(find("BM_DeformTwisted")),
    "blend_kernel": data["context"].get("blend_kernel", "unknown"),
    "cook_frame_ms": ms(find("BM_CookFrame")),
    "kernel_skin_velocity_ms": ms(find("BM_KernelSkinVelocity")),
    "cook_ms": ms(find("BM_Cook/")),
}
result["cook_over_kernel"] = result["cook_ms"] / result["kernel_skin_velocity_ms"]
# Writers: file bytes / seconds, and the floors on the same bytes.
counters = lambda prefix: med[find(prefix)]
write = {}
for fmt in ("bgeo_sc", "vtp", "usda"):
    b = counters(f"BM_Write/{fmt}")
    write[fmt] = {"write_ms": ms(find(f"BM_Write/{fmt}")), "bytes": int(b["bytes"]),
                  "write_mb_s": b["write_mb_s"]}
floor_blosc_ms = ms(find("BM_WriteFloorBlosc"))
floor_file_ms = ms(find("BM_WriteFloorFile"))
result["write"] = write
result["write_floor"] = {
    "memcpy_mb_s": counters("BM_WriteFloorMemcpy")["mb_s"],
    "blosc_ms": floor_blosc_ms,
    "file_ms": floor_file_ms,
    "file_mb_s": counters("BM_WriteFloorFile")["mb_s"],
}
result["bgeo_sc_over_floor"] = write["bgeo_sc"]["write_ms"] / (floor_blosc_ms + floor_file_ms)
result["frame"] = frames[0]
result["frame_ms"] = frames[0]["frame_ms"]
result["setup_s"] = frames[0]["setup_s"]
result["setup_over_capture"] = frames[0]["setup_s"] / result["capture_s"]
if len(frames) > 1:
    big = frames[1]
    result["scale"] = big
    result["scale"]["cook_per_point_ratio"] = (big["cook_ms"] / big["points"]) / (frames[0]["cook_ms"] / frames[0]["points"])
    result["scale"]["write_per_point_ratio"] = (big["write_ms"] / big["points"]) / (frames[0]["write_ms"] / frames[0]["points"])
    result["scale"]["setup_per_curve_ratio"] = (big["setup_s"] / big["curves"]) / (frames[0]["setup_s"] / frames[0]["curves"])
def pic_cook_ms(path):
    b = next(b for b in json.load(open(path))["benchmarks"]
             if b.get("aggregate_name") == "median" and b["run_name"].startswith("BM_CookFrame"))
    return b["real_time"] * {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]
result["cook_frame_pic_ms"] = min(pic_cook_ms(f"{raw_py}.{r}") for r in (1, 2, 3))
result["python_cook_ms"] = py["cook_ms"]
result["python_cook_into_ms"] = py["cook_into_ms"]
result["python_overhead"] = py["cook_ms"] / result["cook_frame_pic_ms"] - 1
result["blender_frame_ms"] = blender["blender_frame_ms"]
result["blender_interpolate_curves_ms"] = blender["interpolate_curves_ms"]
result["blender_still_frame_ms"] = blender["still_frame_ms"]
result["blender_cook_into_ms"] = blender["cook_into_ms"]
result["blender_write_ms"] = blender["write_ms"]
print(f"hairdeform benchmark: {result['curves']} curves, {result['points']} points, "
      f"{result['guides']} guides, K = 4, {threads} thread(s) on {cores} core(s), "
      f"{result['blend_kernel']} blend; medians of 5")
print(f"  capture            {result['capture_s']*1e3:9.1f} ms")
for m, t in deform.items():
    print(f"  deform {m:<12}{t:9.1f} ms   {result['points']/t/1e3:7.1f} M points/s   {t/stream:5.1f} x stream copy")
print(f"  slide + statistics {result['swing_slide_with_stats_ms']:9.1f} ms   (with the segment-length figures the command line reports)")
print(f"  twisted (slide)    {result['twisted_ms']:9.1f} ms   (twist parameter: the scalar path, {result['twisted_ms']/deform['swing_slide']:4.1f} x swing_slide)")
print(f"  velocity (slide)   {velocity:9.1f} ms   {velocity/deform['swing_slide']-1:+6.0%} over swing_slide")
print(f"  guide preparation  {ms(find('BM_PrepareGuides')):9.1f} ms   (per frame, included in every deform figure)")
print(f"  guide motion       {ms(find('BM_GuideMotion')):9.1f} ms   (per frame, v / accel neighbours and angular rates, included in velocity)")
print(f"  stream copy        {stream:9.1f} ms   (memcpy of 16 bytes per point, one thread)")
print(f"  v + accel writes   {ms(find('BM_MotionWrites')):9.1f} ms   (24 bytes per point written alone, every thread, past the caches: the least velocity can add)")
print(f"  cook_frame (slide) {result['cook_frame_ms']:9.1f} ms   (the node's whole frame: guides, velocity, output 1)")
print(f"  cook_frame, PIC    {result['cook_frame_pic_ms']:9.1f} ms   (the same in the Python module's position-independent build, fastest of 3 rounds)")
print(f"  Python cook        {result['python_cook_ms']:9.1f} ms   {result['python_overhead']:+6.1%} over cook_frame (PIC; fastest of 3 alternating rounds each)")
print(f"  Python cook_into   {result['python_cook_into_ms']:9.1f} ms   (straight into a caller's float32 array: no output 1)")
print(f"  Blender frame      {result['blender_frame_ms']:9.1f} ms   (frame_set: guides read, cook_into, groom written, modifier)")
print(f"    of which cook    {result['blender_cook_into_ms']:9.1f} ms   and the attribute's foreach_set {result['blender_write_ms']:.1f} ms (timed alone)")
print(f"  Interpolate Curves {result['blender_interpolate_curves_ms']:9.1f} ms   (Blender's node, 4 neighbours, the same curves; frame_set)")
print(f"  Blender still      {result['blender_still_frame_ms']:9.1f} ms   (frame_set moving the guides alone)")
print(f"  kernel, skin + v   {result['kernel_skin_velocity_ms']:9.1f} ms   (guides, motion, skin roots, deform_groom with v / accel)")
print(f"  cook (CLI's)       {result['cook_ms']:9.1f} ms   {result['cook_over_kernel']:5.2f} x the kernel (cook_frame, output 1 with v / accel)")
for fmt, w in write.items():
    print(f"  write {fmt:<8}     {w['write_ms']:9.1f} ms   {w['write_mb_s']:7.0f} MB/s   ({w['bytes']/1e6:.0f} MB)")
print(f"  write floors       blosc {floor_blosc_ms:.1f} ms + file {floor_file_ms:.1f} ms for the .bgeo.sc bytes; memcpy {result['write_floor']['memcpy_mb_s']:.0f} MB/s; .bgeo.sc at {result['bgeo_sc_over_floor']:.2f} x the floor")
for fr in frames:
    print(f"  deform {fr['curves']:>8} curves: set-up {fr['setup_s']:.2f} s, cook {fr['cook_ms']:.0f} ms, write {fr['write_ms']:.0f} ms, "
          f"frame {fr['frame_ms']:.0f} ms ({fr['frame_over_max_cook_write']:.2f} x max(cook, write)), peak {fr['peak_rss_mb']:.0f} MB = {fr['bytes_per_point']:.0f} B/point")
print(f"  peak RSS           {peak:9.0f} MB")
if out:
    with open(out, "w") as f:
        json.dump(result, f, indent=2)
    print(f"wrote {out}")
PY
