"""The public Python API: every package's ``__all__`` resolves, results show themselves briefly
(``repr``), in full (``summary()``, ``_repr_html_``) and as plain data (``to_json()``)."""
from __future__ import annotations

import importlib
import json
from pathlib import Path

import numpy as np
import pytest

from maneuvers import load_maneuver
from planner.config import Experiment
from planner.evaluate import evaluate
from planner.plan import Iteration, MonteCarlo, Plan

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("package", ["maneuvers", "sid", "planner", "reports", "planner.reporting", "planner.optimal"])
def test_every_public_name_resolves(package):
    module = importlib.import_module(package)
    assert module.__all__ and len(set(module.__all__)) == len(module.__all__)
    for name in module.__all__:
        assert getattr(module, name) is not None, name
    with pytest.raises(AttributeError):
        getattr(module, "no_such_name")


@pytest.fixture(scope="module")
def plan():
    experiment = Experiment.from_dict({
        "truth": {"aircraft": "table"}, "condition": {"alpha_deg": 10.0, "altitude_m": 4572.0},
        "model": {"file": str(ROOT / "examples/models/lateral.toml")},
        "limits": {"duration": 10.0, "da": 0.1, "dr": 0.1}, "targets": {"rel_crb": 0.1}, "design": {"rate_hz": 20.0},
    })
    maneuver = load_maneuver(ROOT / "examples/lateral-baseline.toml")
    evaluation = evaluate(maneuver, experiment)
    names = tuple(evaluation.parameters)
    crb = np.array([b.crb for b in evaluation.parameters.values()])
    mc = MonteCarlo(5, names, np.array([b.value for b in evaluation.parameters.values()]), 1.1 * crb, crb)
    return Plan(experiment, [Iteration(0, maneuver, evaluation, "the baseline")], best=0, met=evaluation.met,
                message="a message", monte_carlo=mc)


def test_results_have_short_reprs_and_full_summaries(plan):
    evaluation = plan.final.evaluation
    step = next(iter(evaluation.structure.steps.values()))
    objects = [plan, plan.final, plan.monte_carlo, evaluation, evaluation.information, evaluation.record,
               evaluation.estimate, evaluation.structure, step, step.fit]
    for obj in objects:
        text = repr(obj)
        assert text.startswith(f"<{type(obj).__name__}: ") and len(text) <= 200, text
        summary = obj.summary()
        assert summary.splitlines()[0] in text or text.endswith("...>")
        assert obj._repr_html_().startswith("<pre>") and "<" not in obj._repr_html_()[5:-6]
    summary = evaluation.summary()
    for name, bound in evaluation.parameters.items():
        assert any(line.startswith(name) and f"{bound.crb:.3g}" in line for line in summary.splitlines()), name
    assert f"{sum(b.identifiable for b in evaluation.parameters.values())} of {len(evaluation.parameters)}" in summary
    assert evaluation.summary() in plan.summary() and plan.message in plan.summary()
    assert repr(evaluation.record).startswith(f"<FlightRecord: {evaluation.record.source}: {evaluation.record.n} samples")


def test_to_json_is_plain_data_that_round_trips_through_json(plan):
    evaluation = plan.final.evaluation
    step = next(iter(evaluation.structure.steps.values()))
    for obj in (plan, plan.final, plan.monte_carlo, evaluation, evaluation.information, evaluation.estimate,
                evaluation.structure, step, step.fit):
        data = obj.to_json()
        assert json.loads(json.dumps(data, allow_nan=False)) == data
    info = evaluation.information.to_json()
    assert info["parameters"] == list(evaluation.information.names)
    assert np.allclose(info["crb"], evaluation.information.crb)
    assert plan.to_json()["iterations"] == [plan.final.to_json()]
    assert plan.final.to_json()["parameters"] == evaluation.to_json()["parameters"]


def test_design_results_summarise_their_harmonics():
    from planner.optimal import MultisineDesign

    design = MultisineDesign(period=20.0, harmonics={"da": (2, 4)}, amplitudes={"da": (0.01, 0.02)},
                             parameters=("Cl: da",), information=np.array([[4.0]]), crb=np.array([0.5]),
                             binding=("amplitude da",), criterion="D", amplitude_limits={"da": 0.1}, program=None)
    assert repr(design) == ("<MultisineDesign: D-optimal multisine of 20 s, log det M = 1.386; binding: amplitude da>")
    assert "da: 2 harmonics, 0.1-0.2 Hz, amplitudes 0.01, 0.02 rad" in design.summary()
    data = design.to_json()
    assert data["channels"]["da"]["frequencies_hz"] == [0.1, 0.2] and data["crb"] == {"Cl: da": 0.5}
