"""The model file's linear part about a record's reference point, in the frequency domain.

Binds a :class:`~sid.model.spec.ModelSpec` to a record as :class:`~sid.estimation.record_model.RecordModel`
does (the same states integrated, the same series read from the record), then linearises the
equations of motion and the measurement equations about the reference point, the record's mean of
every state, control and series: ``xdot = A x + B w``, ``y = C x + D w`` in deviations, with ``w``
the controls, the states the model reads from the record and the body coefficients taken from the
accelerometers. The polynomial model is linear in its parameters, so ``A B C D`` are affine in them:
``A(theta) = A_0 + sum_i theta_i A_i``, and one batched evaluation of the equations at the
``p + 1`` parameter sets ``0, e_1 .. e_p`` gives them for every ``theta`` (alpha-dot terms, whose
one fixed-point pass is not exactly affine, excepted to second order). The constants are not
parameters of the linear part: each coefficient's value at the operating point is the record's mean
measured coefficient, which the speed derivatives of the forces need (:meth:`LinearRecordModel._tie_constants`),
so the arrays depend on the slopes alone.

On the record's harmonics the finite Fourier transform of ``xdot`` is ``j w x~ + (x(T) - x(0))``, so

    x~ = (j w I - A)^-1 (B w~ - d),     y~ = C x~ + D w~,

with ``d = x(T) - x(0)`` of the integrated states, estimated per record.
"""
from __future__ import annotations

import copy

import numpy as np

from sid.flight import dynamics
from sid.model.aero import PolynomialAero
from sid.flight.dynamics import IDX
from sid.estimation.record_model import RecordModel
from sid.frequency.fourier import Band, fourier
from sid.model.spec import STATES, ModelSpec
from sid.model.terms import CONSTANT, aero_variables, regressor_matrix
from sid.structure.equation_error import measured_coefficients
from sid.data.record import FlightRecord
from sid.model.reference import Reference

STEP = 1e-5
"""Central-difference step of the linearisation, relative to ``max(1, |reference|)``."""


class LinearRecordModel:
    """The linear part of ``spec`` about ``record``'s reference point, on ``band``'s frequencies.

    Attributes
    ----------
    inputs : the names of ``w``: controls, then states read from the record, then ``measured_*`` coefficients.
    operating_point : the point linearised about, every state and input by name (SI units, rad):
        the record's means (not the model's reference point, about which only terms of degree two
        or more expand, and which the linear part does not use).
    omega : ``(n_omega,)`` the record's analysis frequencies, rad/s.
    measured : ``(n_omega, n_outputs)`` transforms of the outputs' deviations from their means.
    W : ``(n_omega, n_inputs)`` transforms of the inputs' deviations.
    """

    def __init__(self, record: FlightRecord, spec: ModelSpec, band: Band, *, reference: Reference | None = None) -> None:
        self.record, self.spec, self.band = record, spec, band
        self.base = base = RecordModel(record, spec, reference=reference)
        series = {ch: v for ch, v in base.controls.items()}
        series.update(base.forced)
        series.update(base.extra)
        # A series that never moves adds nothing to w's response; it stays at its reference.
        self.inputs = [ch for ch, v in series.items() if ch not in ("psi", "h", "alphadot") and np.ptp(v) > 0.0]
        states = {s: record[s] if s in record else np.zeros(record.n) for s in spec.states}
        self.operating_point = {ch: float(np.mean(v)) for ch, v in {**series, **states}.items()}
        self.rho = float(np.mean(base.rho))
        self._transform(band)
        self._affine = self._linearise()

    def _transform(self, band: Band) -> None:
        record, base = self.record, self.base
        series = {**base.controls, **base.forced, **base.extra}
        self.band, self.omega = band, band.omega(record)
        self.measured = fourier(base.measured - base.measured.mean(axis=0), record.dt, self.omega)
        self.W = fourier(np.column_stack([series[ch] - self.operating_point[ch] for ch in self.inputs]) if self.inputs
                         else np.zeros((record.n, 0)), record.dt, self.omega)

    def on(self, band: Band) -> LinearRecordModel:
        """The same linear model (no new linearisation) with the record's transforms on ``band``'s frequencies."""
        other = copy.copy(self)
        other._transform(band)
        return other

    @property
    def n_states(self) -> int:
        return len(self.spec.states)

    def _linearise(self) -> tuple[np.ndarray, ...]:
        """``A B C D`` at the parameter sets ``0, e_1 .. e_p``: the affine decomposition, each ``(p + 1, ...)``."""
        spec, base = self.spec, self.base
        p = len(spec.parameter_names)
        thetas = np.vstack([np.zeros(p), np.eye(p)])
        x_ref = np.array([self.operating_point.get(s, 0.0) for s in STATES])
        idx = [IDX[s] for s in spec.states]
        nx, nw = len(idx), len(self.inputs)
        cols = nx + nw
        scale = STEP * np.maximum(1.0, np.abs(np.concatenate([x_ref[idx], [self.operating_point[ch] for ch in self.inputs]])))
        perturb = np.concatenate([np.diag(scale), -np.diag(scale)])  # (2 cols, cols)
        shape = (p + 1, 2 * cols)
        X = np.tile(x_ref, shape + (1,))
        X[..., idx] += perturb[:, :nx]
        values = {ch: np.full(shape, self.operating_point[ch]) for ch in self.inputs}
        for j, ch in enumerate(self.inputs):
            values[ch] = values[ch] + perturb[:, nx + j]
        for j, ch in enumerate(self.inputs):
            if ch in STATES:
                X[..., IDX[ch]] = values[ch]
        controls = {ch: values.get(ch, np.full(shape, self.operating_point.get(ch, 0.0))) for ch in dynamics.INPUTS}
        extra = {ch: values.get(ch, np.full(shape, self.operating_point[ch])) for ch in base.extra if ch in self.operating_point}
        aero = PolynomialAero(spec, thetas, reference=base.reference)
        d = dynamics.derivatives(X, controls, aero, base.record.aircraft, self.rho, extra)
        measured = {"ax": d.specific_force[0], "ay": d.specific_force[1], "az": d.specific_force[2],
                    "pdot": d.xdot[..., 3], "qdot": d.xdot[..., 4], "rdot": d.xdot[..., 5]}
        y = np.stack([X[..., IDX[o]] if o in STATES else measured[o] for o in spec.outputs], axis=-1)
        f = np.concatenate([d.xdot[..., idx], y], axis=-1)  # (p + 1, 2 cols, nx + ny)
        jac = np.swapaxes((f[:, :cols] - f[:, cols:]) / (2.0 * scale)[:, None], -1, -2)  # (p + 1, nx + ny, cols)
        jac[1:] -= jac[:1]  # the parts proportional to each parameter
        self._tie_constants(jac, x_ref, aero)
        return jac[:, :nx, :nx], jac[:, :nx, nx:], jac[:, nx:, :nx], jac[:, nx:, nx:]

    def _tie_constants(self, jac: np.ndarray, x_ref: np.ndarray, aero: PolynomialAero) -> None:
        """Replace each constant's part of ``jac`` by the record's mean coefficient, in place.

        The forces' derivatives by the speed (and the attitude's through the axes) scale with the
        coefficients' values at the operating point, ``C_op = C0 + sum theta_i x_i(op)``: the speed
        derivative of the normal force holds the lift of trim (``-2 g / V`` of the phugoid). The
        constants lie at zero frequency, outside the band, so the fit cannot find them; left at zero
        they made ``C_op`` the slopes' share alone. ``C_op`` is the record's mean measured coefficient
        instead, so ``C0 = Cbar - sum theta_i x_i(op)``, which keeps ``A B C D`` affine in the slopes.
        """
        spec, record = self.spec, self.record
        states = dict(zip(STATES, x_ref))
        point = {ch: np.array([self.operating_point.get(ch, states.get(ch, 0.0))]) for ch in ("alpha", "beta", "p", "q", "r", "V", "de", "da", "dr")}
        variables = aero_variables(**point, b=record.aircraft.b, cbar=record.aircraft.cbar, reference=aero.reference,
                                   alphadot=self.operating_point.get("alphadot", 0.0), rate_speed=aero.rate_speed)
        regressors = regressor_matrix([p.term for p in spec.parameters], variables)[0]
        means = {c: float(np.mean(v)) for c, v in measured_coefficients(record, spec.coefficients).items()}
        for j, constant in enumerate(spec.parameters):
            if constant.term != CONSTANT:
                continue
            part = jac[1 + j].copy()
            jac[0] += means[constant.coefficient] * part
            for i, slope in enumerate(spec.parameters):
                if slope.coefficient == constant.coefficient and slope.term != CONSTANT:
                    jac[1 + i] -= regressors[i] * part
            jac[1 + j] = 0.0

    def arrays(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``A B C D`` at the aerodynamic parameters ``theta`` (``spec.parameter_names`` order; the constants'
        entries are not read, the record's mean coefficients stand for them)."""
        weights = np.concatenate([[1.0], theta])
        return tuple(np.tensordot(weights, part, axes=1) for part in self._affine)

    def respond(self, theta: np.ndarray, end_change: np.ndarray, *, sensitivities: bool = True):
        """Model output transforms ``(n_omega, n_outputs)`` for ``theta`` and the integrated states'
        ``end_change = x(T) - x(0)``, and their derivatives ``(n_omega, n_outputs, p + n_states)``
        with respect to ``theta`` then ``end_change``."""
        A, B, C, D = self.arrays(theta)
        s = 1j * self.omega[:, None, None]
        M = np.linalg.inv(s * np.eye(self.n_states) - A)  # (n_omega, nx, nx)
        drive = self.W @ B.T - end_change  # (n_omega, nx)
        x = np.einsum("fij,fj->fi", M, drive)
        y = x @ C.T + self.W @ D.T
        if not sensitivities:
            return y, None
        dA, dB, dC, dD = (part[1:] for part in self._affine)
        # d x~ / d theta_i = M (A_i x~ + B_i w~); d y~ / d theta_i = C_i x~ + C dx~ + D_i w~.
        inner = np.einsum("pij,fj->fip", dA, x) + np.einsum("pij,fj->fip", dB, self.W)
        dx = np.einsum("fij,fjp->fip", M, inner)
        dy = np.einsum("pij,fj->fip", dC, x) + np.einsum("ij,fjp->fip", C, dx) + np.einsum("pij,fj->fip", dD, self.W)
        d_end = -np.einsum("ij,fjk->fik", C, M)
        return y, np.concatenate([dy, d_end], axis=-1)
