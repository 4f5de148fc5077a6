"""The whole frame of `hairdeform deform` as a user runs it: the demo's inputs (skin, guides with
v and accel), one .bgeo.sc output per frame into a fresh folder, `--report`. For each groom
size: set-up (start to the first frame: reading, capture, binding, skin binding), the steady
state's cook, write and wall time per frame (medians over the frames after the first), peak
RSS of the process (wait4) and bytes per groom point.

Usage: frame_bench.py HAIRDEFORM [--curves N ...] [--frames F] [--json FILE]
(scripts/bench.sh runs it at 150,000 and 1,000,000 curves.)
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import tempfile
import time


def run_measured(cmd):
    """Runs cmd; returns (seconds, peak RSS in bytes) of that process alone."""
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    seconds = time.perf_counter() - start
    err = proc.stderr.read().decode(errors="replace")
    proc.stderr.close()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit("frame_bench: %s failed: %s" % (cmd[1], err.strip()[-500:]))
    return seconds, usage.ru_maxrss * 1024


def one_size(hairdeform, curves, frames, work):
    inputs = os.path.join(work, "demo_%d" % curves)
    subprocess.run([hairdeform, "demo", "--inputs-only", "--curves", str(curves), "--frames",
                    str(frames), "--out", inputs], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    i = os.path.join(inputs, "inputs")
    out = os.path.join(work, "out_%d" % curves)
    report_path = os.path.join(work, "report_%d.json" % curves)
    seconds, peak = run_measured([
        hairdeform, "deform", "--groom", os.path.join(i, "groom.bgeo.sc"),
        "--guides-rest", os.path.join(i, "guides_rest.bgeo.sc"),
        "--guides-anim", os.path.join(i, "guides_anim.$F4.bgeo.sc"),
        "--skin-rest", os.path.join(i, "skin_rest.obj"),
        "--skin-anim", os.path.join(i, "skin_anim.$F4.bgeo.sc"),
        "--frames", "1-%d" % frames, "--out", os.path.join(out, "groom.$F4.bgeo.sc"),
        "--report", report_path])
    with open(report_path) as f:
        report = json.load(f)
    written = sum(os.path.getsize(os.path.join(out, n)) for n in os.listdir(out))
    shutil.rmtree(inputs)
    shutil.rmtree(out)
    steady = report["frames"][1:]
    median = lambda key: statistics.median(fr[key] for fr in steady) * 1e3
    cook = statistics.median((fr["deform_s"] + fr["velocity_s"]) for fr in steady) * 1e3
    points = report["groom"]["points"]
    return {
        "curves": curves,
        "points": points,
        "frames": frames,
        "setup_s": report["startup_s"],
        "capture_s": report["capture"]["seconds"],
        "read_ms": median("read_s"),
        "cook_ms": cook,
        "write_ms": median("write_s"),
        "frame_ms": median("wall_s"),
        "frame_over_max_cook_write": median("wall_s") / max(cook, median("write_s")),
        "seconds": seconds,
        "peak_rss_mb": peak / 1e6,
        "bytes_per_point": peak / points,
        "written_mb_per_frame": written / frames / 1e6,
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("hairdeform")
    ap.add_argument("--curves", type=int, nargs="+", default=[150000])
    ap.add_argument("--frames", type=int, default=6)
    ap.add_argument("--json")
    args = ap.parse_args()
    work = tempfile.mkdtemp(prefix="hairdeform_frame_bench_")
    try:
        results = [one_size(args.hairdeform, c, args.frames, work) for c in args.curves]
    finally:
        shutil.rmtree(work, ignore_errors=True)
    text = json.dumps(results)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    main()
