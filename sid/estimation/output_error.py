"""Output-error maximum likelihood: no process noise, measurement noise of unknown covariance.

The cost is ``det(R)`` with ``R`` the diagonal covariance of the residuals ``v = z - y(theta)``;
it is minimised by relaxation: with ``R`` fixed at the current residuals' covariance, a
Gauss-Newton step on ``J = 1/2 sum v^T R^-1 v`` with Levenberg-Marquardt damping, then ``R``
again. The outputs and their sensitivities come from Newton's method on the RK4 recursion over the
whole record (:mod:`sid.flight.tangent`), started from the last iterate's trajectory moved along its
sensitivities, so an iteration needs no time loop over the equations; where that does not converge,
the loop flies the iterate once and Newton starts again from that flight, and only where that fails
too, central differences from ONE batched simulation of the 2p + 1 perturbed parameter sets per
record take over. The line search flies its candidate step lengths as one batch.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np

from sid.errors import EstimationError
from sid.estimation.base import EstimationResult, Estimator, IterationLog, limit_message, output_fits
from sid.estimation.parameters import LINE_SEARCH, ParameterLayout, levenberg_marquardt_step
from sid.estimation.record_model import Flight, RecordModel
from sid.estimation.information import Information, coloured_covariance, scaled_inverse
from sid.model.spec import ModelSpec
from sid.data.record import FlightRecord
from sid.flight.tangent import NotConverged


class OutputError(Estimator):
    """Output-error estimator of a :class:`~sid.model.spec.ModelSpec`.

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

    def _outputs(self, theta: np.ndarray, layout: ParameterLayout, *, departures: bool = False) -> list[np.ndarray]:
        """Model outputs ``(B, n, n_out)`` per record of ``layout`` for parameter sets ``theta`` (``(B, P)``).

        A departed trajectory raises :class:`_Diverged`, or with ``departures`` is left as NaN.
        """
        return [flight.outputs + bias[:, None, :]
                for flight, (_, _, bias) in zip(self._flights(theta, layout, departures=departures), layout.split(theta))]

    def _flights(self, theta: np.ndarray, layout: ParameterLayout, *, departures: bool = False) -> list[Flight]:
        """The time loop's flights of :meth:`_outputs`, one per record."""
        result = []
        for m, (aero, x0, _) in zip(layout.models, layout.split(theta)):
            # A trial step may make a trajectory depart; its overflow is detected and handled here.
            with np.errstate(over="ignore", invalid="ignore"):
                flight = m.fly(aero, x0)
            if flight.diverged.any() and not departures:
                raise _Diverged(np.flatnonzero(flight.diverged), m)
            result.append(flight)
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
        reference = self.spec.reference_for(records)
        models = [RecordModel(r, self.spec, reference=reference) for r in records]
        for m, given in zip(models, initial_states or []):
            unknown = set(given) - set(self.spec.states)
            if unknown:
                raise EstimationError(f"initial values given for {', '.join(sorted(unknown))}, which the model does not integrate")
            m.x0 = np.array([given.get(s, x) for s, x in zip(self.spec.states, m.x0)])
        layout = ParameterLayout(self.spec, models, self.bounds)
        names = layout.names
        theta = layout.start(start)
        low, high = layout.box()
        measured = [m.measured for m in models]
        log: list[IterationLog] = []

        S, v, point = self._sensitivities(theta, layout, measured, start=True)
        R = _noise_of(v)
        cost = float(np.prod(R))
        damping = 1e-4
        converged, message = False, ""
        change, relative_step, entry = np.inf, np.inf, None
        for iteration in range(1, self.max_iter + 1):
            M, g = _normal_equations(S, v, R)
            if iteration == 1 and self.check_identifiable:
                layout.require_identifiable(M, theta)
            J0 = 0.5 * float(np.sum(v**2 / R))
            found, damping = self._step(theta, M, g, J0, damping, layout, measured, point, R, low, high)
            if found is None:
                if change >= self.tol or entry is None:
                    raise EstimationError(f"the estimate cannot lower its cost from iteration {iteration} on "
                                          f"({', '.join(m.record.source for m in models)}): every step makes the fit worse "
                                          "or the model depart; check the model structure and start values")
                # The cost is at its floor (it stopped changing) while a poorly identified parameter
                # still wanders along a flat direction: the fit is done, its bounds say which
                # parameter the data cannot settle.
                message = (f"the cost reached its floor at iteration {iteration - 1} (det(R) changed by {change:.1e}) with "
                           f"parameters still moving by {relative_step:.1e} bounds: {', '.join(n for n, _ in entry.moved)} "
                           "poorly identified")
                break
            trial, S_new, v_new, point_new = found
            step = trial - theta
            theta, S, v, point = trial, S_new, v_new, point_new
            R_new = _noise_of(v)
            cost_new = float(np.prod(R_new))
            in_bounds = np.abs(step) / np.sqrt(np.maximum(np.diag(scaled_inverse(M)), 1e-300))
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
        message = (message or limit_message(log, self.max_iter)) + _undetermined_text(info)
        residuals = np.split(v, np.cumsum([m.n for m in models])[:-1])
        S_parts = np.split(S, np.cumsum([m.n for m in models])[:-1])
        coloured = sum(coloured_covariance(Sk, vk, R, info.covariance) for Sk, vk in zip(S_parts, residuals))
        crb_coloured = np.sqrt(np.maximum(np.diag(coloured), info.crb**2))
        model_outputs = [z - vk for z, vk in zip(measured, residuals)]
        self.result_ = EstimationResult(
            spec=self.spec, parameters=tuple(layout.ids), values=theta, information=info, crb_coloured=crb_coloured, R=R,
            converged=converged, iterations=log, fits=output_fits(self.spec, measured, residuals),
            model_outputs=model_outputs, residuals=residuals, method=self.method, message=message, sensitivities=S_parts,
            extras={"V_ref": reference.V, "reference": reference, "records": [r.source for r in records],
                    "assumed_zero": sorted({s for m in models for s in m.assumed_zero})},
        )
        return self

    def _step(self, theta, M, g, J0, damping, layout, measured, point, R, low, high):
        """A Levenberg-Marquardt step that does not raise the cost ``J0``: ``((trial, S, v, point),
        damping)``, or ``(None, damping)`` when even the largest damping finds none.

        The full step is tried with its sensitivities in one batch: when it lowers the cost, as it
        mostly does, the iteration costs one simulation. Otherwise shorter steps are flown together,
        then more damping.
        """
        while damping <= 1e8:
            direction = levenberg_marquardt_step(M, g, damping)
            trial = np.clip(theta + direction, low, high)
            try:
                S_new, v_new, point_new = self._sensitivities(trial, layout, measured, point)
                if 0.5 * float(np.sum(v_new**2 / R)) <= J0:
                    return (trial, S_new, v_new, point_new), damping
            except EstimationError:
                pass
            shorter = np.clip(theta[None] + np.outer(LINE_SEARCH[1:], direction), low, high)
            J = self._costs(shorter, layout, measured, R, point)
            if np.min(J) <= J0:
                trial = shorter[int(np.argmin(J))]
                return (trial, *self._sensitivities(trial, layout, measured, point)), damping
            damping *= 10.0
        return None, damping

    def _costs(self, candidates, layout, measured, R, point=None) -> np.ndarray:
        """``J = 1/2 sum v^T R^-1 v`` of each candidate parameter set (inf where the model departs),
        flown by Newton's method from ``point`` (as :meth:`_sensitivities` returns it) where it
        converges, else by the time loop."""
        try:
            y = self._outputs_near(candidates, layout, point)
        except NotConverged:
            y = self._outputs(candidates, layout, departures=True)
        J = sum(0.5 * np.sum((z[None] - yy) ** 2 / R, axis=(1, 2)) for z, yy in zip(measured, y))
        return np.where(np.isfinite(J), J, np.inf)

    def _outputs_near(self, candidates, layout, point) -> list[np.ndarray]:
        """What :meth:`_outputs` gives, by :meth:`RecordModel.fly_near` from ``point``."""
        if point is None:
            raise NotConverged("no trajectory to start from")
        result = []
        for m, (aero, x0, bias), (before, trajectory) in zip(layout.models, layout.split(candidates), point):
            change = np.hstack([aero, x0]) - before
            result.append(np.stack([m.fly_near(aero[b], x0[b], trajectory, change[b]) for b in range(len(aero))]) + bias[:, None, :])
        return result

    def _sensitivities(self, theta, layout, measured, around=None, *, start=False):
        """Sensitivities ``(n_total, n_out, P)`` and residuals ``(n_total, n_out)`` at ``theta``, and
        per record the point they were taken at (its parameters and initial states, and the
        trajectory), from which the next call (``around``) predicts its guess.

        Newton's method on the RK4 recursion (:meth:`RecordModel.linearise`) gives them without
        the time loop; where it does not converge (the model departs, or the guess was far: the
        record's states at the start, on a model that drifts from the record), the loop flies
        ``theta`` once, and Newton starts again from that flight, the solution itself. Only where
        that fails too does the loop fly the 2P + 1 perturbed parameter sets as one batch, and
        the next call starts from the record's states again. Without the restart from the flight, a fit
        whose model drifts from the record (an unstable airframe over 40 s) failed Newton from the
        record at every iteration until it came back near the record, each iteration in the loop.
        """
        try:
            return self._linearised(theta, layout, measured, around)
        except NotConverged:
            pass
        try:
            flown = [flight.states[0] for flight in self._flights(theta[None], layout)]
        except _Diverged as err:
            if start:
                raise EstimationError(f"the model diverges along {err.model.record.source} already at the start values; "
                                      "check the start values (run 'sidplan regress') and the model's states") from None
            raise _departs(err) from None
        try:
            return self._linearised(theta, layout, measured, flown=flown)
        except NotConverged:
            return (*self._differences(theta, layout, measured), None)

    def _linearised(self, theta, layout, measured, around=None, flown=None):
        p = len(self.spec.parameter_names)
        bias_of = [self.spec.outputs.index(o) for o in self.spec.output_bias]
        S, v, point = [], [], []
        for k, (m, (aero, x0, bias), (x0_cols, bias_cols)) in enumerate(zip(layout.models, layout.split(theta), layout.columns())):
            here = np.concatenate([aero[0], x0[0]])
            if around is None:
                lin = m.linearise(aero[0], x0[0], flown=None if flown is None else flown[k])
            else:
                before, trajectory = around[k]
                lin = m.linearise(aero[0], x0[0], trajectory, here - before)
            if len(theta) == lin.sensitivities.shape[-1] and np.array_equal(x0_cols, np.arange(p, len(theta))):
                Sk = lin.sensitivities  # already in the layout's order (no biases): no copy of 100 MB
            else:
                Sk = np.zeros(lin.outputs.shape + (len(theta),))
                Sk[..., :p] = lin.sensitivities[..., :p]
                if len(x0_cols):
                    Sk[..., x0_cols] = lin.sensitivities[..., p:]
                Sk[:, bias_of, bias_cols] = 1.0
            S.append(Sk)
            v.append(measured[k] - lin.outputs - bias[0])
            point.append((here, lin.tangent))
        # One record (the usual case): its arrays as they are, not a copy of 100 MB.
        return (S[0], v[0], point) if len(S) == 1 else (np.concatenate(S), np.concatenate(v), point)

    def _differences(self, theta, layout, measured):
        """Central-difference sensitivities from ONE batched simulation of the 2P + 1 perturbed sets."""
        P = len(theta)
        delta = 1e-5 * np.maximum(np.abs(theta), 0.1 * layout.scales)
        batch = np.vstack([theta[None], theta + np.diag(delta), theta - np.diag(delta)])
        try:
            y = self._outputs(batch, layout)
        except _Diverged as err:
            raise _departs(err) from None
        S = np.concatenate([(yy[1:P + 1] - yy[P + 1:]).transpose(1, 2, 0) / (2.0 * delta) for yy in y])
        v = np.concatenate([z - yy[0] for z, yy in zip(measured, y)])
        return S, v


class _Diverged(Exception):
    def __init__(self, rows: np.ndarray, model: RecordModel) -> None:
        self.rows, self.model = rows, model


def _undetermined_text(info: Information) -> str:
    """What the message adds where the information at the estimate cannot determine some parameters
    (their bounds infinite, :func:`~sid.estimation.information.undetermined`): which, and the weakest
    combination. Seen at the end of an unconverged 40 s fit on an unstable airframe, whose growing
    sensitivities leave the information singular at working precision."""
    unknown = [name for name, bound in zip(info.names, info.crb) if np.isinf(bound)]
    if not unknown:
        return ""
    return (f"; the information at the estimate is singular, so the bounds of {', '.join(unknown)} are infinite "
            f"(weakest: {info.weak_directions(1)[0].describe()})")


def _departs(err: _Diverged) -> EstimationError:
    return EstimationError(f"the model departs along {err.model.record.source} for a small perturbation of the "
                           "parameters; the estimate is at the edge of stability")


def _normal_equations(S: np.ndarray, v: np.ndarray, R: np.ndarray, block: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """``M = sum S^T R^-1 S`` and ``g = sum S^T R^-1 v`` (sensitivities ``(n, n_out, P)``, residuals
    ``(n, n_out)``, diagonal ``R``) by BLAS products of the whitened sensitivities, ``block``
    samples at a time: an einsum's loop over 100,000 samples took half a second an iteration, and
    the whitened copy of the whole record 100 MB."""
    scale = 1.0 / np.sqrt(R)
    P = S.shape[-1]
    M, g = np.zeros((P, P)), np.zeros(P)
    for a in range(0, len(S), block):
        W = (S[a:a + block] * scale[None, :, None]).reshape(-1, P)
        M += W.T @ W
        g += W.T @ (v[a:a + block] * scale).ravel()
    return M, g


def _noise_of(v: np.ndarray) -> np.ndarray:
    """Diagonal covariance of residuals ``v`` (``(n, n_out)``, all records): the maximum-likelihood R
    for given parameters."""
    return np.maximum(np.mean(v**2, axis=0), 1e-30)
