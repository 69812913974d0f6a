"""The parameter vector the maximum-likelihood estimators share, and their damped Gauss-Newton step.

Output-error (:class:`~sid.estimation.output_error.OutputError`) and filter-error
(:class:`~sid.estimation.filter_error.FilterError`) estimate the same model quantities across one or
more records, in one order (:class:`ParameterLayout`):

1. the aerodynamic parameters, in ``spec.parameter_names`` order (each in its coefficient's unit
   per unit of its term);
2. with ``spec.fit_initial_state``, each record's initial integrated states ``x0[<state>]`` (the
   state's unit: m/s, rad, rad/s, m);
3. each record's output biases ``bias(<output>)`` (the output's unit).

Each quantity is a :class:`ParameterId`; its string (``"Cm: alpha"``, ``"x0[q] #2"``, ``"bias(ay)"``)
is for display and JSON only: per-record names carry `` #k`` (k from 1) when there are several
records. Filter-error appends its noise statistics after these, so the layout's methods take such
trailing names as ``extra``.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from sid.errors import EstimationError
from sid.estimation.record_model import RecordModel
from sid.estimation.information import Information
from sid.model.spec import ModelSpec

LINE_SEARCH = (1.0, 0.5, 0.25, 0.1)
"""Fractions of a Gauss-Newton step a line search tries, the full step first: far from the optimum
the quadratic model overshoots, and the shorter steps are flown together as one batch."""


KINDS = ("aero", "x0", "bias", "process_noise", "noise_variance", "end_change")
"""What an estimated quantity is: an aerodynamic parameter, a record's initial state or output bias,
or an estimator's own (filter error's process noise and noise variances, the frequency domain's
end change)."""


@dataclasses.dataclass(frozen=True)
class ParameterId:
    """Which quantity a parameter vector's element is.

    Attributes
    ----------
    kind : one of :data:`KINDS`.
    name : ``"COEF: TERM"`` for an aerodynamic parameter, else the state or output it belongs to.
    record : the record (from 0) a per-record quantity belongs to, None when the fit has one record
        or the quantity is shared by all.
    """

    kind: str
    name: str
    record: int | None = None

    def __str__(self) -> str:
        """The name people read and JSON keys carry: ``"Cm: alpha"``, ``"x0[q] #2"``, ``"bias(ay)"``."""
        if self.kind == "aero":
            text = self.name
        elif self.kind == "bias":
            text = f"bias({self.name})"
        else:
            text = f"{self.kind}[{self.name}]"
        return text if self.record is None else f"{text} #{self.record + 1}"

    def of_record(self, k: int) -> bool:
        """Whether the quantity applies to record ``k`` (from 0): a shared one applies to all."""
        return self.record is None or self.record == k


def per_record(kind: str, names: Sequence[str], n_records: int) -> list[ParameterId]:
    """``kind`` quantities of ``names`` for each of ``n_records`` records, record by record (no
    record index with one record, as its names carry no suffix)."""
    return [ParameterId(kind, n, k if n_records > 1 else None) for k in range(n_records) for n in names]


class ParameterLayout:
    """Where each estimated quantity of ``spec`` sits in the parameter vector over ``models``.

    Parameters
    ----------
    spec : the model (its ``fit_initial_state`` and ``output_bias`` decide what is estimated).
    models : the model along each record; their ``x0`` (read when a vector is split or started)
        hold the initial states that are not estimated and start those that are.
    bounds : parameter name -> (low, high), in the parameter's unit.

    Attributes
    ----------
    ids : every parameter's :class:`ParameterId`, in the vector's order.
    names : their strings.
    scales : per parameter, its typical size (its unit), the floor of a relative difference step:
        1 for the aerodynamic parameters, ``max(|x0|, 0.01)`` for an initial state, and for a bias
        ``max(std(output), 1e-3)`` over the record (a parameter near zero still gets a step the
        outputs notice).

    Estimators that estimate more than the layout (filter-error's process noise and noise
    variances) put those after it in their vector; ``extra`` names them to :meth:`start`,
    :meth:`box` and :meth:`require_identifiable`, and :meth:`split` ignores them.
    """

    def __init__(
        self, spec: ModelSpec, models: Sequence[RecordModel], bounds: Mapping[str, tuple[float, float]] | None = None
    ) -> None:
        self.spec = spec
        self.models = list(models)
        self.bounds = dict(bounds or {})
        ids = [ParameterId("aero", n) for n in spec.parameter_names]
        scales = [1.0] * len(ids)
        if spec.fit_initial_state:
            ids += per_record("x0", spec.states, len(self.models))
            scales += [max(abs(v), 0.01) for m in self.models for v in m.x0]
        ids += per_record("bias", spec.output_bias, len(self.models))
        scales += [max(float(np.std(m.measured[:, spec.outputs.index(out)])), 1e-3)
                   for m in self.models for out in spec.output_bias]
        self.ids = ids
        self.names = [str(i) for i in ids]
        self.scales = np.array(scales)

    def split(self, theta: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per record, for parameter vectors ``theta`` (``(P,)`` or ``(B, P)``, columns past the
        layout's ignored): aerodynamic parameters ``(B, p)``, initial states ``(B, n_s)`` (the
        record's ``x0`` when not estimated) and output biases ``(B, n_out)`` (zero on outputs
        without a bias), the arguments of a simulation or filter run along the record."""
        theta = np.atleast_2d(theta)
        p = len(self.spec.parameter_names)
        bias_idx = [self.spec.outputs.index(o) for o in self.spec.output_bias]
        out = []
        for m, (x0_cols, bias_cols) in zip(self.models, self.columns()):
            x0 = theta[:, x0_cols] if len(x0_cols) else np.tile(m.x0, (theta.shape[0], 1))
            bias = np.zeros((theta.shape[0], len(self.spec.outputs)))
            bias[:, bias_idx] = theta[:, bias_cols]
            out.append((theta[:, :p], x0, bias))
        return out

    def columns(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per record, where its own quantities sit in the vector: the indices of its initial states
        (empty unless ``spec.fit_initial_state``) and of its output biases (``spec.output_bias``
        order); the aerodynamic parameters are the first ``len(spec.parameter_names)`` of every record."""
        p = len(self.spec.parameter_names)
        ns = len(self.spec.states) if self.spec.fit_initial_state else 0
        nb = len(self.spec.output_bias)
        biases = p + ns * len(self.models)
        return [(np.arange(p + k * ns, p + (k + 1) * ns), np.arange(biases + k * nb, biases + (k + 1) * nb))
                for k in range(len(self.models))]

    def start(self, start: Mapping[str, float] | np.ndarray | None, extra: Sequence[str] = ()) -> np.ndarray:
        """The start vector (``len(names) + len(extra)``): the values ``start`` gives, by name or as an
        array of the aerodynamic parameters or of every parameter; else zero, and each record's
        first sample for the initial states (so a start that names only the aerodynamic
        parameters, such as a regression's, starts from the data).

        Raises :class:`~sid.errors.EstimationError` for a name not in the vector or an array of
        another length.
        """
        names = self.names + list(extra)
        p = len(self.spec.parameter_names)
        theta = np.zeros(len(names))
        if self.spec.fit_initial_state:
            theta[p:p + sum(len(m.x0) for m in self.models)] = np.concatenate([m.x0 for m in self.models])
        if start is None:
            return theta
        if isinstance(start, Mapping):
            unknown = set(start) - set(names)
            if unknown:
                raise EstimationError(f"start values for unknown parameters: {', '.join(sorted(unknown))}")
            for i, name in enumerate(names):
                theta[i] = start.get(name, theta[i])
            return theta
        start = np.asarray(start, dtype=float)
        if start.shape not in ((p,), (len(names),)):
            raise EstimationError(f"{start.shape[0]} start values for {p} aerodynamic parameters")
        theta[: len(start)] = start
        return theta

    def box(self, extra: Sequence[str] = ()) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds (each ``len(names) + len(extra)``, the parameters' units, infinite
        where ``bounds`` is silent) that the estimators project their steps into.

        Raises :class:`~sid.errors.EstimationError` for bounds on a name not in the vector, which is
        a misspelling that would otherwise leave the parameter free.
        """
        names = self.names + list(extra)
        unknown = set(self.bounds) - set(names)
        if unknown:
            raise EstimationError(f"bounds given for unknown parameters: {', '.join(sorted(unknown))}")
        low = np.array([self.bounds.get(n, (-np.inf, np.inf))[0] for n in names])
        high = np.array([self.bounds.get(n, (-np.inf, np.inf))[1] for n in names])
        return low, high

    def require_identifiable(self, M: np.ndarray, theta: np.ndarray, extra: Sequence[str] = ()) -> None:
        """Refuse a fit whose Fisher information ``M`` (``names + extra`` order, ``M_ij`` in
        1 / (unit_i unit_j)) cannot separate some parameters: the Gauss-Newton step along such a
        combination, and its Cramér-Rao bounds, would be set by noise. ``theta`` (the parameters'
        units) tells an unexcited parameter by its bound against its size
        (:meth:`~sid.estimation.information.Information.unidentifiable`).

        Raises :class:`~sid.errors.EstimationError` naming every weak combination and the records.
        """
        weak = Information.from_matrix(M, self.names + list(extra)).unidentifiable(theta)
        if weak:
            where = ", ".join(m.record.source for m in self.models)
            raise EstimationError(
                f"the data of {where} cannot separate " + "; nor ".join(w.describe() for w in weak)
                + ". Remove one of these parameters, fix it at a known value, or fly an input that excites it"
            )


def levenberg_marquardt_step(M: np.ndarray, g: np.ndarray, damping: float) -> np.ndarray:
    """The Levenberg-Marquardt step ``d`` of ``(M + damping diag(M)) d = g`` (``d`` in the parameters'
    units), for information ``M`` and gradient ``g = -dJ/dtheta``.

    ``M`` is scaled to a unit diagonal first, so the conditioning, and the meaning of the
    dimensionless ``damping`` (0: Gauss-Newton; large: a short steepest-descent step), do not depend
    on the parameters' units; a least-squares solve gives the minimum-norm step when ``M`` is
    singular. A parameter without information (a zero diagonal: an input the record holds at zero)
    does not move: scaled by a floor of its zero diagonal, the solve's round-off in its component
    had moved it to 1e140 in three steps.
    """
    informed = np.diag(M) > 0.0
    d = np.sqrt(np.diag(M)[informed])
    A = M[np.ix_(informed, informed)] / np.outer(d, d) + damping * np.eye(len(d))
    step = np.zeros(len(g))
    step[informed] = np.linalg.lstsq(A, g[informed] / d, rcond=1e-12)[0] / d
    return step
