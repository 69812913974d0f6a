"""The identification model file (TOML) of ``shared/spec/interface.md`` section 2.

A :class:`ModelSpec` says which states are integrated (the others are read from the record),
which outputs the likelihood fits, and for each force and moment coefficient which terms it holds
(``terms``) and which structure determination may add (``candidates``).
"""
from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sid.errors import ModelError
from sid.files import read_toml
from sid.terms import CONSTANT, AeroEffect, Term, parse_coefficient, parse_term

STATES: tuple[str, ...] = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h")
OUTPUTS: tuple[str, ...] = STATES + ("ax", "ay", "az", "pdot", "qdot", "rdot")


@dataclasses.dataclass(frozen=True)
class CoefficientSpec:
    """One coefficient: the terms it always holds (constant first) and the candidates offered."""

    name: str
    terms: tuple[Term, ...]
    candidates: tuple[Term, ...] = ()


@dataclasses.dataclass(frozen=True)
class ModelSpec:
    """An identification model.

    Attributes
    ----------
    name : str
    states : states integrated by the equations of motion; every other state is read from the record.
    outputs : channels the likelihood fits.
    coefficients : coefficient name -> :class:`CoefficientSpec`, in file order.
    reference_V : the speed ``vhat`` divides by, m/s; ``None`` means the record's mean airspeed.
    fit_initial_state : estimate the initial values of the integrated states.
    output_bias : outputs that get an estimated constant bias.
    source : the file it came from, for messages.
    """

    name: str
    states: tuple[str, ...]
    outputs: tuple[str, ...]
    coefficients: Mapping[str, CoefficientSpec]
    reference_V: float | None = None
    fit_initial_state: bool = False
    output_bias: tuple[str, ...] = ()
    source: str = "<model>"

    def __post_init__(self) -> None:
        where = self.source
        for state in self.states:
            if state not in STATES:
                raise ModelError(f"{where}: unknown state '{state}' in [model] states (states: {', '.join(STATES)})")
        for out in self.outputs:
            if out not in OUTPUTS:
                raise ModelError(f"{where}: unknown output '{out}' in [model] outputs (outputs: {', '.join(OUTPUTS)})")
        for out in self.output_bias:
            if out not in self.outputs:
                raise ModelError(f"{where}: output_bias names '{out}', which is not among the outputs")
        names = set(self.coefficients)
        if "CD" in names and "CX" in names or "CL" in names and "CZ" in names:
            raise ModelError(f"{where}: write the longitudinal forces either as CX/CZ (body) or as CD/CL (stability), not both")
        if self.reference_V is not None and not self.reference_V > 0.0:
            raise ModelError(f"{where}: reference V must be positive, got {self.reference_V}")

    # -- construction ---------------------------------------------------------------------
    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> ModelSpec:
        return cls.from_dict(read_toml(path, "model file", ModelError), source=str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "<model>") -> ModelSpec:
        model = data.get("model")
        if not isinstance(model, Mapping):
            raise ModelError(f"{source}: the [model] table is missing")
        for key in ("states", "outputs"):
            if not isinstance(model.get(key), list) or not all(isinstance(s, str) for s in model[key]):
                raise ModelError(f"{source}: [model] {key} must be a list of channel names")
        coefficients_raw = data.get("coefficients")
        if not isinstance(coefficients_raw, Mapping) or not coefficients_raw:
            raise ModelError(f"{source}: no [coefficients.*] tables; declare at least one coefficient")
        coefficients = {}
        for coef, table in coefficients_raw.items():
            parse_coefficient(coef)
            if not isinstance(table, Mapping):
                raise ModelError(f"{source}: [coefficients.{coef}] must be a table with 'terms' and 'candidates'")
            unknown = set(table) - {"terms", "candidates"}
            if unknown:
                raise ModelError(f"{source}: [coefficients.{coef}] has unknown key(s) {', '.join(sorted(unknown))} (keys: terms, candidates)")
            terms = _terms(table.get("terms", []), f"{source}: [coefficients.{coef}] terms")
            candidates = _terms(table.get("candidates", []), f"{source}: [coefficients.{coef}] candidates")
            both = set(terms) & set(candidates)
            if both:
                raise ModelError(f"{source}: [coefficients.{coef}] lists {', '.join(t.name for t in both)} both as a term and as a candidate")
            candidates = tuple(c for c in candidates if c != CONSTANT)
            coefficients[coef] = CoefficientSpec(coef, (CONSTANT,) + tuple(t for t in terms if t != CONSTANT), candidates)
        reference = model.get("reference", {})
        if not isinstance(reference, Mapping) or set(reference) - {"V"}:
            raise ModelError(f"{source}: [model] reference must be a table like {{V = 104.67}}")
        output_bias = model.get("output_bias", [])
        if not isinstance(output_bias, list):
            raise ModelError(f"{source}: [model] output_bias must be a list of outputs")
        unknown = set(model) - {"name", "states", "outputs", "reference", "fit_initial_state", "output_bias"}
        if unknown:
            raise ModelError(f"{source}: [model] has unknown key(s) {', '.join(sorted(unknown))}")
        return cls(
            name=str(model.get("name", Path(source).stem)),
            states=tuple(model["states"]),
            outputs=tuple(model["outputs"]),
            coefficients=coefficients,
            reference_V=float(reference["V"]) if "V" in reference else None,
            fit_initial_state=bool(model.get("fit_initial_state", False)),
            output_bias=tuple(output_bias),
            source=source,
        )

    # -- views ------------------------------------------------------------------------------
    @property
    def parameters(self) -> list[AeroEffect]:
        """Every aerodynamic parameter, coefficient by coefficient, constant first."""
        return [AeroEffect(c.name, t) for c in self.coefficients.values() for t in c.terms]

    @property
    def parameter_names(self) -> list[str]:
        """``"COEF: TERM"`` of every parameter, in the order of :attr:`parameters`."""
        return [p.name for p in self.parameters]

    def with_terms(self, terms: Mapping[str, Iterable[Term]]) -> ModelSpec:
        """A copy whose coefficients hold exactly ``terms`` (constant kept first); candidates left over stay."""
        coefficients = dict(self.coefficients)
        for coef, chosen in terms.items():
            chosen = tuple(t for t in chosen if t != CONSTANT)
            old = coefficients.get(coef, CoefficientSpec(parse_coefficient(coef), (CONSTANT,)))
            coefficients[coef] = CoefficientSpec(
                coef, (CONSTANT,) + chosen, tuple(c for c in old.candidates if c not in chosen)
            )
        return dataclasses.replace(self, coefficients=coefficients)

    def with_effect(self, effect: AeroEffect) -> ModelSpec:
        """A copy with one more aerodynamic term."""
        old = self.coefficients.get(effect.coefficient, CoefficientSpec(effect.coefficient, (CONSTANT,)))
        if effect.term in old.terms:
            return self
        return self.with_terms({effect.coefficient: old.terms[1:] + (effect.term,)})


def _terms(raw: Any, where: str) -> tuple[Term, ...]:
    if not isinstance(raw, list):
        raise ModelError(f"{where} must be a list of term names")
    seen: dict[Term, str] = {}
    for text in raw:
        try:
            term = parse_term(text)
        except ModelError as err:
            raise ModelError(f"{where}: {err}") from None
        if term in seen:
            raise ModelError(f"{where}: '{text}' repeats '{seen[term]}'")
        seen[term] = text
    return tuple(seen)


def read_model(path: str | os.PathLike[str]) -> ModelSpec:
    """Read a model file (see :class:`ModelSpec`)."""
    return ModelSpec.read(path)

