#!/usr/bin/python3
"""How often random search meets the margins of tests/pagmo_backend_test.cc.

Each search test there compares a pagmo algorithm with random search of the
same budget on closed forms of the backstepping step (joint 2, gains k1 and k2
log-uniform in [5, high]):
  ISE_2(k1, k2) = (k1^2 + 3 k1 k2 + k2^2) / (2 k1 k2 (k1 + k2)),  peak = M22 k1 k2.
  - single objective: J = ISE_2 + w peak on [5, 5e4]^2; the test's threshold is
    the 0.5 % quantile (20th least of 4000) of the gap J_best - J* of random
    searches drawn from a SplitMix64 stream seeded 0x5eed0001;
  - Pareto: (ISE_2, peak) on [5, 500]^2; the threshold is the 99.5 % quantile
    (20th largest of 4000) of the number of non-dominated points whose ISE_2 is
    within 0.1 % of the front's, (5/4) sqrt(M22/P), stream seeded 0x5eed0002;
  - the feasibility rule (PagmoTune.FeasibilityRule...): least ISE_2 on [5, 500]^2
    with M22 k1 k2 <= M22 60^2 (optimum k1 = k2 = 60); the threshold is the 0.5 %
    quantile of the gap of the best feasible point, stream seeded 0x5eed0003;
  - gaco's own constraints (PagmoTune.GacoConstrained...): k1 in [5, 100], the
    optimum the bound k1 = 30; a search passes if its best feasible k1 is within
    5e-5 of it.

This script (1) draws the tests' own stream and prints the thresholds the tests
compute (they print them too), then (2) draws SEARCHES other random searches of
each budget (NumPy's default generator, seed 2024) and prints the fraction that
meets the threshold: the probability that "random search" in place of the
algorithm passes the test. For the constrained test the probability is exact:
1 - (1 - ln(1/(1 - m))/ln(100/5))^N.

Usage: /usr/bin/python3 scripts/random_search_margins.py [SEARCHES]   (default 100000)
"""

import math
import sys

import numpy as np

M22 = 0.02934
LOW = 5.0
BASELINE_SEARCHES = 4000
RANK = BASELINE_SEARCHES // 200
VALLEY_HIGH, VALLEY_WEIGHT = 5e4, 7e-5
FRONT_HIGH, NEAR_FRONT = 500.0, 1e-3
# (test case, budget = population * (generations + 1))
SINGLE = [("sade", 8 * 41), ("de1220", 8 * 41), ("pso_gen", 8 * 81), ("gaco", 8 * 41), ("cmaes", 8 * 41),
          ("xnes", 8 * 41)]
PARETO = [("nsga2", 16 * 49), ("moead", 16 * 25), ("nspso", 16 * 37)]
MASK = (1 << 64) - 1


def splitmix_uniform(seed, count, start):
    """Draws start .. start + count - 1 of the tests' Uniform01 stream."""
    n = np.arange(start + 1, start + count + 1, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = np.uint64(seed) + n * np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return ((z >> np.uint64(11)).astype(np.float64) + 0.5) * 2.0**-53


def ise(k1, k2):
    return (k1 * k1 + 3 * k1 * k2 + k2 * k2) / (2 * k1 * k2 * (k1 + k2))


def gains(u, high):
    return LOW * np.exp(u * math.log(high / LOW))


def valley_gaps(u, budget):
    """u: (searches, budget, 2) unit values -> J_best - J* per search."""
    k1, k2 = gains(u[..., 0], VALLEY_HIGH), gains(u[..., 1], VALLEY_HIGH)
    k_star = (5.0 / (8.0 * VALLEY_WEIGHT * M22)) ** (1.0 / 3.0)
    j_star = 1.25 / k_star + VALLEY_WEIGHT * M22 * k_star**2
    return (ise(k1, k2) + VALLEY_WEIGHT * M22 * k1 * k2).min(axis=1) - j_star, j_star


def constrained_gaps(u):
    """u: (searches, budget, 2) -> least feasible ISE_2 - ISE_2* per search."""
    k1, k2 = gains(u[..., 0], FRONT_HIGH), gains(u[..., 1], FRONT_HIGH)
    value = np.where(M22 * k1 * k2 <= M22 * 60.0**2, ise(k1, k2), np.inf)
    return value.min(axis=1) - 1.25 / 60.0


def near_front_counts(u):
    """u: (searches, budget, 2) -> non-dominated points within 0.1 % of the front, per search."""
    k1, k2 = gains(u[..., 0], FRONT_HIGH), gains(u[..., 1], FRONT_HIGH)
    f1, f2 = ise(k1, k2), M22 * k1 * k2
    order = np.argsort(f1, axis=1)
    f1, f2 = np.take_along_axis(f1, order, 1), np.take_along_axis(f2, order, 1)
    before = np.minimum.accumulate(np.concatenate([np.full((f2.shape[0], 1), np.inf), f2[:, :-1]], 1), axis=1)
    nondominated = f2 < before
    near = f1 <= (1.0 + NEAR_FRONT) * 1.25 * np.sqrt(M22 / f2)
    return (nondominated & near).sum(axis=1)


def in_batches(searches, budget, rng, function, batch=2000):
    out = []
    for first in range(0, searches, batch):
        n = min(batch, searches - first)
        out.append(function(rng.random((n, budget, 2))))
    return np.concatenate(out)


def main():
    searches = int(sys.argv[1]) if len(sys.argv) > 1 else 100000
    rng = np.random.default_rng(2024)
    print(f"random searches per case: {searches}; the tests' baseline: {BASELINE_SEARCHES} searches, rank {RANK}")
    print(f"{'case':<10} {'budget':>6} {'test threshold':>16} {'random median':>14} {'random meets it':>16}")
    for name, budget in SINGLE:
        u = splitmix_uniform(0x5EED0001, BASELINE_SEARCHES * budget * 2, 0).reshape(BASELINE_SEARCHES, budget, 2)
        gaps, j_star = valley_gaps(u, budget)
        threshold = np.sort(gaps)[RANK - 1]
        other = in_batches(searches, budget, rng, lambda x: valley_gaps(x, budget)[0])
        p = np.mean(other < threshold)
        print(f"{name:<10} {budget:>6} {threshold / j_star:>14.4g}J* {np.median(other) / j_star:>12.4g}J* "
              f"{100 * p:>14.3f} %  (± {100 * 1.96 * math.sqrt(p * (1 - p) / searches):.3f})")
    for name, budget in PARETO:
        u = splitmix_uniform(0x5EED0002, BASELINE_SEARCHES * budget * 2, 0).reshape(BASELINE_SEARCHES, budget, 2)
        counts = near_front_counts(u)
        threshold = np.sort(counts)[-RANK]
        other = in_batches(searches, budget, rng, near_front_counts)
        p = np.mean(other > threshold)
        print(f"{name:<10} {budget:>6} {'> ' + str(threshold):>16} {np.median(other):>14.0f} "
              f"{100 * p:>14.3f} %  (± {100 * 1.96 * math.sqrt(p * (1 - p) / searches):.3f})")
    budget, ise_star = 8 * 41, 1.25 / 60.0
    u = splitmix_uniform(0x5EED0003, BASELINE_SEARCHES * budget * 2, 0).reshape(BASELINE_SEARCHES, budget, 2)
    threshold = np.sort(constrained_gaps(u))[RANK - 1]
    other = in_batches(searches, budget, rng, constrained_gaps)
    p = np.mean(other < threshold)
    print(f"{'cmaes rule':<10} {budget:>6} {threshold / ise_star:>11.4g}ISE* {np.median(other) / ise_star:>9.4g}ISE* "
          f"{100 * p:>14.3f} %  (± {100 * 1.96 * math.sqrt(p * (1 - p) / searches):.3f})")
    m, n = 5e-5, 10 * 21
    p = 1.0 - (1.0 - math.log(1.0 / (1.0 - m)) / math.log(100.0 / 5.0)) ** n
    print(f"{'gaco bound':<10} {n:>6} {'within ' + str(m):>16} {'':>14} {100 * p:>14.3f} %  (exact)")


if __name__ == "__main__":
    main()
