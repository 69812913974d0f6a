"""The identification model flown along one flight record.

Binds a :class:`~sid.model.spec.ModelSpec` to a :class:`~sid.data.record.FlightRecord`: the states the model
integrates start from the record's first sample, every other state, the controls and the thrust are
read from the record (as SIDPAC's nonlinear output-error does), and body coefficients the model does
not declare are taken from the record's accelerometers. :meth:`RecordModel.outputs` flies a whole
batch of parameter sets at once, so a finite-difference sensitivity of p parameters is one
simulation of 2p + 1 trajectories.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from sid.flight import dynamics, tangent
from sid.model.aero import PolynomialAero
from sid.data.differentiate import savgol
from sid.structure.equation_error import measured_coefficients
from sid.errors import ModelError, RecordError
from sid.model.spec import STATES, ModelSpec
from sid.data.record import FlightRecord
from sid.model.reference import Reference

MAX_STEP = 0.1
"""Longest RK4 step, s: records up to 10 Hz are integrated at their own rate (RK4 error ~(w dt)^5/120
for the fastest mode w), coarser ones with equal sub-steps."""

_NEEDED_STATES = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
_MOMENT_OF = {"p": "Cl", "q": "Cm", "r": "Cn"}


@dataclasses.dataclass(frozen=True)
class Flight:
    """A batch of model responses along a record.

    Attributes
    ----------
    outputs : ``(batch, n, n_outputs)`` in the order of the model's outputs.
    states : ``(batch, n, N_STATES)``.
    diverged : ``(batch,)``.
    """

    outputs: np.ndarray
    states: np.ndarray
    diverged: np.ndarray


@dataclasses.dataclass(frozen=True)
class Linearised:
    """One parameter set's response along a record and its sensitivities.

    Attributes
    ----------
    outputs : ``(n, n_outputs)`` in the order of the model's outputs.
    sensitivities : ``(n, n_outputs, p + n_states)``: derivatives with respect to the aerodynamic
        parameters (``spec.parameter_names`` order), then to the initial integrated states.
    tangent : the trajectory on the integration grid, from which the next guess is predicted.
    """

    outputs: np.ndarray
    sensitivities: np.ndarray
    tangent: tangent.Tangent


class RecordModel:
    """The model ``spec`` along ``record``.

    Attributes
    ----------
    measured : ``(n, n_outputs)`` the record's values of the fitted outputs.
    x0 : initial values of the integrated states (from the record's first sample).
    assumed_zero : states neither integrated nor recorded, taken as zero.
    reference : the point the terms expand about and the speed of ``vhat``
        (:class:`~sid.model.reference.Reference`; default: decided from this record alone).
    """

    def __init__(self, record: FlightRecord, spec: ModelSpec, *, reference: Reference | None = None) -> None:
        self.record, self.spec = record, spec
        where = record.source
        used = {v for c in spec.coefficients.values() for t in c.terms for v in t.variables}
        for state in spec.states:
            moment = _MOMENT_OF.get(state)
            if moment and moment not in spec.coefficients:
                raise ModelError(f"{spec.source}: the model integrates '{state}' but declares no {moment}")
        record.require(list(spec.outputs), f"fitting the outputs of model {spec.name}")
        record.require([s for s in spec.states if s not in ("psi", "h")], f"the initial state of model {spec.name}")
        forced_names = [s for s in _NEEDED_STATES if s not in spec.states]
        record.require(["V"], "the identification model")
        n = record.n
        self.t = record.t
        # A state neither integrated nor recorded is taken as zero (a longitudinal record has no
        # sideslip or bank channel); the assumption is kept for the report.
        self.assumed_zero = [s for s in forced_names if s not in record]
        self.forced = {s: record[s] if s in record else np.zeros(n) for s in forced_names}
        for s in ("psi", "h"):
            if s not in spec.states:
                self.forced[s] = record[s] if s in record else np.zeros(n)
        controls = {}
        for ch in ("de", "da", "dr"):
            if ch in record:
                controls[ch] = record[ch]
            elif ch in used:
                raise RecordError(f"{where}: the model's terms use '{ch}', which the record lacks")
            else:
                controls[ch] = np.zeros(n)
        controls["thrust"] = record["thrust"] if "thrust" in record else np.zeros(n)
        self.controls = controls
        self.rho = record.density()
        self.reference = spec.reference_for([record]) if reference is None else reference
        declared = set(spec.coefficients)
        declared |= {"CX"} if "CD" in declared else set()
        declared |= {"CZ"} if "CL" in declared else set()
        available = [c for c, ch in (("CX", "ax"), ("CY", "ay"), ("CZ", "az")) if c not in declared and ch in record]
        self.extra = {f"measured_{c}": v for c, v in measured_coefficients(record, available).items()}
        if "alphadot_hat" in used and "alpha" not in spec.states:
            self.extra["alphadot"] = savgol(record["alpha"], record.dt).derivative
        self.state_index = [STATES.index(s) for s in spec.states]
        self.x0 = np.array([record[s][0] if s in record else 0.0 for s in spec.states])
        self.measured = np.column_stack([record[o] for o in spec.outputs])
        self.substeps = max(1, int(np.ceil(record.dt / MAX_STEP - 1e-6)))  # 1e-6: a 10 Hz record's dt is 0.1 give or take round-off
        self._aero = PolynomialAero(spec, reference=self.reference)
        self._series = dynamics.StageSeries(self.t, self.controls, rho=self.rho, forced=self.forced, extra=self.extra,
                                            substeps=self.substeps, batch=1)

    @property
    def V_ref(self) -> float:
        """The speed ``vhat`` divides by, m/s."""
        return self.reference.V

    @property
    def n(self) -> int:
        return self.record.n

    def initial_states(self, x0: np.ndarray) -> np.ndarray:
        """Full state vectors ``(batch, N_STATES)`` from integrated-state values ``(batch, len(spec.states))``."""
        x0 = np.atleast_2d(x0)
        full = np.zeros((x0.shape[0], len(STATES)))
        for name, series in self.forced.items():
            full[:, STATES.index(name)] = series[0]
        full[:, self.state_index] = x0
        return full

    def fly(self, theta: np.ndarray, x0: np.ndarray | None = None, *, forced: dict[str, np.ndarray] | None = None,
            extra: dict[str, np.ndarray] | None = None) -> Flight:
        """Fly parameter sets ``theta`` (``(batch, p)``) from initial states ``x0`` (``(batch, n_states)``).

        ``forced`` and ``extra`` replace the series read from the record (``(batch, n)`` each, e.g.
        noisy copies of them); a forced state starts from its series' first sample.
        """
        theta = np.atleast_2d(theta)
        x0 = np.tile(self.x0, (theta.shape[0], 1)) if x0 is None else np.atleast_2d(x0)
        aero = self._aero.with_parameters(theta)
        traj = dynamics.simulate(aero, self.record.aircraft, self.initial_states(x0), self.t, self.controls,
                                 rho=self.rho, forced=self.forced if forced is None else forced,
                                 extra=self.extra if extra is None else extra, substeps=self.substeps)
        outputs = np.stack([traj.outputs[o] for o in self.spec.outputs], axis=-1)
        return Flight(outputs, traj.states, traj.diverged)

    def fly_near(self, theta: np.ndarray, x0: np.ndarray, around: tangent.Tangent, change: np.ndarray) -> np.ndarray:
        """Outputs ``(n, n_outputs)`` of one parameter set ``theta`` (``(p,)``) from ``x0``
        (``(n_states,)``) by :func:`sid.flight.tangent.solve` without sensitivities, from the
        trajectory ``around`` moved by ``change``: the same flight as :meth:`fly` without its time
        loop, which at 100,000 samples took longer than a whole fit's Newton sweeps.

        Raises :class:`sid.flight.tangent.NotConverged` where the loop of :meth:`fly` must decide.
        """
        solved = tangent.solve(self._aero.with_parameters(theta), self.record.aircraft, self._series,
                               self.initial_states(x0)[0], np.array(self.state_index),
                               around.predict(self.state_index, change), sensitivities=False)
        measured = dynamics.measure(solved.states[None, :: self.substeps], self.controls, self._aero.with_parameters(theta),
                                    self.record.aircraft, rho=self.rho, extra=self.extra)
        return np.stack([measured[o][0] for o in self.spec.outputs], axis=-1)

    def linearise(self, theta: np.ndarray, x0: np.ndarray, around: tangent.Tangent | None = None,
                  change: np.ndarray | None = None, *, flown: np.ndarray | None = None) -> Linearised:
        """Outputs and sensitivities of one parameter set ``theta`` (``(p,)``) from ``x0``
        (``(n_states,)``), by :func:`sid.flight.tangent.solve` from the record's states, from the
        states ``flown`` (``(n, N_STATES)``, a flight of :meth:`fly`), or from the trajectory
        ``around`` moved by ``change`` (of parameters and initial states) to first order.

        Raises :class:`sid.flight.tangent.NotConverged` where the loop of :meth:`fly` must decide.
        """
        if around is not None:
            guess = around.predict(self.state_index, change)
        else:
            samples = np.arange(self.n) * self.substeps
            steps = np.arange((self.n - 1) * self.substeps + 1)
            if flown is None:
                guess = np.tile(self.initial_states(self.x0)[0], (len(steps), 1))
                for i, name in zip(self.state_index, self.spec.states):
                    if name in self.record:
                        guess[:, i] = np.interp(steps, samples, self.record[name])
            else:
                guess = np.column_stack([np.interp(steps, samples, column) for column in flown.T])
        x_start = self.initial_states(x0)[0]
        solved = tangent.solve(self._aero.with_parameters(theta), self.record.aircraft, self._series, x_start,
                               np.array(self.state_index), guess)
        states = solved.states[:: self.substeps]
        d_states = solved.sensitivities[:: self.substeps]
        nx, p = len(self.state_index), len(theta)
        # The measurement equations' derivatives, block by block of samples (bounded temporaries, as
        # in the solver), over the solver's kind of rows.
        d_x, d_theta, _ = tangent.difference_steps(states[:, self.state_index], theta)
        rows = tangent.Rows.of(self._aero.with_parameters(theta), nx, d_theta, solves_alphadot="alphadot" not in self.extra)
        outputs = np.empty(self.measured.shape)
        S = np.empty(self.measured.shape + (p + nx,))
        for a in range(0, self.n, tangent.BLOCK_STEPS):
            b = min(a + tangent.BLOCK_STEPS, self.n)
            points = np.tile(states[a:b], (1 + nx + len(rows.steps), 1, 1))
            points[1 + np.arange(nx), :, self.state_index] += d_x[:, None]
            measured, evaluated = dynamics.measure_derivatives(
                points, {k: v[a:b] for k, v in self.controls.items()}, rows.aero, self.record.aircraft,
                rho=self.rho[a:b], extra={k: v[a:b] for k, v in self.extra.items()})
            y = np.stack([measured[o] for o in self.spec.outputs], axis=-1)  # (rows, block, n_out)
            by_state = np.moveaxis((y[1:1 + nx] - y[0]) / d_x[:, None, None], 0, -1)  # (block, n_out, nx)
            S[a:b] = by_state @ d_states[a:b]
            S[a:b, :, :p] += rows.by_parameters(y, evaluated.variables)
            outputs[a:b] = y[0]
        return Linearised(outputs, S, solved)
