#!/usr/bin/env python3
"""Static cycle estimate of a benchmark's hottest loop, for comparing kernel variants on a host
whose timings are too noisy for small differences.

    python3 bench/loop_model.py BINARY FILTER SYMBOL [MIN_PERCENT] [CPU]

Samples `BINARY --benchmark_filter=FILTER` with `perf record -e cpu-clock` (3 s, with
HAIR_BENCH_CURVES=30000 unless set), finds the function whose name contains SYMBOL, takes the
smallest backward-branch loop of at least 100 instructions around its hottest instruction, keeps
the instructions of that loop that received at least MIN_PERCENT (default 0.05) of the
function's samples (the path the loop actually runs; rarely taken branches drop out), and prints
llvm-mca's estimate for them (cycles per iteration and pressure per pipe) for CPU (default
znver3). Needs perf, objdump's disassembly through perf annotate, and llvm-mca.

The estimate is a model: it ignores cache misses and mispredicted branches. Use it next to
interleaved timings, not instead of them.
"""
import os
import re
import subprocess
import sys
import tempfile


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    binary, bench_filter, symbol = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    min_percent = float(sys.argv[4]) if len(sys.argv) > 4 else 0.05
    cpu = sys.argv[5] if len(sys.argv) > 5 else "znver3"
    env = dict(os.environ)
    env.setdefault("HAIR_BENCH_CURVES", "30000")
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "perf.data")
        subprocess.run(["perf", "record", "-q", "-e", "cpu-clock", "-o", data, binary,
                        f"--benchmark_filter={bench_filter}", "--benchmark_min_time=3"],
                       cwd=tmp, env=env, capture_output=True, check=True)
        report = subprocess.run(["perf", "report", "-i", data, "--no-children", "--sort", "symbol", "-g", "none"],
                                capture_output=True, text=True, check=True).stdout
        name = None
        for line in report.splitlines():
            if symbol in line and not line.startswith("#"):
                name = re.sub(r"^\s*[0-9.]+%\s+\[\.\]\s+", "", line).split("  ")[0].rstrip()
                break
        if name is None:
            sys.exit(f"loop_model: no samples in a function named like '{symbol}'")
        annotated = subprocess.run(["perf", "annotate", "-i", data, "--stdio", "-s", name],
                                   capture_output=True, text=True, check=True).stdout
        percent, text = {}, {}
        for line in annotated.splitlines():
            m = re.match(r"\s+([0-9.]+)\s+:\s+([0-9a-f]+):\s+(.*)", line)
            if m:
                address = int(m.group(2), 16)
                percent[address] = float(m.group(1))
                text[address] = re.sub(r"<[^>]*>|#.*", "", m.group(3)).strip()
        addresses = sorted(text)
        hottest = max(percent, key=percent.get)
        loops = []
        for a in addresses:
            m = re.match(r"j\w+\s+([0-9a-f]+)", text[a])
            if m:
                start = int(m.group(1), 16)
                if start < a and start <= hottest <= a:
                    size = sum(1 for x in addresses if start <= x <= a)
                    if size >= 100:
                        loops.append((size, start, a))
        if not loops:
            sys.exit("loop_model: no loop of 100 or more instructions around the hottest instruction")
        size, start, end = min(loops)
        body = [text[a] for a in addresses
                if start <= a <= end and percent[a] >= min_percent and not text[a].startswith(("j", "nop"))]
        share = sum(percent[a] for a in addresses if start <= a <= end)
        print(f"{name}\nloop {start:#x}-{end:#x}: {size} instructions, {len(body)} with samples, "
              f"{share:.1f} % of the function's samples")
        source = os.path.join(tmp, "loop.s")
        with open(source, "w") as f:
            f.write("\n".join(body) + "\n")
        model = subprocess.run(["llvm-mca", f"-mcpu={cpu}", "-iterations=200", source],
                               capture_output=True, text=True, check=True).stdout.splitlines()
        cycles = next(int(line.split()[-1]) for line in model if line.startswith("Total Cycles:"))
        print(f"llvm-mca -mcpu={cpu}: {cycles / 200:.1f} cycles per iteration")
        for i, line in enumerate(model):
            if line.startswith("Resources:"):
                print("\n".join(model[i:i + 25]))
            if line.startswith("Resource pressure per iteration:"):
                print("\n".join(model[i:i + 3]))
                break


if __name__ == "__main__":
    main()
