#!/usr/bin/python3
"""ctest docs.output_schemas: what the commands write matches schema/{summary,result,pareto,robustness,compare,identification}.schema.json.

  check_output_schemas.py SCARATUNE_CLI

Runs small studies (a few evaluations and samples, a few seconds in all) into a temporary folder
and validates every summary.json, result.json, pareto.json, robustness.json, compare.json and identification.json they
write against its schema. The schemas are closed where the docs describe every field, so a new
output field fails here until docs/reference/output-files.md (made from the schemas) describes it.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import jsonschema

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main(argv):
    if len(argv) != 1:
        sys.stderr.write(__doc__)
        return 2
    cli = argv[0]
    tmp = tempfile.mkdtemp(prefix="scaratune_output_schemas_")
    failures, passed = [], 0
    studies = os.path.join(ROOT, "studies")

    # A run that fails (its step budget spent), to see the failure fields.
    failing = os.path.join(tmp, "failing.json")
    with open(os.path.join(studies, "paper", "methods_step.json")) as f:
        doc = json.load(f)
    doc["name"] = "failing"
    doc["simulation"]["max_steps"] = 20
    with open(failing, "w") as f:
        json.dump(doc, f)

    def out(name):
        return os.path.join(tmp, name)

    commands = [  # (args, exit statuses accepted, [(file written, schema)])
        (["simulate", os.path.join(studies, "paper", "methods_step.json"), "--out", out("sim")], [0],
         [("sim/summary.json", "summary")]),
        (["simulate", os.path.join(studies, "paper", "disturbance.json"), "--out", out("sim_dist")], [0],
         [("sim_dist/summary.json", "summary")]),
        (["simulate", failing, "--out", out("sim_fail")], [0], [("sim_fail/summary.json", "summary")]),
        (["simulate", os.path.join(studies, "tuning", "hybrid_step_torque_limit_nlopt.json"), "--out", out("sim_tuning")],
         [0], [("sim_tuning/summary.json", "summary")]),
        (["tune", os.path.join(studies, "tuning", "hybrid_step_torque_limit_nlopt.json"), "--out", out("tune_nlopt"),
          "--max-evaluations", "4"], [0, 3], [("tune_nlopt/result.json", "result")]),
        (["tune", os.path.join(studies, "tuning", "hybrid_step_torque_limit.json"), "--out", out("tune_pagmo"),
          "--max-evaluations", "3"], [0, 3], [("tune_pagmo/result.json", "result")]),
        (["tune", os.path.join(studies, "tuning", "hybrid_tracking_ceres.json"), "--out", out("tune_ceres"),
          "--max-evaluations", "2"], [0, 3], [("tune_ceres/result.json", "result")]),
        (["tune", os.path.join(studies, "uncertainty", "hybrid_step_robust_p95.json"), "--out", out("tune_robust"),
          "--max-evaluations", "2"], [0, 3], [("tune_robust/result.json", "result")]),
        (["pareto", os.path.join(studies, "pareto", "settling_vs_peak_torque.json"), "--out", out("pareto_eps"),
          "--max-evaluations", "3"], [0, 3], [("pareto_eps/pareto.json", "pareto")]),
        (["pareto", os.path.join(studies, "pareto", "disturbance_vs_energy.json"), "--out", out("pareto_nsga2"),
          "--max-evaluations", "3"], [0, 3], [("pareto_nsga2/pareto.json", "pareto")]),
        (["robustness", os.path.join(studies, "uncertainty", "paper_sampled_encoder.json"), "--out", out("rob_a"),
          "--max-samples", "3"], [0], [("rob_a/robustness.json", "robustness")]),
        (["robustness", os.path.join(studies, "uncertainty", "hybrid_step_robust_p95.json"), "--out", out("rob_b"),
          "--max-samples", "3"], [0], [("rob_b/robustness.json", "robustness")]),
        (["compare", os.path.join(studies, "paper", "methods_step.json"),
          os.path.join(studies, "paper", "methods_step_consistent.json"), "--out", out("cmp")], [0],
         [("cmp/compare.json", "compare")]),
        (["compare", os.path.join(studies, "tuning", "hybrid_step_torque_limit_nlopt.json"),
          out("tune_nlopt/best_spec.json"), "--out", out("cmp_tuned"), "--label", "A=spec", "--label", "B=tuned"], [0],
         [("cmp_tuned/compare.json", "compare")]),
        (["compare", out("rob_b/robustness.json"), out("rob_b/robustness.json"), "--out", out("cmp_rob")], [0],
         [("cmp_rob/compare.json", "compare")]),
        (["identify", os.path.join(studies, "identification", "scara_identify.json"), "--out", out("identify")], [0],
         [("identify/identification.json", "identification")]),
    ]
    validators = {}
    for name in ("summary", "result", "pareto", "robustness", "compare", "identification"):
        with open(os.path.join(ROOT, "schema", name + ".schema.json")) as f:
            s = json.load(f)
        jsonschema.Draft202012Validator.check_schema(s)
        validators[name] = jsonschema.Draft202012Validator(s)
    for args, statuses, files in commands:
        p = subprocess.run([cli] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, universal_newlines=True,
                           timeout=300)
        if p.returncode not in statuses:
            failures.append("scaratune %s exited %d: %s" % (" ".join(args[:2]), p.returncode, p.stderr.strip()[-500:]))
            continue
        for written, schema in files:
            with open(os.path.join(tmp, written)) as f:
                doc = json.load(f)
            errors = ["/%s: %s" % ("/".join(str(x) for x in e.absolute_path), e.message[:300])
                      for e in validators[schema].iter_errors(doc)]
            if errors:
                failures.append("%s (scaratune %s) does not match schema/%s.schema.json: %s" %
                                (written, args[0], schema, "; ".join(errors[:3])))
            else:
                passed += 1
    shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAIL: " + f)
    print("%d passed, %d failed" % (passed, len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
