"""Identifiability checks for your own test suite: a pytest fixture and assertions.

Installed with sidplan as the pytest plugin ``sidplan`` (entry point ``pytest11``), so a test
only names the fixture::

    def test_plan_identifies_the_yaw_stiffness(identifiability):
        result = identifiability("maneuver.toml", experiment="experiment.toml")
        result.assert_bound("Cn: beta", rel=0.10)
        result.assert_identifiable("Cl: da")

:func:`identifiability` (the fixture returns it, remembering evaluations for the session; it is also
a plain function) flies a maneuver on the truth aircraft with :func:`planner.evaluate.evaluate` and
returns an :class:`Identifiability`, whose assertions fail with the bound achieved, the target and
the weak directions of the information that spoil it. The subject is a
:class:`~maneuvers.Maneuver`, a maneuver file (``.toml``, or a ``.csv`` of ``t,de,da,dr``) or a
:class:`~planner.plan.Plan` (its final maneuver, on its experiment). The experiment is an
:class:`~planner.config.Experiment` or an experiment file, or is given by the keywords ``aircraft``,
``model``, ``condition`` (and ``noise``, ``targets``, ``rate_hz``, ``seed``); given both, the
keywords override the experiment's.

This module is imported by every pytest run in an environment where sidplan is installed, so it
imports the simulation only when a test asks for an evaluation.
"""
from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from maneuvers import Maneuver
    from planner.config import Experiment
    from planner.evaluate import Evaluation, ParameterBound
    from planner.plan import Plan
    from sid.flight.condition import Condition
    from sid.model.spec import ModelSpec

__all__ = ["Identifiability", "identifiability"]


@dataclasses.dataclass(frozen=True, repr=False)
class Identifiability:
    """What a maneuver identifies on an experiment, with assertions for tests.

    Attributes
    ----------
    evaluation : the :class:`~planner.evaluate.Evaluation` (bounds, weak directions, record, estimate).
    experiment : the experiment it was evaluated on.
    """

    evaluation: Evaluation
    experiment: Experiment

    def __repr__(self) -> str:
        # a test's traceback shows fixtures' values; the whole evaluation would fill the screen
        ok = sum(b.identifiable for b in self.evaluation.parameters.values())
        return (f"<Identifiability {self._where()}: {ok} of {len(self.evaluation.parameters)} parameters "
                "identifiable>")

    def bound(self, name: str) -> ParameterBound:
        """The predicted bound of parameter ``name`` (``"COEF: TERM"``, spelled as in model files)."""
        __tracebackhide__ = True
        from sid.errors import ModelError
        from sid.model.terms import parse_effect

        try:
            key = parse_effect(name).name
        except ModelError as err:
            raise ValueError(f"'{name}' is not a parameter name: {err}") from None
        if key not in self.evaluation.parameters:
            raise ValueError(f"'{name}' is not a parameter of model '{self.experiment.model.name}' as structure "
                             f"determination selected it on this maneuver; the parameters are "
                             f"{', '.join(self.evaluation.parameters)}")
        return self.evaluation.parameters[key]

    def assert_bound(self, name: str, rel: float | None = None) -> ParameterBound:
        """Assert the relative Cramér-Rao bound of ``name`` is at most ``rel`` (default: its target)."""
        __tracebackhide__ = True
        b = self.bound(name)
        target = b.target if rel is None else float(rel)
        if target is None:
            raise ValueError(f"no target for '{name}': give rel=..., or a [targets] entry in the experiment")
        if not b.rel <= target:
            raise AssertionError(f"{name}: relative Cramér-Rao bound {b.rel:.3g} (CRB {b.crb:.3g} on the value "
                                 f"{b.value:.4g}) misses the target {target:.3g} {self._where()}.\n{self._weak(name)}")
        return b

    def assert_identifiable(self, name: str) -> ParameterBound:
        """Assert ``name`` is identifiable: within its target (or half its value without one) and not
        in a combination of parameters the data cannot separate."""
        __tracebackhide__ = True
        from planner.evaluate import IDENTIFIABLE_REL

        b = self.bound(name)
        if not b.identifiable:
            limit = b.target if b.target is not None else IDENTIFIABLE_REL
            if b.rel <= limit:
                why = (f"its relative bound {b.rel:.3g} is within {limit:.3g}, but it lies in a combination of "
                       "parameters the data cannot separate")
            else:
                kind = "the target" if b.target is not None else "the default limit (no target asked)"
                why = f"relative Cramér-Rao bound {b.rel:.3g} (CRB {b.crb:.3g} on the value {b.value:.4g}) exceeds {kind} {limit:.3g}"
            raise AssertionError(f"{name} is not identifiable {self._where()}: {why}.\n{self._weak(name)}")
        return b

    def assert_targets(self) -> None:
        """Assert every parameter is identifiable (within its target): the experiment's verdict."""
        __tracebackhide__ = True
        missing = [n for n, b in self.evaluation.parameters.items() if not b.identifiable]
        if missing:
            lines = [f"  {n}: relative bound {self.evaluation.parameters[n].rel:.3g}, target "
                     f"{_target_text(self.evaluation.parameters[n].target)}" for n in missing]
            raise AssertionError(f"{len(missing)} parameter(s) not identifiable {self._where()}:\n" + "\n".join(lines)
                                 + "\n" + self._weak(None))

    def _where(self) -> str:
        maneuver = self.evaluation.maneuver.name or "unnamed"
        return f"with maneuver '{maneuver}' on {self.experiment.truth} at {self.experiment.condition.describe()}"

    def _weak(self, name: str | None) -> str:
        weak = self.evaluation.weak
        involved = [w for w in weak if name is None or name in w.combination]
        if involved:
            head = "Weak directions that spoil it:" if name else "Weak directions:"
            return head + "".join(f"\n  {w.describe()}" for w in involved)
        if not weak:
            return "The information has no weak direction: the input excites this parameter too little."
        return (f"No weak direction involves {name}: the input excites it too little. The weakest directions:"
                + "".join(f"\n  {w.describe()}" for w in weak))


def _target_text(target: float | None) -> str:
    return "none" if target is None else f"{target:.3g}"


def _maneuver(subject: Any) -> Maneuver:
    from maneuvers import Maneuver, load_maneuver

    if isinstance(subject, Maneuver):
        return subject
    if isinstance(subject, (str, os.PathLike)):
        return load_maneuver(subject)
    if hasattr(subject, "final") and hasattr(subject, "experiment"):
        return subject.final.maneuver
    raise TypeError(f"identifiability() evaluates a Maneuver, a maneuver file or a Plan; got {type(subject).__name__}")


def _experiment(subject: Any, experiment: Experiment | str | os.PathLike[str] | None, settings: Mapping[str, Any]) -> Experiment:
    from planner.config import Experiment

    if isinstance(experiment, (str, os.PathLike)):
        experiment = Experiment.read(experiment)
    if experiment is None and hasattr(subject, "final") and hasattr(subject, "experiment"):
        experiment = subject.experiment
    if experiment is None:
        missing = [k for k in ("model", "condition") if settings.get(k) is None]
        if missing:
            raise TypeError(f"identifiability() needs an experiment, or {' and '.join(missing)}= to make one")
        return _from_keywords(settings)
    return _override(experiment, settings)


def _condition_table(condition: Condition | Mapping[str, Any]) -> dict[str, Any]:
    """The ``[condition]`` table of a condition (altitude_m and one of alpha_deg, mach, airspeed_mps)."""
    from sid.flight.condition import Condition

    if not isinstance(condition, Condition):
        return dict(condition)
    table: dict[str, Any] = {"altitude_m": condition.altitude_m}
    if condition.alpha_rad is not None:
        table["alpha_deg"] = math.degrees(condition.alpha_rad)
    elif condition.mach is not None:
        table["mach"] = condition.mach
    else:
        table["airspeed_mps"] = condition.airspeed_mps
    return table


def _from_keywords(settings: Mapping[str, Any]) -> Experiment:
    from planner.config import Experiment

    model = settings["model"]
    if not isinstance(model, (str, os.PathLike)):
        raise TypeError("identifiability(model=...) without an experiment takes the model file's path")
    data: dict[str, Any] = {
        "truth": {"aircraft": settings.get("aircraft") or "jsbsim:f16"},
        "condition": _condition_table(settings["condition"]),
        "model": {"file": str(Path(model).resolve())},
        "noise": dict(settings.get("noise") or {}),
        "targets": dict(settings.get("targets") or {}),
        "design": {k: settings[k] for k in ("rate_hz", "seed") if settings.get(k) is not None},
    }
    return Experiment.from_dict(data, source="identifiability()")


def _override(experiment: Experiment, settings: Mapping[str, Any]) -> Experiment:
    """``experiment`` with the keywords given replacing its own."""
    from planner.config import parse_condition, parse_targets
    from sid.flight.condition import Condition
    from sid.model.spec import ModelSpec

    changes: dict[str, Any] = {}
    source = f"identifiability() on {experiment.source}"
    if settings.get("aircraft") is not None:
        changes["truth"] = settings["aircraft"]
    model = settings.get("model")
    if model is not None:
        changes["model"] = model if isinstance(model, ModelSpec) else ModelSpec.read(model)
    condition = settings.get("condition")
    if condition is not None:
        changes["condition"] = condition if isinstance(condition, Condition) else parse_condition(condition, source)
    if settings.get("noise") is not None:
        # only the noise changes: the experiment's biases, scale factors and delays stay
        changes["sensors"] = dataclasses.replace(experiment.sensors, noise={**experiment.sensors.noise, **settings["noise"]})
    if settings.get("targets") is not None:
        changes["targets"] = parse_targets(settings["targets"], changes.get("model", experiment.model), source)
    for key in ("rate_hz", "seed"):
        if settings.get(key) is not None:
            changes[key] = settings[key]
    return dataclasses.replace(experiment, **changes) if changes else experiment


def identifiability(
    subject: Maneuver | str | os.PathLike[str] | Plan,
    *,
    experiment: Experiment | str | os.PathLike[str] | None = None,
    aircraft: str | None = None,
    model: str | os.PathLike[str] | ModelSpec | None = None,
    condition: Condition | Mapping[str, Any] | None = None,
    noise: Mapping[str, float] | None = None,
    targets: Mapping[str, Any] | None = None,
    rate_hz: float | None = None,
    seed: int | None = None,
) -> Identifiability:
    """Evaluate ``subject`` (a maneuver, a maneuver file or a plan) on an experiment.

    Parameters
    ----------
    experiment : an experiment, or its file; for a plan, default the plan's.
    aircraft : truth aircraft (``"table"``, ``"jsbsim:f16"``); without an experiment, default ``jsbsim:f16``.
    model : the identification model's file (or a ``ModelSpec`` over an experiment's).
    condition : the trim, ``{"alpha_deg": 10.0, "altitude_m": 4572.0}`` (keys of ``[condition]``) or
        a :class:`~sid.flight.condition.Condition`.
    noise : sensor noise standard deviations by channel, SI units, over the defaults (``[noise]``).
    targets : the ``[targets]`` table, e.g. ``{"rel_crb": 0.1}`` or ``{"Cn: beta": 0.05}``.
    rate_hz, seed : sample rate of the simulated record (Hz) and seed of its noise.
    """
    from planner.evaluate import evaluate

    settings = dict(aircraft=aircraft, model=model, condition=condition, noise=noise, targets=targets,
                    rate_hz=rate_hz, seed=seed)
    chosen = _experiment(subject, experiment, settings)
    return Identifiability(evaluate(_maneuver(subject), chosen), chosen)


def _key(value: Any) -> Any:
    """A hashable stand-in for an argument: files by resolved path, tables by their items, and
    anything else unhashable (a plan, an experiment) by identity."""
    if isinstance(value, (str, os.PathLike)):
        return ("path", str(Path(value).resolve()))
    if isinstance(value, Mapping):
        return tuple(sorted((k, _key(v)) for k, v in value.items()))
    try:
        hash(value)
    except TypeError:
        return ("object", id(value))
    return value


@pytest.fixture(name="identifiability", scope="session")
def identifiability_fixture() -> Callable[..., Identifiability]:
    """:func:`identifiability`, remembering its results for the session (same arguments, same
    result), so tests and fixtures of any scope asking about one maneuver fly it once."""
    evaluations: dict[Any, tuple[Any, Identifiability]] = {}

    def cached(subject, **settings) -> Identifiability:
        key = (_key(subject), _key(settings))
        if key not in evaluations:
            # the arguments stay referenced, so an id() in the key cannot be reused by another object
            evaluations[key] = ((subject, settings), identifiability(subject, **settings))
        return evaluations[key][1]

    return cached
