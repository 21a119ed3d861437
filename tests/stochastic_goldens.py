#!/usr/bin/python3
"""The stochastic streams of scaratune computed independently of its C++ code.

Written from the documented definitions (include/scaratune/model/sensor.h,
include/scaratune/uncertainty/uncertainty.h), in plain Python integers, and for
Sobol' from Joe & Kuo's direction numbers as SciPy ships them
(scipy/stats/_sobol_direction_numbers.npz, new-joe-kuo-6.21201: primitive
polynomials and initial direction numbers m_k), expanded here by the
Bratley-Fox recurrence and checked against SciPy's own unscrambled Sobol'
points before use:

  - SplitMix64's finaliser, CounterHash(seed, a, b, c, d), UnitFromHash and the
    Box-Muller normal NormalFromHashes of a few counters;
  - the sensor's noise stream: sample instants 0..4, channels 0..3 of one
    (seed, sample index, scenario index);
  - the unit points of one plan per sampling method (random, LHS, Sobol'), and
    the Sobol' direction numbers v_1..v_32 of every dimension the code has (33).

With --check it also reads the pinned robustness study
(data/regression/robustness/noisy_study.json and its samples.csv) and checks
the sampled parameter columns: Sobol' points of the study's seed mapped by
SciPy's truncated normal and by the uniform's min + u (max - min).

The goldens file data/regression/stochastic/streams.json holds these values;
tests/uncertainty_test.cc and tests/sensor_test.cc compare the code with it,
and this script with --check compares itself with it (ctest
stochastic_goldens.check), so the file is anchored on both sides.

Usage: /usr/bin/python3 tests/stochastic_goldens.py --write FILE | --check FILE
"""

import json
import math
import os
import sys

import numpy as np
import scipy.stats
from scipy.stats import qmc

MASK = (1 << 64) - 1
# The plans' stream tags (uncertainty.h: "so that the plans' hashes never coincide").
RAND, PERM, JITT, SHFT = 0x52414E44, 0x5045524D, 0x4A495454, 0x53484654
SOBOL_DIMENSIONS = 33


def splitmix64(z):
    z = (z + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def counter_hash(seed, a, b=0, c=0, d=0):
    h = splitmix64(seed)
    for x in (a, b, c, d):
        h = splitmix64(h ^ x)
    return h


def unit_from_hash(h):
    return ((h >> 11) + 0.5) * 2.0**-53


def normal_from_hashes(h1, h2):
    u1, u2 = unit_from_hash(h1), unit_from_hash(h2)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * 3.141592653589793 * u2)


def sensor_noise(seed, sample, scenario, k, channel):
    base = counter_hash(seed, sample, scenario, k, channel)
    return normal_from_hashes(splitmix64(base), splitmix64(base ^ 0x5BD1E9955BD1E995))


def below(h, n):
    return (h * n) >> 64


def random_points(n, d, seed):
    return [[unit_from_hash(counter_hash(seed, RAND, i, k)) for k in range(d)] for i in range(n)]


def lhs_points(n, d, seed):
    u = [[0.0] * d for _ in range(n)]
    for k in range(d):
        perm = list(range(n))
        for m in range(n, 1, -1):  # Fisher-Yates from the top
            j = below(counter_hash(seed, PERM, k, m), m)
            perm[m - 1], perm[j] = perm[j], perm[m - 1]
        for i in range(n):
            u[i][k] = (perm[i] + unit_from_hash(counter_hash(seed, JITT, i, k))) / n
    return u


def joe_kuo_directions():
    """v[dim][k] = m_k 2^(32-k) (k = 1..32) from SciPy's copy of Joe & Kuo's table."""
    table = np.load(os.path.join(os.path.dirname(scipy.stats.__file__), "_sobol_direction_numbers.npz"))
    poly, vinit = table["poly"], table["vinit"]
    out = [[1 << (31 - k) for k in range(32)]]  # dimension 0: van der Corput
    for dim in range(1, SOBOL_DIMENSIONS):
        p = int(poly[dim])
        s = p.bit_length() - 1  # degree
        a = (p >> 1) & ((1 << (s - 1)) - 1)  # inner coefficients
        m = [int(x) for x in vinit[dim][:s]]
        v = [0] * 32
        for k in range(min(s, 32)):
            v[k] = m[k] << (31 - k)
        for k in range(s, 32):
            v[k] = v[k - s] ^ (v[k - s] >> s)
            for i in range(1, s):
                if (a >> (s - 1 - i)) & 1:
                    v[k] ^= v[k - i]
        out.append(v)
    return out


def sobol_integer(index, v):
    x, k = 0, 0
    while index:
        if index & 1:
            x ^= v[k]
        index >>= 1
        k += 1
    return x


def check_against_scipy(directions):
    """SciPy generates in Gray-code order: its point i is ours at index i ^ (i >> 1)."""
    n = 256
    engine = qmc.Sobol(d=SOBOL_DIMENSIONS, scramble=False, bits=32)
    points = np.round(engine.random(n) * 2.0**32).astype(np.uint64)
    for i in range(n):
        g = i ^ (i >> 1)
        for dim in range(SOBOL_DIMENSIONS):
            if sobol_integer(g, directions[dim]) != int(points[i][dim]):
                raise SystemExit(f"direction numbers disagree with SciPy at point {i}, dimension {dim}")


def sobol_points(n, d, seed, directions):
    u = [[0.0] * d for _ in range(n)]
    for k in range(d):
        shift = counter_hash(seed, SHFT, k) >> 32
        for i in range(n):
            u[i][k] = ((sobol_integer(i, directions[k]) ^ shift) + 0.5) * 2.0**-32
    return u


def goldens():
    directions = joe_kuo_directions()
    check_against_scipy(directions)
    seed = 5
    counters = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [2, 3, 5, 7], [MASK, 1, 2, 3]]
    hashes = [{"counters": c, "hash": str(counter_hash(seed, *c))} for c in counters]
    for h in hashes:
        value = int(h["hash"])
        h["unit"] = unit_from_hash(value)
        h["normal"] = normal_from_hashes(value, splitmix64(value))
    noise = {"seed": 11, "sample_index": 2, "scenario_index": 1,
             "values": [[sensor_noise(11, 2, 1, k, c) for c in range(4)] for k in range(5)]}
    n, d = 8, 3
    return {
        "command": "/usr/bin/python3 tests/stochastic_goldens.py --write data/regression/stochastic/streams.json",
        "tolerance": {"rtol": 1e-14, "note": "integers exact; doubles to the last bits of log and cos"},
        "splitmix64": [{"input": str(x), "output": str(splitmix64(x))} for x in (0, 1, 0x9E3779B97F4A7C15, MASK)],
        "counter_hash": {"seed": seed, "cases": hashes},
        "sensor_noise": noise,
        "plans": {
            "samples": n, "dimensions": d, "seed": 4,
            "random": random_points(n, d, 4),
            "lhs": lhs_points(n, d, 4),
            "sobol": sobol_points(n, d, 4, directions),
        },
        "sobol_directions": [[str(x) for x in v] for v in directions],
    }


def check_pinned_samples(directions):
    """samples.csv of data/regression/robustness/: its parameter columns, independently."""
    import csv
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "regression", "robustness")
    with open(os.path.join(here, "noisy_study.json")) as f:
        block = json.load(f)["uncertainty"]
    params = block["parameters"]
    units = sobol_points(block["samples"], len(params), block["seed"], directions)
    expected = []
    for u in units:
        row = []
        for p, x in zip(params, u):
            if p["distribution"] == "uniform":
                row.append(p["min"] + x * (p["max"] - p["min"]))
            else:  # normal truncated to [lower, upper]
                a, b = (p["lower"] - p["mean"]) / p["std"], (p["upper"] - p["mean"]) / p["std"]
                row.append(float(scipy.stats.truncnorm(a, b, loc=p["mean"], scale=p["std"]).ppf(x)))
        expected.append(row)
    with open(os.path.join(here, "samples.csv")) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit("samples.csv: no rows")
    for r in rows:
        i = int(r["sample"])
        for p, want in zip(params, expected[i]):
            got = float(r[p["path"]])
            if abs(got - want) > 1e-12 * abs(want):
                raise SystemExit(f"samples.csv: sample {i} {p['path']} = {got!r}, independently {want!r}")
    return len(rows)


def same(a, b, rtol):
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k], rtol) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y, rtol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in ("--write", "--check"):
        raise SystemExit(__doc__)
    g = goldens()
    if sys.argv[1] == "--write":
        tmp = sys.argv[2] + ".tmp"
        with open(tmp, "w") as f:
            json.dump(g, f, indent=1)
            f.write("\n")
        os.replace(tmp, sys.argv[2])
        return
    with open(sys.argv[2]) as f:
        stored = json.load(f)
    stored_cmd, g_cmd = stored.pop("command", None), g.pop("command")
    if stored_cmd != g_cmd or not same(g, stored, g["tolerance"]["rtol"]):
        raise SystemExit(f"{sys.argv[2]}: differs from the independent computation (re-make: {g_cmd})")
    rows = check_pinned_samples(joe_kuo_directions())
    print(f"{sys.argv[2]}: the independent computation agrees; so do the {rows} rows of the pinned samples.csv")


if __name__ == "__main__":
    main()
