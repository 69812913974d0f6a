"""Aerodynamic models: the polynomial identification model and gridded truth tables.

Both map the base variables of :mod:`sid.model.terms` (``alpha``, ``beta``, ``phat``, ... as arrays of
any common shape) to the six body-axis coefficients ``CX CY CZ Cl Cm Cn``, so the simulator never
needs to know which kind it flies.
"""
from __future__ import annotations

import abc
import dataclasses
from collections.abc import Mapping

import numpy as np

from sid.errors import ModelError
from sid.model.spec import ModelSpec
from sid.model.reference import Reference, decide_reference
from sid.model.terms import regressor_matrix

BODY_COEFFICIENTS: tuple[str, ...] = ("CX", "CY", "CZ", "Cl", "Cm", "Cn")

MEASURED_PREFIX = "measured_"
"""Variables named ``measured_CX`` etc. carry a coefficient taken from the record (for a
coefficient the model does not declare), as SIDPAC's nonlinear output-error does."""


class AeroModel(abc.ABC):
    """Maps base variables to body-axis force and moment coefficients.

    Attributes
    ----------
    uses_alphadot : bool
        Whether the model reads ``alphadot_hat`` (the simulator then solves for alpha-dot).
    reference : :class:`~sid.model.reference.Reference`
        The point the polynomial terms expand about and the speed ``vhat`` divides by.
    rate_speed : float or None
        The speed the nondimensional rates divide by, m/s; None: the airspeed.
    alpha_range, beta_range : (low, high) in rad, or None
        Where the model is valid (a table's grid); a simulation leaving it is stopped.
    """

    uses_alphadot: bool = False
    reference: Reference = Reference()
    rate_speed: float | None = None
    alpha_range: tuple[float, float] | None = None
    beta_range: tuple[float, float] | None = None

    @property
    def V_ref(self) -> float:
        """The speed ``vhat`` divides by, m/s."""
        return self.reference.V

    @abc.abstractmethod
    def __call__(self, variables: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Return ``CX CY CZ Cl Cm Cn`` with the common shape of ``variables``' arrays."""


def stability_to_body(cd: np.ndarray, cl: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(CX, CZ)`` from drag (positive aft) and lift (positive up) in stability axes."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    return -cd * ca + cl * sa, -cd * sa - cl * ca


class PolynomialAero(AeroModel):
    """The identification model: each coefficient a linear combination of its terms.

    Parameters
    ----------
    spec : the model file's coefficients and terms.
    theta : parameter values in the order of ``spec.parameter_names``, shape ``(p,)`` or
        ``(batch, p)`` (one parameter set per trajectory, for batched sensitivities).
    reference : the point the terms expand about and the speed ``vhat`` divides by
        (:mod:`sid.model.reference`); None: the model file's values, alpha and beta zero where it gives
        none. A model whose terms use ``vhat`` needs a reference speed from one or the other.

    A body coefficient the model does not declare is read from a ``measured_<C>`` variable when
    one is given, else zero. ``CD``/``CL`` are converted to ``CX``/``CZ``.
    """

    def __init__(self, spec: ModelSpec, theta: np.ndarray | None = None, reference: Reference | None = None) -> None:
        self.spec = spec
        self.parameter_names = spec.parameter_names
        self.n_params = len(self.parameter_names)
        self.theta = np.zeros(self.n_params) if theta is None else np.asarray(theta, dtype=float)
        if self.theta.shape[-1] != self.n_params:
            raise ModelError(f"{spec.source}: {self.theta.shape[-1]} parameter values for {self.n_params} parameters")
        # Each distinct term is evaluated once; the parameters scatter into a (terms x coefficients)
        # weight matrix built here, once per parameter set, not at every evaluation.
        self._coefficients = list(spec.coefficients)
        self._terms = list(dict.fromkeys(t for c in spec.coefficients.values() for t in c.terms))
        rows = [self._terms.index(t) for c in spec.coefficients.values() for t in c.terms]
        cols = [k for k, c in enumerate(spec.coefficients.values()) for _ in c.terms]
        self._weights = np.zeros(self.theta.shape[:-1] + (len(self._terms), len(self._coefficients)))
        self._weights[..., rows, cols] = self.theta
        self._term_of, self._coefficient_of = np.array(rows, dtype=int), np.array(cols, dtype=int)
        self._shifts: np.ndarray | None = None
        used = {v for t in self._terms for v in t.variables}
        self._used = sorted(used) or ["alpha"]
        self.uses_alphadot = "alphadot_hat" in used
        if reference is None:
            if "vhat" in used and spec.reference_V is None:
                raise ModelError(f"{spec.source}: the model uses 'vhat' but no reference speed is set ([model] reference = {{V = ...}})")
            if spec.rate_speed == "reference" and spec.reference_V is None:
                raise ModelError(f"{spec.source}: the rates divide by the reference speed, but none is set ([model] reference = {{V = ...}})")
            reference = decide_reference(spec.reference_alpha or 0.0, spec.reference_beta or 0.0, spec.reference_V, [])
        self.reference = reference
        self.rate_speed = spec.rate_speed_for(reference.V)

    def with_parameters(self, theta: np.ndarray) -> PolynomialAero:
        """The same model with other parameter values (``(p,)`` or ``(batch, p)``)."""
        return PolynomialAero(self.spec, theta, self.reference)

    def shifted(self, shifts: np.ndarray) -> PolynomialAero:
        """This model (one parameter set) evaluated as rows on the first axis of the variables, row
        ``k`` with its declared coefficients (:attr:`coefficient_names`) shifted by ``shifts[k]``
        (``(rows, n_coefficients)``): the steps that give derivatives by the coefficients, from
        which :meth:`by_parameters` gives those by the parameters."""
        if self.theta.ndim != 1:
            raise ModelError(f"{self.spec.source}: only one parameter set can be shifted")
        model = PolynomialAero(self.spec, self.theta, self.reference)
        model._shifts = np.asarray(shifts, dtype=float)
        return model

    @property
    def coefficient_names(self) -> list[str]:
        """The declared coefficients, in the model file's order (``CD``/``CL`` before conversion)."""
        return list(self._coefficients)

    def by_parameters(self, by_coefficients: np.ndarray, variables: Mapping[str, np.ndarray]) -> np.ndarray:
        """Derivatives ``(..., k, p)`` by the parameters from those by the declared coefficients
        (``(..., k, n_coefficients)``) at ``variables`` (shape ``...``): each coefficient is linear in
        its parameters, so a parameter's derivative is its coefficient's times its term's value.
        (Exact where the variables do not depend on the parameters themselves, as ``alphadot_hat``
        does when alpha-dot is solved from the forces.)"""
        shape = by_coefficients.shape[:-2]
        X = regressor_matrix(self._terms, variables, shape)
        return by_coefficients[..., self._coefficient_of] * X[..., None, self._term_of]

    def __call__(self, variables: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        shape = np.broadcast_shapes(np.shape(variables["alpha"]), *(np.shape(variables[v]) for v in self._used))
        X = regressor_matrix(self._terms, variables, shape)
        if self._weights.ndim == 3:  # one parameter set per trajectory, batch on X's first axis
            values = np.einsum("b...u,buc->b...c", X, self._weights)
        else:
            values = X @ self._weights
        if self._shifts is not None:
            values = values + self._shifts.reshape(self._shifts.shape[:1] + (1,) * (values.ndim - 2) + self._shifts.shape[1:])
        declared = {name: values[..., k] for k, name in enumerate(self._coefficients)}
        if "CD" in declared or "CL" in declared:
            zero = np.zeros_like(values[..., 0])
            cx, cz = stability_to_body(declared.pop("CD", zero), declared.pop("CL", zero), variables["alpha"])
            declared["CX"], declared["CZ"] = cx, cz
        # Undeclared coefficients stay unbroadcast (a number or a measured series): the equations broadcast.
        return {c: declared[c] if c in declared else np.asarray(variables.get(MEASURED_PREFIX + c, 0.0)) for c in BODY_COEFFICIENTS}


@dataclasses.dataclass
class TableAero(AeroModel):
    """Gridded aerodynamic coefficients, interpolated linearly (the truth models' form).

    ``C = static(alpha, beta) + sum_ctrl control[ctrl](alpha, ctrl) + sum_rate damping[rate](alpha) * rate``
    for every body coefficient at once.

    Attributes
    ----------
    alpha : grid of angle of attack, rad, increasing.
    beta : grid of sideslip, rad, increasing.
    static : ``(len(alpha), len(beta), 6)`` static coefficients.
    controls : control name (``de``, ``da``, ``dr``) -> (deflection grid in rad, table of shape
        ``(len(alpha), len(grid), 6)``): the coefficient increments of the deflection.
    damping : rate name (``phat``, ``qhat``, ``rhat``) -> ``(len(alpha), 6)`` derivatives with
        respect to the nondimensional rate.
    name : str

    Outside the grids the tables are extrapolated linearly; the simulator stops a trajectory whose
    angle of attack or sideslip leaves the grid range (:attr:`alpha_range`, :attr:`beta_range`).
    """

    alpha: np.ndarray
    beta: np.ndarray
    static: np.ndarray
    controls: Mapping[str, tuple[np.ndarray, np.ndarray]]
    damping: Mapping[str, np.ndarray]
    name: str = "table"

    def __post_init__(self) -> None:
        shape = (len(self.alpha), len(self.beta), len(BODY_COEFFICIENTS))
        if self.static.shape != shape:
            raise ModelError(f"table '{self.name}': static table has shape {self.static.shape}, expected {shape}")
        grids = [("alpha", self.alpha), ("beta", self.beta)] + [(c, g) for c, (g, _) in self.controls.items()]
        for grid_name, grid in grids:
            step = np.diff(grid)
            if len(grid) < 2 or np.any(step <= 0.0) or np.ptp(step) > 1e-9 * step[0]:
                raise ModelError(f"table '{self.name}': the {grid_name} grid must increase in equal steps")
        self._rates = list(self.damping)
        self._damping = np.stack([self.damping[r] for r in self._rates], axis=-1)  # (n_alpha, 6, n_rates)
        # Every (alpha, x) table flattened into one array, so one gather serves all of them.
        self._second = ["beta"] + list(self.controls)
        tables = [self.static] + [t for _, t in self.controls.values()]
        second_grids = [self.beta] + [g for g, _ in self.controls.values()]
        widths = np.array([len(g) for g in second_grids])
        self._widths = widths[:, None]
        self._offsets = np.cumsum(np.r_[0, len(self.alpha) * widths[:-1]])[:, None]
        self._stack = np.concatenate([t.reshape(-1, len(BODY_COEFFICIENTS)) for t in tables])
        self._grid0 = np.array([g[0] for g in second_grids])[:, None]
        self._step = np.array([g[1] - g[0] for g in second_grids])[:, None]
        self.alpha_range = (float(self.alpha[0]), float(self.alpha[-1]))
        self.beta_range = (float(self.beta[0]), float(self.beta[-1]))

    def __call__(self, variables: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        alpha = np.asarray(variables["alpha"], dtype=float)
        shape = alpha.shape
        ia, wa = _cell(alpha.reshape(-1), self.alpha[0], self.alpha[1] - self.alpha[0], len(self.alpha))
        second = np.stack([_flat(variables[name], shape) for name in self._second])  # (n_tables, n)
        j, wj = _cell(second, self._grid0, self._step, self._widths)
        corner = self._offsets + ia * self._widths + j
        index = np.stack([corner, corner + 1, corner + self._widths, corner + self._widths + 1])
        weight = np.stack([(1.0 - wa) * (1.0 - wj), (1.0 - wa) * wj, wa * (1.0 - wj), wa * wj])
        total = np.einsum("ctn,ctnk->nk", weight, self._stack[index])
        wa1 = wa[:, None, None]
        damping = (1.0 - wa1) * self._damping[ia] + wa1 * self._damping[ia + 1]
        rates = np.stack([_flat(variables[rate], shape) for rate in self._rates], axis=-1)  # (n, n_rates)
        total += np.einsum("nkr,nr->nk", damping, rates)
        return {c: total[:, i].reshape(shape) for i, c in enumerate(BODY_COEFFICIENTS)}


# Linear interpolation by hand on equal-step grids: scipy's RegularGridInterpolator spends about
# 75 us a call checking its input, which made table lookups 80 % of a simulation's time (profiled).
def _flat(values: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return values.reshape(-1) if values.shape == shape else np.broadcast_to(values, shape).reshape(-1)


def _cell(x: np.ndarray, start, step, size) -> tuple[np.ndarray, np.ndarray]:
    """Lower grid index and weight of the upper one; outside the grid the end cells extrapolate."""
    position = (x - start) / step
    i = np.minimum(np.maximum(position.astype(np.intp), 0), size - 2)
    return i, position - i
