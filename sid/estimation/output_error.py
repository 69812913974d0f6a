"""Output-error maximum likelihood: no process noise, measurement noise of unknown covariance.

The cost is ``det(R)`` with ``R`` the diagonal covariance of the residuals ``v = z - y(theta)``;
it is minimised by relaxation: with ``R`` fixed at the current residuals' covariance, a
Gauss-Newton step on ``J = 1/2 sum v^T R^-1 v`` with Levenberg-Marquardt damping, then ``R``
again. Sensitivities are central differences from ONE batched simulation of the 2p + 1 perturbed
parameter sets per record; the line search flies its candidate step lengths as one batch too.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from sid.errors import EstimationError
from sid.estimation.base import EstimationResult, Estimator, IterationLog, output_fits
from sid.estimation.record_model import RecordModel
from sid.information import Information, coloured_covariance
from sid.model import ModelSpec
from sid.record import FlightRecord

LINE_SEARCH = (1.0, 0.5, 0.25, 0.1)
"""Step lengths along a Gauss-Newton direction: the full one first, the shorter ones together (one
batch) when it fails."""


class OutputError(Estimator):
    """Output-error estimator of a :class:`~sid.model.ModelSpec`.

    Parameters
    ----------
    spec : the model (its ``fit_initial_state`` and ``output_bias`` are honoured).
    max_iter : Gauss-Newton iterations at most.
    tol : convergence when the relative change of ``det(R)`` falls below it and no parameter moves
        by more than ``step_tol`` of its Cramér-Rao bound (the statistically meaningful scale).
    step_tol : see ``tol``; 0.05 bound is far inside what the data can tell.
    bounds : parameter name -> (low, high); steps are projected into the box.
    log : called with one line per iteration (the CLI prints them with a progress bar).
    check_identifiable : refuse, with the combination named, a model the data cannot separate.
    """

    method = "output-error"

    def __init__(
        self,
        spec: ModelSpec,
        *,
        max_iter: int = 40,
        tol: float = 1e-5,
        step_tol: float = 0.05,
        bounds: Mapping[str, tuple[float, float]] | None = None,
        log: Callable[[str], None] | None = None,
        check_identifiable: bool = True,
    ) -> None:
        self.spec = spec
        self.max_iter = max_iter
        self.tol = tol
        self.step_tol = step_tol
        self.bounds = dict(bounds or {})
        self.log = log
        self.check_identifiable = check_identifiable

    # -- parameter layout -------------------------------------------------------------------
    def _layout(self, models: Sequence[RecordModel]) -> tuple[list[str], np.ndarray]:
        names = list(self.spec.parameter_names)
        suffix = (lambda k: f" #{k + 1}") if len(models) > 1 else (lambda k: "")
        scales = [1.0] * len(names)
        if self.spec.fit_initial_state:
            for k, m in enumerate(models):
                names += [f"x0[{s}]{suffix(k)}" for s in self.spec.states]
                scales += [max(abs(v), 0.01) for v in m.x0]
        for k, m in enumerate(models):
            for out in self.spec.output_bias:
                names.append(f"bias({out}){suffix(k)}")
                scales.append(max(float(np.std(m.measured[:, self.spec.outputs.index(out)])), 1e-3))
        return names, np.array(scales)

    def _split(self, theta: np.ndarray, models: Sequence[RecordModel]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per record: aerodynamic parameters ``(B, p)``, initial states ``(B, n_s)``, output biases ``(B, n_out)``."""
        theta = np.atleast_2d(theta)
        p = len(self.spec.parameter_names)
        ns, nb = len(self.spec.states), len(self.spec.output_bias)
        pos = p
        x0s = []
        for m in models:
            if self.spec.fit_initial_state:
                x0s.append(theta[:, pos:pos + ns])
                pos += ns
            else:
                x0s.append(np.tile(m.x0, (theta.shape[0], 1)))
        out = []
        bias_idx = [self.spec.outputs.index(o) for o in self.spec.output_bias]
        for m, x0 in zip(models, x0s):
            bias = np.zeros((theta.shape[0], len(self.spec.outputs)))
            bias[:, bias_idx] = theta[:, pos:pos + nb]
            pos += nb
            out.append((theta[:, :p], x0, bias))
        return out

    def _outputs(self, theta: np.ndarray, models: Sequence[RecordModel], *, departures: bool = False) -> list[np.ndarray]:
        """Model outputs ``(B, n, n_out)`` per record for parameter sets ``theta`` (``(B, P)``).

        A departed trajectory raises :class:`_Diverged`, or with ``departures`` is left as NaN.
        """
        result = []
        for m, (aero, x0, bias) in zip(models, self._split(theta, models)):
            flight = m.fly(aero, x0)
            if flight.diverged.any() and not departures:
                raise _Diverged(np.flatnonzero(flight.diverged), m)
            result.append(flight.outputs + bias[:, None, :])
        return result

    # -- fitting --------------------------------------------------------------------------------
    def fit(
        self,
        records: FlightRecord | Sequence[FlightRecord],
        start: Mapping[str, float] | np.ndarray | None = None,
        *,
        initial_states: Sequence[Mapping[str, float]] | None = None,
    ) -> OutputError:
        """Estimate from ``records`` starting at ``start``.

        ``initial_states`` gives, per record, values of integrated states to start from instead of
        the record's first sample (held there unless the model fits the initial state).
        """
        records = [records] if isinstance(records, FlightRecord) else list(records)
        if not records:
            raise EstimationError("no flight record to fit")
        V_ref = self.spec.reference_V or float(np.mean(np.concatenate([r["V"] for r in records if "V" in r])))
        models = [RecordModel(r, self.spec, V_ref=V_ref) for r in records]
        for m, given in zip(models, initial_states or []):
            unknown = set(given) - set(self.spec.states)
            if unknown:
                raise EstimationError(f"initial values given for {', '.join(sorted(unknown))}, which the model does not integrate")
            m.x0 = np.array([given.get(s, x) for s, x in zip(self.spec.states, m.x0)])
        names, scales = self._layout(models)
        theta = self._start(names, start, models)
        low, high = self._box(names)
        measured = [m.measured for m in models]
        log: list[IterationLog] = []

        try:
            self._outputs(theta[None], models)
        except _Diverged as err:
            raise EstimationError(f"the model diverges along {err.model.record.source} already at the start values; "
                                  "check the start values (run 'sidplan regress') and the model's states") from None
        S, v = self._sensitivities(theta, scales, models, measured)
        R = _noise_of(v)
        cost = float(np.prod(R))
        damping = 1e-4
        converged, message = False, "iteration limit reached"
        for iteration in range(1, self.max_iter + 1):
            M = np.einsum("kip,kiq->pq", S / R[None, :, None], S)
            g = np.einsum("kip,ki->p", S / R[None, :, None], v)
            if iteration == 1 and self.check_identifiable:
                self._require_identifiable(M, names, models, theta)
            J0 = 0.5 * float(np.sum(v**2 / R))
            # The full step is tried with its sensitivities in one batch: when it lowers the cost, as
            # it mostly does, the iteration costs one simulation. Otherwise shorter steps are flown
            # together, then more damping.
            while True:
                direction = _solve(M, g, damping)
                trial = np.clip(theta + direction, low, high)
                try:
                    S_new, v_new = self._sensitivities(trial, scales, models, measured)
                    J_new = 0.5 * float(np.sum(v_new**2 / R))
                except EstimationError:
                    J_new = np.inf
                if J_new <= J0:
                    break
                shorter = np.clip(theta[None] + np.outer(LINE_SEARCH[1:], direction), low, high)
                J = self._costs(shorter, models, measured, R)
                if np.min(J) <= J0:
                    trial = shorter[int(np.argmin(J))]
                    S_new, v_new = self._sensitivities(trial, scales, models, measured)
                    break
                damping *= 10.0
                if damping > 1e8:
                    raise EstimationError(f"the estimate cannot lower its cost from iteration {iteration} on "
                                          f"({', '.join(m.record.source for m in models)}): every step makes the fit worse "
                                          "or the model depart; check the model structure and start values")
            step = trial - theta
            theta, S, v = trial, S_new, v_new
            R_new = _noise_of(v)
            cost_new = float(np.prod(R_new))
            in_bounds = np.abs(step) / np.sqrt(np.maximum(np.diag(np.linalg.pinv(M)), 1e-300))
            relative_step = float(np.max(in_bounds))
            order = np.argsort(-in_bounds)[:3]
            entry = IterationLog(iteration, cost_new, relative_step, damping, tuple((names[i], float(step[i])) for i in order))
            log.append(entry)
            if self.log:
                self.log(entry.describe())
            change = abs(cost - cost_new) / max(cost, 1e-300)
            R, cost = R_new, cost_new
            damping = max(damping / 10.0, 1e-8)
            if change < self.tol and relative_step < self.step_tol:
                converged, message = True, f"det(R) changed by {change:.1e}, parameters by {relative_step:.1e} bounds"
                break

        info = Information.from_sensitivities(S, R, names)
        residuals = np.split(v, np.cumsum([m.n for m in models])[:-1])
        S_parts = np.split(S, np.cumsum([m.n for m in models])[:-1])
        coloured = sum(coloured_covariance(Sk, vk, R, info.covariance) for Sk, vk in zip(S_parts, residuals))
        crb_coloured = np.sqrt(np.maximum(np.diag(coloured), info.crb**2))
        model_outputs = [z - vk for z, vk in zip(measured, residuals)]
        self.result_ = EstimationResult(
            spec=self.spec, names=tuple(names), values=theta, information=info, crb_coloured=crb_coloured, R=R,
            converged=converged, iterations=log, fits=output_fits(self.spec, measured, residuals),
            model_outputs=model_outputs, residuals=residuals, method=self.method, message=message, sensitivities=S_parts,
            extras={"V_ref": V_ref, "records": [r.source for r in records],
                    "assumed_zero": sorted({s for m in models for s in m.assumed_zero})},
        )
        return self

    def _costs(self, candidates, models, measured, R) -> np.ndarray:
        """``J = 1/2 sum v^T R^-1 v`` of each candidate parameter set (inf where the model departs)."""
        y = self._outputs(candidates, models, departures=True)
        J = sum(0.5 * np.sum((z[None] - yy) ** 2 / R, axis=(1, 2)) for z, yy in zip(measured, y))
        return np.where(np.isfinite(J), J, np.inf)

    def _sensitivities(self, theta, scales, models, measured):
        """Central-difference sensitivities ``(n_total, n_out, P)`` and residuals ``(n_total, n_out)``."""
        P = len(theta)
        delta = 1e-5 * np.maximum(np.abs(theta), 0.1 * scales)
        batch = np.vstack([theta[None], theta + np.diag(delta), theta - np.diag(delta)])
        try:
            y = self._outputs(batch, models)
        except _Diverged as err:
            raise EstimationError(f"the model departs along {err.model.record.source} for a small perturbation of the "
                                  "parameters; the estimate is at the edge of stability") from None
        S = np.concatenate([(yy[1:P + 1] - yy[P + 1:]).transpose(1, 2, 0) / (2.0 * delta) for yy in y])
        v = np.concatenate([z - yy[0] for z, yy in zip(measured, y)])
        return S, v

    def _start(self, names, start, models) -> np.ndarray:
        """The start vector: given values, else zero for parameters and the record's first sample for
        initial states (so a start that names only the aerodynamic parameters starts from the data)."""
        p = len(self.spec.parameter_names)
        theta = np.zeros(len(names))
        if self.spec.fit_initial_state:
            theta[p:p + sum(len(m.x0) for m in models)] = np.concatenate([m.x0 for m in models])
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

    def _box(self, names) -> tuple[np.ndarray, np.ndarray]:
        unknown = set(self.bounds) - set(names)
        if unknown:
            raise EstimationError(f"bounds given for unknown parameters: {', '.join(sorted(unknown))}")
        low = np.array([self.bounds.get(n, (-np.inf, np.inf))[0] for n in names])
        high = np.array([self.bounds.get(n, (-np.inf, np.inf))[1] for n in names])
        return low, high

    def _require_identifiable(self, M, names, models, theta) -> None:
        weak = Information.from_matrix(M, names).unidentifiable(theta)
        if weak:
            where = ", ".join(m.record.source for m in models)
            raise EstimationError(
                f"the data of {where} cannot separate " + "; nor ".join(w.describe() for w in weak)
                + ". Remove one of these parameters, fix it at a known value, or fly an input that excites it"
            )


class _Diverged(Exception):
    def __init__(self, rows: np.ndarray, model: RecordModel) -> None:
        self.rows, self.model = rows, model


def _noise_of(v: np.ndarray) -> np.ndarray:
    """Diagonal covariance of residuals ``v`` (``(n, n_out)``, all records): the maximum-likelihood R
    for given parameters."""
    return np.maximum(np.mean(v**2, axis=0), 1e-30)


def _solve(M: np.ndarray, g: np.ndarray, damping: float) -> np.ndarray:
    """Levenberg-Marquardt step ``(M + damping diag(M)) d = g``, scaled for conditioning."""
    d = np.sqrt(np.maximum(np.diag(M), 1e-300))
    A = M / np.outer(d, d) + damping * np.eye(len(g))
    return np.linalg.lstsq(A, g / d, rcond=1e-12)[0] / d
