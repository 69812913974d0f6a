"""The term grammar of ``docs/models.md`` ("Term names"): parse, order, evaluate.

A term is a product of base variables with integer powers, written with ``*`` and ``^`` and its
factors in the order of :data:`BASE_VARIABLES`: ``alpha^2*beta``, ``alpha*qhat``, ``beta*dr``. The
constant term is ``1``. An *effect* is either an aerodynamic term of one coefficient
(``"Cl: alpha^2*beta"``) or a sensor / control-channel effect (``bias(alpha)``, ``scale(p)``,
``delay(da)``).
"""
from __future__ import annotations

import dataclasses
import difflib
import re
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from sid.errors import ModelError
from sid.model.reference import Reference

BASE_VARIABLES: tuple[str, ...] = (
    "alpha", "beta", "phat", "qhat", "rhat", "de", "da", "dr", "alphadot_hat", "vhat", "abs_de", "abs_da", "abs_dr",
)
"""Base variables in canonical factor order: rad, rad, the three nondimensional rates
``p b/(2V)``, ``q cbar/(2V)``, ``r b/(2V)``, surfaces in rad, ``alphadot cbar/(2V)``, ``V/V_ref``
and the surfaces' absolute deflections (rad, :data:`ABSOLUTE`), last so that every name without
them keeps its canonical spelling."""

ABSOLUTE: dict[str, str] = {"abs_de": "de", "abs_da": "da", "abs_dr": "dr"}
"""Base variable -> the surface deflection it is the absolute value of: the linear spline with its
knot at zero deflection (Hall, Gupta and Tyler's expansions may be splines). A surface's force is
even in its deflection about zero where the surface is symmetric (its drag least at zero, growing
either way), and a table or the flow itself changes slope there; a polynomial cannot follow the
corner, so a maneuver that crosses zero from a trim beside it gives the secant of the two sides as
the local derivative: on JSBSim's F-16, CX_de at the 5 deg trim (-1.4 deg of elevator) is +0.080 on
the trim's side and -0.095 past zero, and a +-4 deg maneuver estimated 0.02. With ``de`` and
``abs_de`` both in the model the two slopes are ``CX: de -+ CX: abs_de``. Where the records'
surface never crosses zero the absolute value is a copy of ``+-de``, and structure determination
does not offer it (:func:`sid.structure.determine.determine_structure`); where it is carried over
from a record that crossed zero (the design loop fits each flight on every term any flight
selected), it is held out of that record's fit (:func:`sid.structure.determine.inseparable_terms`,
:meth:`planner.loop._Session.on_one_model`)."""

COEFFICIENTS: tuple[str, ...] = ("CX", "CY", "CZ", "Cl", "Cm", "Cn", "CD", "CL")
"""Coefficient names: body axes ``CX CY CZ Cl Cm Cn``, or stability-axis ``CD`` and ``CL``."""

SENSOR_EFFECTS: tuple[str, ...] = ("bias", "scale", "delay")

REFERENCE_OFFSETS: dict[str, str] = {"alpha": "alpha_ref", "beta": "beta_ref"}
"""Base variable -> the key of a variables mapping holding its reference value (rad): in a term of
degree two or more the variable enters as its deviation from it (Hall, Gupta and Tyler's Eq. (1),
:mod:`sid.model.reference`). A mapping without the key expands about zero."""

_ORDER = {name: i for i, name in enumerate(BASE_VARIABLES)}
_FACTOR = re.compile(r"^([A-Za-z_][A-Za-z_0-9]*)(?:\^(-?\d+))?$")


def _nearest(name: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=0.5)
    return f"; did you mean '{close[0]}'?" if close else ""


@dataclasses.dataclass(frozen=True, order=True)
class Term:
    """A product of base variables with positive integer powers; ``Term(())`` is the constant ``1``.

    ``factors`` is a tuple of ``(variable, power)`` in canonical order.
    """

    factors: tuple[tuple[str, int], ...] = ()

    @property
    def name(self) -> str:
        """The canonical spelling, e.g. ``alpha^2*beta``; ``1`` for the constant."""
        if not self.factors:
            return "1"
        return "*".join(v if k == 1 else f"{v}^{k}" for v, k in self.factors)

    def __str__(self) -> str:
        return self.name

    @property
    def variables(self) -> tuple[str, ...]:
        return tuple(v for v, _ in self.factors)

    @property
    def degree(self) -> int:
        return sum(k for _, k in self.factors)

    def power(self, variable: str) -> int:
        return dict(self.factors).get(variable, 0)

    def evaluate(self, variables: Mapping[str, np.ndarray]) -> np.ndarray:
        """The term's value from arrays of base variables (any common shape).

        In a term of degree two or more, ``alpha`` and ``beta`` are deviations from the reference
        values the mapping holds under :data:`REFERENCE_OFFSETS` (none: about zero).
        """
        if not self.factors:
            return np.ones(np.broadcast_shapes(*(np.shape(v) for v in variables.values())))
        value = None
        about_reference = self.degree >= 2
        for var, k in self.factors:
            try:
                x = variables[var]
            except KeyError:
                raise ModelError(f"term '{self.name}' needs the variable '{var}', which is not available") from None
            if about_reference and var in REFERENCE_OFFSETS:
                x = x - variables.get(REFERENCE_OFFSETS[var], 0.0)
            x = x if k == 1 else x**k
            value = x if value is None else value * x
        return np.asarray(value, dtype=float)

    def times(self, other: Term) -> Term:
        """The product of two terms, in canonical order."""
        powers = dict(self.factors)
        for v, k in other.factors:
            powers[v] = powers.get(v, 0) + k
        return Term(tuple(sorted(powers.items(), key=lambda f: _ORDER[f[0]])))


CONSTANT = Term(())


def parse_term(text: str) -> Term:
    """Parse a term name such as ``alpha^2*beta`` into its canonical :class:`Term`.

    Factors may be given in any order and repeated (``beta*alpha*alpha`` is ``alpha^2*beta``);
    an unknown variable gets an error with the nearest valid name.
    """
    if not isinstance(text, str):
        raise ModelError(f"a term must be a string, got {text!r}")
    spelled = text.replace(" ", "")
    if spelled == "1":
        return CONSTANT
    if not spelled:
        raise ModelError("an empty term name (the constant term is written '1')")
    powers: dict[str, int] = {}
    for factor in spelled.split("*"):
        match = _FACTOR.match(factor)
        if not match:
            raise ModelError(f"term '{text}': '{factor}' is not a variable or variable^power")
        var, power = match.group(1), int(match.group(2) or 1)
        if var not in _ORDER:
            raise ModelError(
                f"term '{text}': unknown variable '{var}'{_nearest(var, BASE_VARIABLES)} "
                f"(variables: {', '.join(BASE_VARIABLES)})"
            )
        if power < 1:
            raise ModelError(f"term '{text}': the power of '{var}' must be a positive integer, got {power}")
        powers[var] = powers.get(var, 0) + power
    return Term(tuple(sorted(powers.items(), key=lambda f: _ORDER[f[0]])))


def canonical(text: str) -> str:
    """The canonical spelling of a term name."""
    return parse_term(text).name


def parse_coefficient(name: str) -> str:
    """Validate a coefficient name (``CX CY CZ Cl Cm Cn CD CL``)."""
    if name not in COEFFICIENTS:
        raise ModelError(f"unknown coefficient '{name}'{_nearest(name, COEFFICIENTS)} (coefficients: {', '.join(COEFFICIENTS)})")
    return name


@dataclasses.dataclass(frozen=True)
class AeroEffect:
    """An aerodynamic term of one coefficient, written ``"COEF: TERM"``."""

    coefficient: str
    term: Term

    @property
    def name(self) -> str:
        return f"{self.coefficient}: {self.term.name}"

    def __str__(self) -> str:
        return self.name


@dataclasses.dataclass(frozen=True)
class SensorEffect:
    """A sensor or control-channel error: ``bias(CH)``, ``scale(CH)`` or ``delay(CH)``."""

    kind: str
    channel: str

    @property
    def name(self) -> str:
        return f"{self.kind}({self.channel})"

    def __str__(self) -> str:
        return self.name


Effect = AeroEffect | SensorEffect

_SENSOR = re.compile(r"^\s*([a-z]+)\s*\(\s*([A-Za-z_][A-Za-z_0-9]*)\s*\)\s*$")


def parse_effect(text: str) -> Effect:
    """Parse ``"Cl: alpha^2*beta"``, ``"bias(alpha)"``, ``"scale(p)"`` or ``"delay(da)"``."""
    sensor = _SENSOR.match(text)
    if sensor:
        kind, channel = sensor.groups()
        if kind not in SENSOR_EFFECTS:
            raise ModelError(f"effect '{text}': unknown kind '{kind}'{_nearest(kind, SENSOR_EFFECTS)} (kinds: {', '.join(SENSOR_EFFECTS)})")
        return SensorEffect(kind, channel)
    if ":" not in text:
        raise ModelError(f"effect '{text}' is neither 'COEF: TERM' (e.g. 'Cl: alpha^2*beta') nor bias/scale/delay(CH)")
    coef, term = (part.strip() for part in text.split(":", 1))
    return AeroEffect(parse_coefficient(coef), parse_term(term))


def aero_variables(
    *,
    alpha: np.ndarray,
    beta: np.ndarray,
    p: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    V: np.ndarray,
    de: np.ndarray,
    da: np.ndarray,
    dr: np.ndarray,
    b: float,
    cbar: float,
    reference: Reference,
    alphadot: np.ndarray | None = None,
    rate_speed: float | None = None,
) -> dict[str, np.ndarray]:
    """The base variables of the grammar from physical quantities (rad, rad/s, m/s, m).

    Arrays broadcast against each other. ``alphadot`` (rad/s) defaults to zero. ``vhat`` divides
    by the reference speed, ``abs_de abs_da abs_dr`` are the surfaces' absolute values, and the reference angles ride along under :data:`REFERENCE_OFFSETS`
    for the terms of degree two or more. The nondimensional rates divide by the airspeed ``V``,
    or by ``rate_speed`` (m/s) when given (a model whose ``rate_speed`` is its reference speed).
    """
    half_over_v = 0.5 / (V if rate_speed is None else rate_speed)
    return {
        "alpha": alpha,
        "beta": beta,
        "phat": p * b * half_over_v,
        "qhat": q * cbar * half_over_v,
        "rhat": r * b * half_over_v,
        "de": de,
        "da": da,
        "dr": dr,
        "alphadot_hat": (0.0 if alphadot is None else alphadot) * cbar * half_over_v,
        "vhat": V / reference.V,
        **{name: np.abs(surface) for name, surface in (("abs_de", de), ("abs_da", da), ("abs_dr", dr))},
        REFERENCE_OFFSETS["alpha"]: reference.alpha,
        REFERENCE_OFFSETS["beta"]: reference.beta,
    }


def regressor_matrix(terms: Sequence[Term], variables: Mapping[str, np.ndarray], shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Stack the terms' values on a new last axis: shape ``variables' shape + (len(terms),)``.

    ``shape`` is the common shape of the variables when the caller knows it (saves the look-up).
    """
    if shape is None:
        used = {v for term in terms for v in term.variables} or set(variables)
        shape = np.broadcast_shapes(*(np.shape(variables[v]) for v in used if v in variables))
    X = np.empty(shape + (len(terms),))
    for j, term in enumerate(terms):
        X[..., j] = term.evaluate(variables) if term.factors else 1.0
    return X
