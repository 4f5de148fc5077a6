"""The timing both Python benchmarks use: warm once, then the median over rounds of the mean
milliseconds per call of `step` (python_bench.py, blender_bench.py)."""

import statistics
import time


def median_ms(step, calls=10, rounds=5):
    step()  # warm: first-call allocations
    means = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(calls):
            step()
        means.append((time.perf_counter() - start) / calls * 1e3)
    return statistics.median(means)
