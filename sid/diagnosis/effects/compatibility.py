"""Data compatibility: do the recorded channels describe one motion?

Flight-path reconstruction (Klein and Morelli, *Aircraft System Identification*, 2006, ch. 10):
the body-axis velocity, attitude and altitude are integrated from the recorded rates and specific
forces alone, with no aerodynamic model, over a flat Earth without wind,

    udot = r v - q w - g sin(theta) + ax
    vdot = p w - r u + g cos(theta) sin(phi) + ay
    wdot = q u - p v + g cos(theta) cos(phi) + az
    phidot = p + tan(theta) (q sin(phi) + r cos(phi)),   thetadot = q cos(phi) - r sin(phi)
    psidot = (q sin(phi) + r cos(phi)) / cos(theta)
    hdot = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta),

and compared with the recorded ``V = |u v w|``, ``alpha = atan2(w, u)``, ``beta = asin(v / V)``,
``phi theta psi h``. The initial state is estimated by maximum likelihood (Gauss-Newton, noise
variances re-estimated each iteration), and each instrument error of the pool (biases of the gyros
and accelerometers, gyro scale factors, biases and scale factors of the air data, attitude biases)
is screened by its score test, the best few fitted with the initial state, and judged by a Wald test
whose variance is corrected for coloured residuals (integrated gyro noise is a random walk; the plain
bound would make chance drifts look significant). A constant vane bias that the aerodynamic constants
absorb almost whole in the output-error fit shows clearly here: ``alpha`` off by ``b`` turns the
reconstructed climb rate by ``V b``, which the altitude record contradicts within seconds.
"""
from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Sequence

import numpy as np

from sid.flight.aircraft import G0
from sid.diagnosis.effects.base import RECONSTRUCTION, Candidate, Detector, FitContext, noise_level, project_out
from sid.diagnosis.effects.sensors import CorrectionCandidate, describe_value, excited
from sid.display import Summarised
from sid.errors import RecordError
from sid.estimation.parameters import levenberg_marquardt_step
from sid.estimation.information import coloured_covariance, scaled_inverse
from sid.data.record import FlightRecord
from sid.model.terms import SensorEffect

KINEMATIC_INPUTS = ("p", "q", "r", "ax", "ay", "az")
RECONSTRUCTED = ("V", "alpha", "beta", "phi", "theta", "psi", "h")
REQUIRED = KINEMATIC_INPUTS + ("V", "alpha", "beta", "phi", "theta")
INITIAL = ("u", "v", "w", "phi", "theta", "psi", "h")

ITERATIONS = 6
"""Most Gauss-Newton iterations of a reconstruction: the kinematics are nearly linear in the initial
state and the errors, so the cost settles in three or four."""

SETTLED = 0.01
"""Change of ``-2 ln L`` (``n sum ln R``) between iterations below which a reconstruction has converged:
a hundredth of a unit, far below any test's threshold."""

INPUT_DRAWS = 100
"""Monte Carlo draws of input noise for the estimate's covariance (its variance to about 15 %)."""


def pool(record: FlightRecord) -> list[SensorEffect]:
    """The instrument errors a record can reveal (scale factors only of excited channels)."""
    errors = [SensorEffect("bias", ch) for ch in KINEMATIC_INPUTS]
    errors += [SensorEffect("scale", ch) for ch in ("p", "q", "r") if excited(record[ch])]
    errors += [SensorEffect("bias", ch) for ch in ("V", "alpha", "beta", "phi", "theta")]
    errors += [SensorEffect("scale", ch) for ch in ("V", "alpha", "beta") if excited(record[ch])]
    return errors


def _integrate(t: np.ndarray, inputs: np.ndarray, x0: np.ndarray) -> np.ndarray:
    """RK4 of the kinematics (module docstring) for a batch: ``inputs`` ``(B, n, 6)``, ``x0`` ``(B, 7)`` -> ``(B, n, 7)``."""
    def rate(x, u):
        uu, vv, ww, phi, theta = x[:, 0], x[:, 1], x[:, 2], x[:, 3], x[:, 4]
        p, q, r, ax, ay, az = u.T
        sphi, cphi, sth, cth = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        turn = q * sphi + r * cphi
        # Filled column by column: np.stack of the seven was a quarter of a reconstruction's time.
        out = np.empty_like(x)
        out[:, 0] = r * vv - q * ww + ax - G0 * sth
        out[:, 1] = p * ww - r * uu + ay + G0 * cth * sphi
        out[:, 2] = q * uu - p * vv + az + G0 * cth * cphi
        out[:, 3] = p + sth / cth * turn
        out[:, 4] = q * cphi - r * sphi
        out[:, 5] = turn / cth
        out[:, 6] = uu * sth - vv * sphi * cth - ww * cphi * cth
        return out

    dt = (t[-1] - t[0]) / (len(t) - 1)
    X = np.empty(inputs.shape[:2] + (7,))
    x = X[:, 0] = x0
    for k in range(len(t) - 1):
        u0, u1 = inputs[:, k], inputs[:, k + 1]
        um = 0.5 * (u0 + u1)
        k1 = rate(x, u0)
        k2 = rate(x + 0.5 * dt * k1, um)
        k3 = rate(x + 0.5 * dt * k2, um)
        k4 = rate(x + dt * k3, u1)
        x = X[:, k + 1] = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return X


@dataclasses.dataclass(frozen=True, repr=False)
class Reconstruction(Summarised):
    """A maximum-likelihood flight-path reconstruction of one record.

    Attributes
    ----------
    outputs : the reconstructed channels the record holds.
    parameters : estimated names: initial states (``u0``, ...) then the errors' effect names.
    errors : the instrument errors estimated.
    values : estimates, ``parameters`` order (m/s, rad, m; errors in SI, scale as a fraction).
    residuals : ``(n, n_outputs)`` recorded minus reconstructed.
    R : noise variances of the outputs.
    covariance : plain Cramér-Rao covariance (white output noise, exact inputs).
    coloured : the covariance the tests use: the larger, element by element, of the bound corrected
        for coloured residuals and the plain bound plus the scatter that the inputs' own noise causes.
    sensitivities : ``(n, n_outputs, n_parameters)``.
    """

    outputs: tuple[str, ...]
    parameters: tuple[str, ...]
    errors: tuple[SensorEffect, ...]
    values: np.ndarray
    residuals: np.ndarray
    R: np.ndarray
    covariance: np.ndarray
    coloured: np.ndarray
    sensitivities: np.ndarray

    @property
    def rms(self) -> dict[str, float]:
        return dict(zip(self.outputs, np.sqrt(np.mean(self.residuals**2, axis=0)).tolist()))

    def to_json(self) -> dict[str, object]:
        """Estimates with their (coloured) standard deviations and the residuals' RMS, SI units."""
        std = np.sqrt(np.diag(self.coloured))
        return {"parameters": {n: {"value": float(v), "std": float(s)} for n, v, s in zip(self.parameters, self.values, std)},
                "rms": self.rms}

    def error(self, effect: SensorEffect) -> tuple[float, float]:
        """Estimate of an error and its coloured-residual standard deviation."""
        i = len(self.parameters) - len(self.errors) + self.errors.index(effect)
        return float(self.values[i]), float(np.sqrt(self.coloured[i, i]))

    def summary(self) -> str:
        lines = ["flight-path reconstruction: residual rms " + ", ".join(f"{n} {v:.3g}" for n, v in self.rms.items())]
        for effect in self.errors:
            value, std = self.error(effect)
            lines.append(f"  {effect.name} = {describe_value(effect, value)} (coloured std {describe_value(effect, std).lstrip('+')})")
        return "\n".join(lines)


class _Model:
    """The reconstruction of one record as a function of initial state and instrument errors."""

    def __init__(self, record: FlightRecord) -> None:
        record.require(REQUIRED, "the flight-path reconstruction")
        self.record = record
        self.outputs = tuple(ch for ch in RECONSTRUCTED if ch in record)
        # psi and h feed nothing else: without their channels their initial values are not estimated.
        self.initial = [i for i, name in enumerate(INITIAL) if name not in ("psi", "h") or name in record]
        self.measured = np.column_stack([record[ch] for ch in self.outputs])
        V, a, b = record["V"][0], record["alpha"][0], record["beta"][0]
        guess = [V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b), record["phi"][0], record["theta"][0],
                 record["psi"][0] if "psi" in record else 0.0, record["h"][0] if "h" in record else 0.0]
        self.x0_guess = np.array(guess)
        self.inputs = np.stack([record[ch] for ch in KINEMATIC_INPUTS], axis=-1)

    def steps(self, errors: Sequence[SensorEffect]) -> np.ndarray:
        """Finite-difference steps: 1 mm/s, 10 urad, 1 cm for the initial state; 1e-4 of an error's scale."""
        initial = np.array([1e-3, 1e-3, 1e-3, 1e-5, 1e-5, 1e-5, 1e-2])[self.initial]
        size = [1e-4 if e.kind == "scale" else 1e-4 * max(float(np.sqrt(np.mean(self.record[e.channel] ** 2))), 1e-2)
                for e in errors]
        return np.concatenate([initial, size])

    def fly(self, theta: np.ndarray, errors: Sequence[SensorEffect], noise: np.ndarray | None = None) -> np.ndarray:
        """Predicted recordings ``(B, n, n_outputs)`` for parameter rows ``theta`` (``(B, P)``), with
        ``noise`` (``(B, n, 6)``) added to the recorded inputs when given."""
        B = theta.shape[0]
        x0 = np.tile(self.x0_guess, (B, 1))
        x0[:, self.initial] = theta[:, : len(self.initial)]
        inputs = np.repeat(self.inputs[None], B, axis=0) + (0.0 if noise is None else noise)
        bias, scale = np.zeros((B, len(self.outputs))), np.ones((B, len(self.outputs)))
        for j, effect in enumerate(errors):
            value = theta[:, len(self.initial) + j]
            if effect.channel in KINEMATIC_INPUTS:
                i = KINEMATIC_INPUTS.index(effect.channel)
                inputs[:, :, i] = inputs[:, :, i] - value[:, None] if effect.kind == "bias" else inputs[:, :, i] / (1.0 + value[:, None])
            else:
                i = self.outputs.index(effect.channel)
                if effect.kind == "bias":
                    bias[:, i] += value
                else:
                    scale[:, i] *= 1.0 + value
        X = _integrate(self.record.t, inputs, x0)
        u, v, w = X[..., 0], X[..., 1], X[..., 2]
        V = np.sqrt(u**2 + v**2 + w**2)
        channels = {"V": V, "alpha": np.arctan2(w, u), "beta": np.arcsin(np.clip(v / V, -1.0, 1.0)),
                    "phi": X[..., 3], "theta": X[..., 4], "psi": X[..., 5], "h": X[..., 6]}
        return np.stack([channels[ch] for ch in self.outputs], axis=-1) * scale[:, None] + bias[:, None]

    def sensitivities(self, theta: np.ndarray, errors: Sequence[SensorEffect]) -> tuple[np.ndarray, np.ndarray]:
        """Residual ``(n, n_out)`` and forward-difference output sensitivities ``(n, n_out, P)``."""
        d = self.steps(errors)
        y = self.fly(np.vstack([theta, theta + np.diag(d)]), errors)
        return self.measured - y[0], ((y[1:] - y[0]) / d[:, None, None]).transpose(1, 2, 0)


def reconstruct(record: FlightRecord, errors: Sequence[SensorEffect] = (), *, tests: bool = True) -> Reconstruction:
    """Maximum-likelihood flight-path reconstruction of ``record`` estimating ``errors`` with the initial state.

    ``tests`` False skips the coloured-residual and input-noise covariances (a fifth of the time) for a
    caller that needs only the fit's likelihood: ``coloured`` is then the plain bound."""
    model = _Model(record)
    errors = tuple(errors)
    theta = np.concatenate([model.x0_guess[model.initial], np.zeros(len(errors))])
    cost = np.inf
    for iteration in range(ITERATIONS + 1):
        v, S = model.sensitivities(theta, errors)
        R = np.maximum(np.mean(v**2, axis=0), 1e-30)
        previous, cost = cost, record.n * float(np.sum(np.log(R)))
        # Settled when -2 ln L moves by less than SETTLED: the flights that remain would not change it.
        if abs(previous - cost) < SETTLED or iteration == ITERATIONS:
            break
        M = np.einsum("kip,kiq->pq", S / R[None, :, None], S)
        # Scaled to a unit diagonal: initial speeds and angles differ by 1e4 in size.
        theta = theta + levenberg_marquardt_step(M, np.einsum("kip,ki->p", S / R[None, :, None], v), 0.0)
    # scaled: the initial speeds and angles beside the sensor errors differ by decades in size
    covariance = scaled_inverse(np.einsum("kip,kiq->pq", S / R[None, :, None], S))
    names = tuple(f"{INITIAL[i]}0" for i in model.initial) + tuple(e.name for e in errors)
    if not tests:
        return Reconstruction(model.outputs, names, errors, theta, v, R, covariance, covariance, S)
    coloured = coloured_covariance(S, v, R, covariance)
    total = covariance + _input_noise_covariance(model, theta, errors, S, R, covariance)
    return Reconstruction(model.outputs, names, errors, theta, v, R, covariance, np.maximum(coloured, total), S)


def _input_noise_covariance(model: _Model, theta: np.ndarray, errors: Sequence[SensorEffect], S: np.ndarray,
                            R: np.ndarray, covariance: np.ndarray) -> np.ndarray:
    """Covariance of the estimate from the noise of the integrated inputs, by Monte Carlo.

    The output-noise bound treats the gyros and accelerometers as exact, but their noise integrates
    to a random walk whose record-long mean is a bias no fit can tell from a true one. Each of
    :data:`INPUT_DRAWS` draws of white input noise (each channel at its own level,
    :func:`~sid.diagnosis.effects.base.noise_level`) moves the reconstruction by ``dy``, and the estimate by
    the Gauss-Newton step ``M^-1 S^T W dy``; the draws' scatter is the covariance. The draws are seeded:
    the verdict on a record does not change from run to run.
    """
    sigma = np.array([noise_level(model.inputs[:, i]) for i in range(len(KINEMATIC_INPUTS))])
    noise = np.random.default_rng(0).standard_normal((INPUT_DRAWS,) + model.inputs.shape) * sigma
    y = model.fly(np.tile(theta, (INPUT_DRAWS + 1, 1)), errors, noise=np.concatenate([np.zeros((1,) + model.inputs.shape), noise]))
    moves = np.einsum("pq,kiq,bki->bp", covariance, S / R[None, :, None], y[1:] - y[0])
    return moves.T @ moves / INPUT_DRAWS


def screen(record: FlightRecord, fit: Reconstruction, errors: Sequence[SensorEffect]) -> np.ndarray:
    """Plain score statistic of each of ``errors`` at the reconstruction ``fit`` (0 where not separable)."""
    model = _Model(record)
    base = np.concatenate([fit.values, np.zeros(len(errors))])
    d = model.steps(errors)[len(model.initial):]
    rows = np.tile(base, (len(errors) + 1, 1))
    rows[1:, len(fit.values):] += np.diag(d)
    y = model.fly(rows, errors)
    W = 1.0 / fit.R
    out = np.zeros(len(errors))
    for i in range(len(errors)):
        s_perp = project_out((y[i + 1] - y[0]) / d[i], fit.sensitivities, W, fit.covariance)
        if s_perp is not None:
            out[i] = float(np.sum(s_perp * W * fit.residuals)) ** 2 / float(np.sum(s_perp * W * s_perp))
    return out


class Compatibility(Detector):
    """Instrument errors that make the recorded channels kinematically inconsistent.

    Parameters
    ----------
    shortlist : errors (best screening score, summed over records) fitted with the initial state.
    """

    name = "compatibility"

    def __init__(self, shortlist: int = 3) -> None:
        self.shortlist = shortlist
        self._memo: dict[bytes, list[Candidate]] = {}

    @staticmethod
    def _usable(context: FitContext) -> bool:
        return all(r.has(*REQUIRED) for r in context.records)

    def pool_size(self, context: FitContext) -> int:
        return len(pool(context.records[0])) if self._usable(context) else 0

    def candidates(self, context: FitContext) -> list[Candidate]:
        if not self._usable(context):
            return []
        # The reconstruction reads only the records: between corrections of a record it is the same.
        key = hashlib.blake2b(b"".join(r[ch].tobytes() for r in context.records for ch in REQUIRED + ("t", "psi", "h") if ch in r)).digest()
        if key not in self._memo:
            self._memo[key] = self._find(context)
        start = context.start()
        return [dataclasses.replace(c, start=start) for c in self._memo[key]]

    def _find(self, context: FitContext) -> list[Candidate]:
        records = context.records
        errors = [e for e in pool(records[0]) if all(e in pool(r) for r in records[1:])]
        try:
            base = [reconstruct(r, tests=False) for r in records]  # screened by the plain score
        except RecordError:
            return []
        scores = sum(screen(r, fit, errors) for r, fit in zip(records, base))
        out = []
        for i in np.argsort(-scores)[: self.shortlist]:
            if scores[i] <= 0.0:
                continue
            effect = errors[i]
            fits = [reconstruct(r, [effect]) for r in records]
            # Inverse-variance combination over records: one instrument, one error.
            values, stds = np.array([f.error(effect) for f in fits]).T
            weight = 1.0 / stds**2
            value = float(np.sum(weight * values) / np.sum(weight))
            std = float(1.0 / np.sqrt(np.sum(weight)))
            worst = max(base[0].rms, key=lambda ch: base[0].rms[ch] / np.sqrt(fits[0].R[fits[0].outputs.index(ch)]))
            out.append(CorrectionCandidate(
                effect=effect, score=float(scores[i]), statistic=(value / std) ** 2, estimate=value,
                evidence=(f"flight-path reconstruction: {effect.name} = {describe_value(effect, value)} "
                          f"(coloured std {describe_value(effect, std).lstrip('+')}); the {worst} residual falls from "
                          f"rms {base[0].rms[worst]:.3g} to {fits[0].rms[worst]:.3g} with it"),
                likelihood=RECONSTRUCTION))
        return sorted(out, key=lambda c: -c.statistic)
