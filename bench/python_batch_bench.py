#!/usr/bin/python3
"""Study.cost_batch from Python against the same batch through the C++
Evaluator (build/scaratune_batch_bench), on 1 and 2 threads, in one run:

    PYTHONPATH=build/python /usr/bin/python3 bench/python_batch_bench.py [--repetitions 5] [--rounds 2]

Each round runs the C++ benchmark (Google Benchmark, `repetitions` repetitions,
median) and then times cost_batch `repetitions` times per thread count
(median); the ratios compare the two within the round. The batch: 256
candidates (T_C, k1) of the paper's hybrid on the unit step
(bench/hybrid_step_batch.json), the candidates of BM_Batch256.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import time

import numpy as np

import scaratune

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def candidates():
    rows = []
    for i in range(256):
        k1 = 500.0 + 50.0 * (i // 16)
        rows.append([0.05 + 0.55 * (i % 16) / 15.0, k1, k1])
    return np.array(rows)


def cpp_medians(binary, repetitions):
    out = subprocess.run([binary, f"--benchmark_repetitions={repetitions}", "--benchmark_format=json",
                          "--benchmark_report_aggregates_only=true"],
                         check=True, capture_output=True, text=True).stdout
    medians = {}
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            threads = int(b["run_name"].split("threads:")[1].split("/")[0])
            medians[threads] = (b["real_time"] / 1e3, b["cost_sum"])  # ms -> s
    return medians


def python_median(study, batch, threads, repetitions):
    study.cost_batch(batch, threads=threads)  # warm-up
    times = []
    for _ in range(repetitions):
        t0 = time.perf_counter()
        costs = study.cost_batch(batch, threads=threads)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), sum(costs.tolist())  # in candidate order, as the C++ side


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", default=os.path.join(ROOT, "build", "scaratune_batch_bench"))
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()

    study = scaratune.load_study(os.path.join(ROOT, "bench", "hybrid_step_batch.json"))
    batch = candidates()
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print("round | threads | C++ Evaluator [ms] | Python cost_batch [ms] | Python throughput / C++")
    speedups = []
    for r in range(args.rounds):
        cpp = cpp_medians(args.binary, args.repetitions)
        py = {t: python_median(study, batch, t, args.repetitions) for t in (1, 2)}
        for t in (1, 2):
            (c_time, c_sum), (p_time, p_sum) = cpp[t], py[t]
            # The same candidates and costs (Google Benchmark prints counters to ~15 digits).
            assert math.isclose(c_sum, p_sum, rel_tol=1e-12), f"cost sums differ: C++ {c_sum!r}, Python {p_sum!r}"
            print(f"{r + 1} | {t} | {1e3 * c_time:.1f} | {1e3 * p_time:.1f} | {c_time / p_time:.3f}")
        speedups.append((cpp[1][0] / cpp[2][0], py[1][0] / py[2][0]))
    for r, (c, p) in enumerate(speedups):
        print(f"round {r + 1}: 2-thread speed-up C++ {c:.2f}, Python (GIL released) {p:.2f}, ratio {p / c:.3f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
