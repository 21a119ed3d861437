#!/usr/bin/python3
"""Scaling model of a study under mpirun (docs/how-to/cluster.md).

A batch of R runs (population x scenarios, or samples x runs) on P ranks x t
threads (W = P t workers), cut into chunks of c = clamp(R / (4 P), 1, 8) runs:

    T_batch = R s1 + max(R tau / W + T_tail, R s0)    T_tail = ceil(c / t) tau + (tau_max - tau)

tau: mean wall time of one run on one thread; tau_max: the slowest run (the one
that can finish last); s1: rank 0's serial time per run outside the executor
(the search, the cost reduction, the journal line), which no worker overlaps;
s0: rank 0's time per run inside the executor (encoding the request, decoding
the record, the MPI calls), overlapped with the workers, which caps the job at
1 / s0 runs per second whatever W is. Efficiency = (R tau / W) / T_batch. The
inputs come from scaratune_evaluator_bench (BM_CandidateSpread: tau, tau_max)
and from bench/mpi_scaling's -np 2 run (s1 = (tune wall time - executor wall
time) / runs; s0 = MPI time / runs plus the JSON work).

usage: bench/scaling_model.py TAU_MS TAU_MAX_MS S1_US S0_US [S1_ROBUSTNESS_US]
(the last: s1 of a robustness run, whose coordinator does less per run; default S1_US)
"""
import math
import sys


def batch_time(runs, ranks, threads, tau, tau_max, s1, s0):
    workers = ranks * threads
    chunk = min(max(runs // (4 * ranks), 1), 8)
    tail = math.ceil(chunk / threads) * tau + (tau_max - tau)
    compute = runs * tau / workers
    return runs * s1 + max(compute + tail, runs * s0), compute


def main():
    if len(sys.argv) not in (5, 6):
        sys.exit(__doc__)
    tau, tau_max = float(sys.argv[1]) * 1e-3, float(sys.argv[2]) * 1e-3
    s1, s0 = float(sys.argv[3]) * 1e-6, float(sys.argv[4]) * 1e-6
    s1_mc = float(sys.argv[5]) * 1e-6 if len(sys.argv) == 6 else s1
    print(f"inputs: tau = {tau * 1e3:.3g} ms, tau_max = {tau_max * 1e3:.3g} ms, s1 = {s1 * 1e6:.3g} us, "
          f"s0 = {s0 * 1e6:.3g} us per run, s1 of robustness = {s1_mc * 1e6:.3g} us\n")
    print("| batch | runs per batch | ranks x threads | batch time [ms] | efficiency | speed-up over 1 thread |")
    print("|---|---|---|---|---|---|")
    for n in (256, 1024, 4096):
        for ranks in (16, 64, 256):
            t, compute = batch_time(n, ranks, 16, tau, tau_max, s1, s0)
            print(f"| population {n} | {n} | {ranks} x 16 | {t * 1e3:.1f} | {100 * compute / t:.1f} % | {n * tau / t:.0f} |")
    # robustness: batches of max(64, 16 W) whole samples (one run per sample here)
    samples = 10000
    for ranks in (16, 64, 256):
        per_batch = max(64, 16 * ranks * 16)
        total = compute_total = 0.0
        for first in range(0, samples, per_batch):
            t, compute = batch_time(min(per_batch, samples - first), ranks, 16, tau, tau_max, s1_mc, s0)
            total += t
            compute_total += compute
        print(f"| Monte Carlo 10^4 samples | {min(per_batch, samples)} | {ranks} x 16 | {total * 1e3:.1f} (all batches) | "
              f"{100 * compute_total / total:.1f} % | {samples * tau / total:.0f} |")
    for label, serial in (("a population study", s1), ("a robustness run", s1_mc)):
        print(f"\nrank 0 caps {label} at 1 / (s1 + s0) = {1 / (serial + s0):.3g} runs/s, "
              f"i.e. {tau / (serial + s0):.1f} busy workers at tau: more ranks do not pay.")


if __name__ == "__main__":
    main()
