#!/usr/bin/python3
"""Tune a study with scipy.optimize.minimize through Study.cost, and compare
with `scaratune tune` on the same study at the same evaluation budget.

    PYTHONPATH=build/python /usr/bin/python3 examples/scipy_tune.py \
        [studies/tuning/hybrid_step_torque_limit_nlopt.json] [--method Powell] [--cli build/scaratune]

SciPy works on the unit cube, like scaratune's NLopt backend: a parameter with
"scale": "log" maps u in [0, 1] to lower * (upper / lower)**u, a linear one to
lower + u * (upper - lower). The budget is the study's own (main phase plus
local polish); the SciPy run is scored by the best feasible cost among its
first `budget` evaluations (SciPy may overrun maxfev by a few).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.optimize

import scaratune


def unit_cube_map(spec):
    """u -> parameter values, and the study's initial point in u."""
    params = spec["tuning"]["parameters"]
    log = np.array([p.get("scale", "linear") == "log" for p in params])
    lower = np.array([p["lower"] for p in params], dtype=float)
    upper = np.array([p["upper"] for p in params], dtype=float)

    def to_values(u):
        u = np.clip(u, 0.0, 1.0)
        lin = lower + u * (upper - lower)
        with np.errstate(divide="ignore", invalid="ignore"):
            lg = lower * np.power(upper / lower, u)
        return np.where(log, lg, lin)

    def to_unit(x):
        with np.errstate(divide="ignore", invalid="ignore"):
            lg = np.log(x / lower) / np.log(upper / lower)
        return np.where(log, lg, (x - lower) / (upper - lower))

    return to_values, to_unit


def budget_of(spec):
    optimizer = spec["tuning"].get("optimizer", {})
    local = optimizer.get("local") or {}
    return int(optimizer.get("max_evaluations", 500)) + int(local.get("max_evaluations", 0))


def run_cli(cli, spec_path):
    """`scaratune tune`: its result.json, or Study.tune() if the CLI is not there."""
    if cli and os.path.exists(cli):
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([cli, "tune", spec_path, "--out", out], check=True, stdout=subprocess.DEVNULL)
            with open(os.path.join(out, "result.json")) as f:
                return json.load(f), "scaratune tune"
    return scaratune.load_study(spec_path).tune(), "Study.tune()"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("spec", nargs="?", default="studies/tuning/hybrid_step_torque_limit_nlopt.json")
    parser.add_argument("--method", default="Powell", help="a bounded scipy.optimize.minimize method")
    parser.add_argument("--cli", default="build/scaratune")
    args = parser.parse_args()

    with open(args.spec) as f:
        spec = json.load(f)
    study = scaratune.load_study(args.spec)
    to_values, to_unit = unit_cube_map(spec)
    budget = budget_of(spec)

    history = []  # (cost, u) of every SciPy evaluation, in order

    def objective(u):
        c = study.cost(to_values(u))
        history.append((c, np.array(u)))
        return c

    # The study's own gains are the start, as for `scaratune tune` (its baseline).
    start = np.asarray(study.initial_values)
    baseline = study.evaluate(start)
    u0 = np.clip(to_unit(start), 0.0, 1.0)
    t0 = time.perf_counter()
    scipy.optimize.minimize(objective, u0, method=args.method, bounds=[(0.0, 1.0)] * len(u0),
                            options={"maxfev": budget})
    scipy_time = time.perf_counter() - t0

    # Best feasible among the first `budget` evaluations (by cost; feasibility from evaluate).
    best = None
    for c, u in sorted(history[:budget], key=lambda h: h[0]):
        r = study.evaluate(to_values(u))
        if r["feasible"]:
            best = r
            break
    t0 = time.perf_counter()
    cli_result, cli_name = run_cli(args.cli, args.spec)
    cli_time = time.perf_counter() - t0

    print(f"study {study.name}: {len(u0)} parameters, budget {budget} evaluations")
    print(f"baseline (the study's gains): cost {baseline['cost']:.6g}, feasible {baseline['feasible']}")
    print(f"{cli_name}: best cost {cli_result['best']['cost']:.6g} (feasible {cli_result['best']['feasible']}) "
          f"in {cli_result['evaluations']} evaluations, {cli_time:.1f} s")
    if best is None:
        print(f"scipy.optimize.minimize ({args.method}): no feasible point in {min(len(history), budget)} evaluations")
        return 1
    ratio = best["cost"] / cli_result["best"]["cost"]
    print(f"scipy.optimize.minimize ({args.method}): best feasible cost {best['cost']:.6g} in "
          f"{min(len(history), budget)} of {len(history)} evaluations, {scipy_time:.1f} s; "
          f"{ratio:.4f} x the CLI's ({'within' if ratio <= 1.01 else 'not within'} 1 %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
