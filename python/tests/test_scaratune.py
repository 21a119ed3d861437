"""Tests of the Python module (ctest python.pytest; by hand:
PYTHONPATH=build/python SCARATUNE_CLI=build/scaratune /usr/bin/python3 -m pytest python/tests).

The reference results are known independently of the code: with the exact
model, backstepping (paper Eq. (21)) from rest to a unit step gives the linear
error dynamics e1' = -k1 e1 + e2, e2' = -k2 e2 with e1(0) = -1, e2(0) = -k1,
so e1(t) = -exp(-k1 t) - k1 (exp(-k1 t) - exp(-k2 t)) / (k2 - k1) < 0 and
IAE over [0, T] = (1 - exp(-k1 T))/k1 + k1/(k2 - k1) ((1 - exp(-k1 T))/k1 - (1 - exp(-k2 T))/k2).
Where the CLI is available, its files are the other reference.
"""

import copy
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import scaratune

K2 = 200000.0
CLI = os.environ.get("SCARATUNE_CLI")


def backstepping_study(**tuning_changes):
    """A backstepping unit step tuned over k1 (both joints); cost = IAE of joint 1."""
    study = {
        "name": "bs_iae",
        "simulation": {"duration": DURATION, "output_step": 1e-3, "rtol": 1e-9, "atol": 1e-12},
        "scenarios": [{"name": "step", "reference": {"type": "step", "target": [1, 1]}}],
        "controllers": [{"name": "bs", "type": "backstepping", "k1": [1000, 1000], "k2": [K2, K2]}],
        "tuning": {
            "parameters": [
                {"path": "/controllers/0/k1/0", "lower": 100.0, "upper": 2000.0},
                {"path": "/controllers/0/k1/1", "lower": 100.0, "upper": 2000.0},
            ],
            "objective": [{"metric": "iae", "scenario": "step", "joint": 1}],
            "optimizer": {"library": "nlopt", "algorithm": "LN_BOBYQA", "max_evaluations": 40},
            "threads": 2,
        },
    }
    study["tuning"].update(tuning_changes)
    return study


DURATION = 0.05


def iae(k1):
    a = (1.0 - np.exp(-k1 * DURATION)) / k1
    b = (1.0 - np.exp(-K2 * DURATION)) / K2
    return a + k1 / (K2 - k1) * (a - b)


def e1(t, k1):
    return -np.exp(-k1 * t) - k1 * (np.exp(-k1 * t) - np.exp(-K2 * t)) / (K2 - k1)


def test_load_study_from_dict_and_file(tmp_path):
    path = tmp_path / "bs_iae.json"
    path.write_text(json.dumps(backstepping_study()))
    for study in (scaratune.load_study(backstepping_study()), scaratune.load_study(path), scaratune.load_study(str(path))):
        assert study.name == "bs_iae"
        assert study.scenarios == ["step"] and study.controllers == ["bs"]
        assert study.parameter_names == ["/controllers/0/k1/0", "/controllers/0/k1/1"]
        np.testing.assert_array_equal(study.bounds, [[100.0, 2000.0], [100.0, 2000.0]])
    assert scaratune.load_study(path).file == str(path)


def test_bad_file_names_file_and_pointer(tmp_path):
    bad = backstepping_study()
    bad["controllers"][0]["k1"] = [-5, 1000]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    with pytest.raises(ValueError) as error:
        scaratune.load_study(path)
    assert str(path) in str(error.value) and "/controllers/0/k1/0" in str(error.value)
    assert error.value.file == str(path) and error.value.pointer == "/controllers/0/k1/0"
    assert isinstance(error.value, scaratune.SpecError)


def test_bad_dict_names_pointer():
    unknown = backstepping_study()
    unknown["simulation"]["durration"] = 1.0
    with pytest.raises(ValueError, match="/simulation/durration"):
        scaratune.load_study(unknown)
    not_finite = backstepping_study()
    not_finite["simulation"]["duration"] = float("nan")
    with pytest.raises(ValueError, match="<dict>.*/simulation/duration"):
        scaratune.load_study(not_finite)
    with pytest.raises(ValueError, match="/tuning"):
        scaratune.load_study({k: v for k, v in backstepping_study().items() if k != "tuning"}).cost([1000, 1000])


def test_simulate_trajectory_is_the_closed_form():
    study = scaratune.load_study(backstepping_study())
    (run,) = study.simulate()
    assert run["scenario"] == "step" and run["controller"] == "bs" and run["status"] == "ok"
    tr = run["trajectory"]
    n = 51  # every output_step = 1 ms over 0.05 s, both ends included
    assert tr["t"].shape == (n,) and all(tr[k].shape == (n, 2) for k in ("q", "dq", "qd", "tau"))
    np.testing.assert_allclose(tr["t"], np.arange(n) * 1e-3, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(tr["qd"], np.ones((n, 2)))
    for j in range(2):
        np.testing.assert_allclose(tr["q"][:, j] - 1.0, e1(tr["t"], 1000.0), rtol=0, atol=1e-7)
        de1 = -1000.0 * e1(tr["t"], 1000.0) - 1000.0 * np.exp(-K2 * tr["t"])
        np.testing.assert_allclose(tr["dq"][:, j], de1, rtol=0, atol=1e-4)
        joint = run["metrics"]["joints"][j]
        assert joint["iae"] == pytest.approx(iae(1000.0), rel=1e-6)
        # The peak torque is at t = 0, a sample of the grid.
        assert np.max(np.abs(tr["tau"][:, j])) == pytest.approx(joint["peak_torque"], rel=1e-9)


@pytest.mark.skipif(not CLI, reason="SCARATUNE_CLI not set")
def test_simulate_and_cost_match_the_cli(tmp_path):
    spec = tmp_path / "bs_iae.json"
    spec.write_text(json.dumps(backstepping_study()))
    subprocess.run([CLI, "simulate", str(spec), "--out", str(tmp_path / "out")], check=True, capture_output=True)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    study = scaratune.load_study(spec)
    runs = study.simulate()
    assert [r["metrics"] for r in runs] == [r["metrics"] for r in summary["runs"]]
    assert study.cost([1000.0, 1000.0]) == summary["tuning_cost"]["cost"]


def test_cost_is_the_closed_form_and_batch_equals_single():
    study = scaratune.load_study(backstepping_study())
    rng = np.random.default_rng(3)
    batch = rng.uniform(100.0, 2000.0, size=(12, 2))
    costs = study.cost_batch(batch)
    assert costs.shape == (12,)
    np.testing.assert_allclose(costs, iae(batch[:, 0]), rtol=1e-6)
    assert list(costs) == [study.cost(x) for x in batch]
    # Order and thread count do not matter: a pure function of each candidate.
    np.testing.assert_array_equal(study.cost_batch(batch[::-1], threads=1), costs[::-1])
    assert study.cost_batch(np.empty((0, 2))).shape == (0,)
    with pytest.raises(ValueError, match=r"shape \(m, 2\)"):
        study.cost_batch(np.ones((3, 3)))
    with pytest.raises(ValueError, match="expected 2 parameter values"):
        study.cost([1.0, 2.0, 3.0])


def test_evaluate_terms_constraints_and_failure():
    spec = backstepping_study(constraints=[{"metric": "iae", "scenario": "step", "joint": 2, "max": 1e-3}])
    study = scaratune.load_study(spec)
    r = study.evaluate([1000.0, 500.0])
    assert r["parameters"] == {"/controllers/0/k1/0": 1000.0, "/controllers/0/k1/1": 500.0}
    assert r["cost"] == pytest.approx(iae(1000.0), rel=1e-6) and r["objective_terms"] == [r["cost"]]
    # g = IAE_2 - 1e-3 = 1/500 + 1/K2 - 1e-3 > 0: infeasible.
    assert r["constraints"][0] == pytest.approx(iae(500.0) - 1e-3, rel=1e-5) and not r["feasible"]
    assert study.evaluate([1000.0, 2000.0])["feasible"]
    # k1 < 0 is rejected by the spec rules: a failed candidate costing failure_cost, not an exception.
    failed = study.evaluate([-1.0, 1000.0])
    assert failed["failure_kind"] == "rejected" and failed["cost"] == 1e6 and not failed["feasible"]
    assert study.cost([-1.0, 1000.0]) == 1e6


def test_cost_batch_releases_the_gil():
    # While a batch runs in another thread, this thread keeps running Python.
    # It counts its own 1 ms sleeps while the batch runs: with the GIL held
    # for the batch it would wake at most once or twice before the batch ends
    # (its wake-up waits for the GIL). Counted, not timed: a loaded machine
    # slows both threads alike.
    spec = backstepping_study(threads=1)
    spec["simulation"]["rtol"], spec["simulation"]["atol"] = 1e-6, 1e-9
    study = scaratune.load_study(spec)
    # A batch long enough for many wake-ups: about 0.2 s, sized from a timed one.
    start = time.perf_counter()
    study.cost_batch(np.tile([[1000.0, 1000.0]], (20, 1)))
    per_candidate = (time.perf_counter() - start) / 20
    batch = np.tile([[1000.0, 1000.0]], (max(100, int(0.2 / per_candidate)), 1))
    in_batch = threading.Event()

    def run():
        in_batch.set()
        study.cost_batch(batch)
        in_batch.clear()

    worker = threading.Thread(target=run)
    worker.start()
    wakeups = 0
    while worker.is_alive():
        time.sleep(0.001)  # returns only once this thread holds the GIL again
        if in_batch.is_set():
            wakeups += 1
    worker.join()
    assert wakeups > 10, f"{wakeups} wake-ups while the batch ran"


def test_tune_reaches_the_bound_and_writes_the_returned_document(tmp_path):
    study = scaratune.load_study(backstepping_study())
    result = study.tune(out_dir=str(tmp_path / "tune"))
    # IAE of joint 1 falls with k1: the optimum is the upper bound.
    assert result["status"] == "complete" and result["best"]["feasible"]
    assert result["best"]["parameters"]["/controllers/0/k1/0"] == pytest.approx(2000.0, rel=1e-3)
    assert result["best"]["cost"] == pytest.approx(iae(2000.0), rel=1e-3)
    assert result["baseline"]["cost"] == study.cost([1000.0, 1000.0])
    assert result["evaluations"] == len(result["history"]) <= 40
    written = json.loads((tmp_path / "tune" / "result.json").read_text())
    assert written == result
    assert (tmp_path / "tune" / "best_spec.json").exists() and (tmp_path / "tune" / "history.csv").exists()
    best = scaratune.load_study(tmp_path / "tune" / "best_spec.json")
    assert best.cost([result["best"]["parameters"][p] for p in best.parameter_names]) == result["best"]["cost"]


def test_pareto_front_is_non_dominated_and_on_the_closed_form(tmp_path):
    spec = backstepping_study(optimizer={"library": "nlopt", "algorithm": "LN_COBYLA", "max_evaluations": 15})
    spec["pareto"] = {"objectives": [{"metric": "iae", "scenario": "step", "joint": 1},
                                     {"metric": "peak_torque", "scenario": "step", "joint": 1}],
                      "points": 2}
    study = scaratune.load_study(spec)
    result = study.pareto(out_dir=str(tmp_path / "pareto"))
    assert json.loads((tmp_path / "pareto" / "pareto.json").read_text()) == result
    front = result["front"]
    assert len(front) >= 2
    for p in front:
        assert p["objectives"][0] == pytest.approx(iae(p["parameters"]["/controllers/0/k1/0"]), rel=1e-6)
        for q in front:
            assert not (all(a <= b for a, b in zip(q["objectives"], p["objectives"])) and q["objectives"] != p["objectives"])
    with pytest.raises(ValueError, match="/pareto"):
        scaratune.load_study(backstepping_study()).pareto()


def test_parameter_values_must_be_numbers():
    study = scaratune.load_study(backstepping_study())
    with pytest.raises((TypeError, ValueError)):
        study.cost(["a", "b"])
    spec = copy.deepcopy(backstepping_study())
    spec["controllers"][0]["k1"] = np.array([1000.0, 1000.0])  # NumPy values are accepted in a dict
    assert scaratune.load_study(spec).cost([1000.0, 1000.0]) == study.cost([1000.0, 1000.0])


@pytest.mark.skipif(not CLI, reason="SCARATUNE_CLI not set")
def test_cost_equals_the_cli_tunes_recorded_cost_of_every_point(tmp_path):
    """`cost` is the CLI `tune`'s cost (README): every point of history.csv, bit for bit."""
    spec = tmp_path / "bs_iae.json"
    spec.write_text(json.dumps(backstepping_study(threads=1)))
    subprocess.run([CLI, "tune", str(spec), "--out", str(tmp_path / "out")], check=True, capture_output=True)
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    study = scaratune.load_study(spec)
    best = result["best"]
    assert study.cost([best["parameters"][p] for p in study.parameter_names]) == best["cost"]
    lines = (tmp_path / "out" / "history.csv").read_text().splitlines()
    header = [h.strip('"') for h in lines[0].split(",")]
    columns = [header.index(p) for p in study.parameter_names]
    assert len(lines) > 10
    for line in lines[1:]:
        fields = line.split(",")
        # history.csv writes doubles in round-trip form: the values and cost are the tuned ones.
        assert study.cost([float(fields[c]) for c in columns]) == float(fields[header.index("cost")]), line


INTERRUPTED_TUNE = """
import json, sys, scaratune
study = scaratune.load_study(json.loads(sys.argv[1]))
print("started", flush=True)
try:
    study.tune(out_dir=sys.argv[2])
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
    sys.exit(7)
print("finished", flush=True)
"""


def test_ctrl_c_stops_tune_with_partial_files_then_keyboard_interrupt(tmp_path):
    """README: Ctrl-C stops `tune` (partial files are written, then KeyboardInterrupt)."""
    spec = backstepping_study(optimizer={"library": "nlopt", "algorithm": "GN_DIRECT_L", "max_evaluations": 200000},
                              threads=1)
    out = tmp_path / "tune"
    child = subprocess.Popen([sys.executable, "-c", INTERRUPTED_TUNE, json.dumps(spec), str(out)],
                             stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    assert child.stdout.readline().strip() == "started"
    time.sleep(1.0)  # some evaluations, far from the budget (0.1 ms to 1 ms each)
    child.send_signal(signal.SIGINT)
    try:
        rest, _ = child.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        pytest.fail("tune went on after SIGINT")
    assert child.returncode == 7 and "KeyboardInterrupt" in rest, rest
    result = json.loads((out / "result.json").read_text())
    assert result["status"] == "interrupted"
    assert 0 < result["evaluations"] < 200000
    assert len((out / "history.csv").read_text().splitlines()) == result["evaluations"] + 1  # and its header
