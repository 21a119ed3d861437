"""A study built or changed in Python code keeps the library's rules: a bad
value of any options block raises scaratune.SpecError (a ValueError) naming
the field's JSON pointer, with the message of the options' IsValid
(tests/options_valid_test.cc checks that the C++ API and the reader agree;
the messages below are the ones the reader gives today)."""

import copy

import pytest

import scaratune


def study():
    """A study with every block the cases below plant a value in."""
    return {
        "name": "options_valid",
        "simulation": {"duration": 0.05, "output_step": 1e-3},
        "metrics": {"settling_band": 0.02},
        "scenarios": [
            {"name": "step", "reference": {"type": "step", "target": [1, 1]},
             "torque_limit": [50.0, 50.0], "sample_time": 0.001, "sensor": {"noise_std": [1e-5, 1e-5]}},
            {"name": "track", "reference": {"type": "cosine", "omega": 3.0}},
        ],
        "controllers": [{"name": "hybrid", "type": "hybrid"}],
        "uncertainty": {"samples": 4, "parameters": [
            {"path": "/plant/inertia_scale", "distribution": "uniform", "min": 0.9, "max": 1.1}]},
        "tuning": {
            "parameters": [{"path": "/controllers/0/T_C", "lower": 0.01, "upper": 1.0, "scale": "log"}],
            "objective": [{"metric": "iae", "scenario": "step", "scale": 1.0}],
            "optimizer": {"library": "pagmo", "algorithm": "sade", "population": 12, "generations": 2},
            "failure_cost": 1000.0,
        },
    }


def planted(pointer, value):
    """study() with `value` at the JSON pointer `pointer` (None: the key removed)."""
    doc = study()
    *path, last = [int(t) if t.isdigit() else t for t in pointer.strip("/").split("/")]
    node = doc
    for token in path:
        node = node[token]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return doc


# (where the value goes, the value, where the rule is broken, the rule in IsValid's words)
CASES = [
    ("/tuning/optimizer/population", 5, None, "sade needs a population of at least 7, got 5"),
    ("/tuning/optimizer/generations", 0, None, "expected an integer in [1, 1000000], got 0"),
    ("/tuning/failure_cost", -1.0, None, "expected a positive number, got -1.0"),
    ("/tuning/objective/0/scale", -2.0, None, "expected a positive number, got -2.0"),
    ("/tuning/parameters/0/lower", 2.0, "/tuning/parameters/0/upper",
     "upper 1.0 must exceed lower 2.0 (empty or inverted bounds)"),
    ("/scenarios/0/sample_time", -0.25, None, "sample_time must be positive and finite, got -0.25"),
    ("/scenarios/0/sample_time", None, "/scenarios/0/sensor",
     'a sensor belongs to a sampled controller: the scenario needs a "sample_time"'),
    ("/scenarios/0/sensor/noise_std/1", -0.5, None, "noise_std/1 must be finite and >= 0, got -0.5"),
    ("/scenarios/1/reference/omega", -2.0, None, "expected a positive number, got -2.0"),
    ("/simulation/rtol", 2.0, None, "rtol must be a number in [1e-13, 1), got 2.0"),
    ("/simulation/output_step", 5.0, None, "output_step 5.0 exceeds the duration 0.05"),
    ("/metrics/settling_band", 1.5, None, "settling_band must be a fraction in (0, 1), got 1.5"),
    ("/uncertainty/parameters/0/max", 0.5, None, "max 0.5 must exceed min 0.9"),
    ("/scenarios/1/name", "step", None, 'duplicate scenario name "step"'),
]


def test_the_base_study_is_valid():
    assert scaratune.load_study(study()).name == "options_valid"


@pytest.mark.parametrize("at,value,pointer,rule", CASES, ids=[c[0] + "=" + repr(c[1]) for c in CASES])
def test_a_bad_value_raises_a_value_error_naming_the_field(at, value, pointer, rule):
    pointer = pointer or at
    with pytest.raises(ValueError) as raised:
        scaratune.load_study(planted(at, value))
    error = raised.value
    assert isinstance(error, scaratune.SpecError)
    assert error.pointer == pointer
    assert error.file == "<dict>"
    assert str(error) == "<dict>: " + pointer + ": " + rule


def test_a_study_changed_in_code_is_checked_again():
    good = study()
    scaratune.load_study(good)
    changed = copy.deepcopy(good)
    changed["tuning"]["optimizer"]["population"] = 5
    with pytest.raises(scaratune.SpecError, match="population: sade needs a population of at least 7, got 5"):
        scaratune.load_study(changed)
    # The first dict is untouched and still loads.
    assert scaratune.load_study(good).parameter_names == ["/controllers/0/T_C"]
