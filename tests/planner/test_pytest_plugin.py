"""The pytest plugin: a user's identifiability tests pass and fail as they should, and a failure names
the bound achieved, the target and the weak directions that spoil it."""
import re
import shutil
from pathlib import Path

import pytest

from maneuvers import load_maneuver
from planner.config import Experiment
from planner.evaluate import evaluate
from planner.plan import Iteration, Plan
from planner import pytest_plugin
from planner.pytest_plugin import identifiability

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "examples/models/lateral.toml"
MANEUVER = ROOT / "examples/lateral-baseline.toml"

SUITE = f'''
import pytest

SETTINGS = dict(aircraft="table", model=r"{MODEL}", condition={{"alpha_deg": 10.0, "altitude_m": 4572.0}},
                targets={{"rel_crb": 0.1, "CY: dr": 0.01}}, rate_hz=20.0)


@pytest.fixture
def baseline(identifiability):
    return identifiability(r"{MANEUVER}", **SETTINGS)


def test_bound_met(baseline):
    baseline.assert_bound("Cn: beta", rel=0.10)


def test_identifiable_and_flown_once(baseline, identifiability):
    baseline.assert_identifiable("Cl: da")
    assert identifiability(r"{MANEUVER}", **SETTINGS) is baseline


def test_bound_missed(baseline):
    baseline.assert_bound("Cn: rhat", rel=0.001)


def test_not_identifiable(baseline):
    baseline.assert_identifiable("CY: dr")
'''


@pytest.fixture
def inner(pytester, monkeypatch):
    """Runs a pytest session in-process with the plugin given directly: entry-point plugins are not
    loaded, or the plugin (once sidplan registers it as one) would be there twice."""
    monkeypatch.setenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", "1")
    return lambda: pytester.runpytest("-p", "no:cacheprovider", plugins=[pytest_plugin])


def test_passing_and_failing_assertions(pytester, inner):
    pytester.makepyfile(test_user_suite=SUITE)
    result = inner()
    result.assert_outcomes(passed=2, failed=2)
    result.stdout.fnmatch_lines([
        "E * Cn: rhat: relative Cramér-Rao bound * (CRB * on the value *) misses the target 0.001 with maneuver "
        "'lateral baseline of Hall, Gupta and Tyler' on table at alpha 10.00 deg at 4572 m.",
        "E * Weak directions that spoil it:",
        "E *[[]Cn: rhat[]]*(eigenvalue * of the normalised information)",
    ])
    result.stdout.fnmatch_lines([
        "E * CY: dr is not identifiable with maneuver 'lateral baseline of Hall, Gupta and Tyler' on table at alpha 10.00 deg at 4572 m: "
        "relative Cramér-Rao bound * (CRB * on the value *) exceeds the target 0.01.",
        "E * *weak direction*",
    ])
    result.stdout.fnmatch_lines(["FAILED test_user_suite.py::test_bound_missed - AssertionError: Cn: rhat*",
                                 "FAILED test_user_suite.py::test_not_identifiable - AssertionError: CY: dr*"])


@pytest.mark.slow
def test_the_example_passes(pytester, inner):
    shutil.copy(ROOT / "examples/test_my_plan.py", pytester.path)
    shutil.copy(MANEUVER, pytester.path)
    (pytester.path / "models").mkdir()
    shutil.copy(MODEL, pytester.path / "models")
    inner().assert_outcomes(passed=3)


@pytest.fixture(scope="module")
def plan():
    experiment = Experiment.from_dict({
        "truth": {"aircraft": "table"}, "condition": {"alpha_deg": 10.0, "altitude_m": 4572.0},
        "model": {"file": str(MODEL)}, "targets": {"rel_crb": 0.1}, "design": {"rate_hz": 20.0},
    })
    maneuver = load_maneuver(MANEUVER)
    evaluation = evaluate(maneuver, experiment)
    return Plan(experiment, [Iteration(0, maneuver, evaluation, "Hall, Gupta and Tyler's baseline")], best=0, met=evaluation.met,
                message="a plan of one maneuver")


@pytest.fixture(scope="module")
def planned(plan):
    return identifiability(plan)


def test_a_plan_is_evaluated_on_its_experiment(plan, planned):
    result = planned
    assert result.experiment is plan.experiment
    assert result.evaluation.parameters == plan.final.evaluation.parameters
    assert result.bound("Cn:beta") == plan.final.evaluation.parameters["Cn: beta"]
    assert "lateral baseline of Hall, Gupta and Tyler" in repr(result) and len(repr(result)) < 200


def test_keywords_override_the_plans_experiment(plan):
    result = identifiability(plan, seed=3, noise={"ay": 0.1}, targets={"Cn: beta": 0.001})
    assert result.experiment.seed == 3 and result.experiment.sensors.noise["ay"] == 0.1
    assert result.experiment.sensors.noise["p"] == plan.experiment.sensors.noise["p"]
    assert result.evaluation.parameters["Cn: beta"].target == 0.001
    assert result.evaluation.record["ay"].tolist() != plan.final.evaluation.record["ay"].tolist()
    with pytest.raises(AssertionError, match="misses the target 0.001"):
        result.assert_bound("Cn: beta")
    with pytest.raises(AssertionError, match=r"1 parameter\(s\) not identifiable"):
        result.assert_targets()


def test_usage_errors_say_what_to_give(plan, planned):
    with pytest.raises(TypeError, match="needs an experiment, or model and condition"):
        identifiability(MANEUVER)
    with pytest.raises(TypeError, match="a Maneuver, a maneuver file or a Plan"):
        identifiability(42, experiment=plan.experiment)
    result = planned
    with pytest.raises(ValueError, match="not a parameter of model 'lateral'.*Cn: beta"):
        result.bound("Cm: alpha")
    with pytest.raises(ValueError, match="not a parameter name"):
        result.bound("beta")
    with pytest.raises(ValueError, match="no target for 'CY: 1'"):
        result.assert_bound("CY: 1")
    # The baseline meets its targets but for the weak terms the selection keeps (CY: da): the
    # assertion names what misses.
    missing = [n for n, b in result.evaluation.parameters.items() if not b.identifiable]
    if missing:
        with pytest.raises(AssertionError, match=re.escape(missing[0])):
            result.assert_targets()
    else:
        result.assert_targets()
