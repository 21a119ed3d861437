#!/usr/bin/python3
"""Pay-off of the cost's exact gradient (issue 16): a gradient algorithm against
LN_BOBYQA on one tuning study, same machine, back to back.

    bench/gradient_payoff.py [--build build] [--rounds 3] [--budget 1500]
                             [--algorithms LD_LBFGS,LD_SLSQP] STUDY

Each round runs, one after the other: BOBYQA at `budget` evaluations (its final
cost C and wall time W); each gradient algorithm at the same budget (its own
stopping rules may end it sooner); the same again with max_evaluations cut at
the first evaluation whose best cost is at most C (its wall time to reach C);
and with max_time W (its cost at BOBYQA's wall time). Wall times are the
results' wall_time_s. The study's own optimizer block is replaced; everything
else (threads included) is the study's.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run(build, doc, out):
    spec = out + ".json"
    with open(spec, "w") as f:
        json.dump(doc, f)
    code = subprocess.run([os.path.join(build, "scaratune"), "tune", spec, "--out", out],
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    if code not in (0, 3):  # 3: nothing feasible found, the results are written
        raise RuntimeError(f"scaratune tune {spec} exited {code}")
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)


def with_optimizer(study, optimizer):
    doc = json.loads(json.dumps(study))
    doc["tuning"]["optimizer"] = optimizer
    return doc


def best_cost(result):
    """The best feasible cost; inf if nothing feasible was found."""
    return result["best"]["cost"] if result["best"]["feasible"] else float("inf")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("study")
    parser.add_argument("--build", default="build")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--budget", type=int, default=1500)
    parser.add_argument("--algorithms", default="LD_LBFGS,LD_SLSQP")
    args = parser.parse_args()
    with open(args.study) as f:
        study = json.load(f)
    algorithms = args.algorithms.split(",")
    rows = {a: [] for a in ["LN_BOBYQA"] + algorithms}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            nlopt = {"library": "nlopt", "max_evaluations": args.budget}
            bobyqa = run(args.build, with_optimizer(study, dict(nlopt, algorithm="LN_BOBYQA")), f"{tmp}/b{r}")
            c, w = best_cost(bobyqa), bobyqa["wall_time_s"]
            rows["LN_BOBYQA"].append({"cost": c, "wall": w, "evaluations": bobyqa["evaluations"]})
            for a in algorithms:
                full = run(args.build, with_optimizer(study, dict(nlopt, algorithm=a)), f"{tmp}/{a}{r}")
                reach = next((h["evaluation"] for h in full["history"]
                              if c != float("inf") and h.get("best_cost") is not None and h["best_cost"] <= c), None)
                row = {"cost": best_cost(full), "wall": full["wall_time_s"], "evaluations": full["evaluations"],
                       "reach_evaluations": reach, "reach_wall": None}
                if reach is not None:
                    cut = run(args.build, with_optimizer(study, dict(nlopt, algorithm=a, max_evaluations=reach)),
                              f"{tmp}/{a}{r}c")
                    row["reach_wall"] = cut["wall_time_s"]
                timed = run(args.build, with_optimizer(study, dict(nlopt, algorithm=a, max_time=w)), f"{tmp}/{a}{r}t")
                row["cost_at_bobyqa_wall"] = best_cost(timed)
                rows[a].append(row)
            print(f"round {r + 1}: BOBYQA {c:.6g} in {w:.2f} s; " +
                  "; ".join(f"{a} {rows[a][-1]['cost']:.6g} in {rows[a][-1]['wall']:.2f} s, reaches BOBYQA's at "
                            f"evaluation {rows[a][-1]['reach_evaluations']} in "
                            f"{rows[a][-1]['reach_wall'] if rows[a][-1]['reach_wall'] is None else round(rows[a][-1]['reach_wall'], 2)} s"
                            for a in algorithms), flush=True)

    def span(values, fmt):
        values = [v for v in values if v is not None]
        if not values:
            return "never"
        med = statistics.median(values)
        return f"{fmt(med)} ({fmt(min(values))}–{fmt(max(values))})" if len(values) > 1 else fmt(med)

    s = lambda v: f"{v:.2f}"
    g = lambda v: f"{v:.4g}"
    print(f"\n{os.path.basename(args.study)}: median (range) of {args.rounds} rounds, load average "
          f"{os.getloadavg()[0]:.2f} at the end")
    print("| method | final cost | evaluations | wall [s] | wall to BOBYQA's final cost [s] | cost at BOBYQA's wall time |")
    print("|---|---|---|---|---|---|")
    b = rows["LN_BOBYQA"]
    print(f"| LN_BOBYQA | {span([x['cost'] for x in b], g)} | {span([x['evaluations'] for x in b], str)} | "
          f"{span([x['wall'] for x in b], s)} | {span([x['wall'] for x in b], s)} | {span([x['cost'] for x in b], g)} |")
    for a in algorithms:
        x = rows[a]
        ratio = [p["reach_wall"] / q["wall"] if p["reach_wall"] is not None else None for p, q in zip(x, b)]
        print(f"| {a} | {span([v['cost'] for v in x], g)} | {span([v['evaluations'] for v in x], str)} | "
              f"{span([v['wall'] for v in x], s)} | {span([v['reach_wall'] for v in x], s)} "
              f"(× BOBYQA's: {span(ratio, s)}) | {span([v['cost_at_bobyqa_wall'] for v in x], g)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
