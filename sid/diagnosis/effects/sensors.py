"""Sensor and control-channel errors: ``bias(CH)``, ``scale(CH)``, ``delay(CH)``.

The error model is :class:`sid.flight.sensors.SensorModel`'s, ``measured(t) = (1 + k) true(t - tau) + b``;
a record is corrected by :func:`corrected` (``x - b``, ``x / (1 + k)``, or the channel re-read at
``t + tau``, linearly interpolated, so a delay is a fraction of a sample as readily as a whole one).

Detection is the score test of :meth:`sid.diagnosis.effects.base.FitContext.score` on the output-error
residuals: the record is corrected by a small step of each error (``+-tau`` for a delay, central, as a
shift of a sampled signal has different slopes either side), the fitted model is flown along every
corrected copy in one batch, and the change of the residual is the error's sensitivity. It holds
both sides at once: a corrected fitted output changes what is compared (the residual follows the
channel, its derivative for a delay), a corrected control, forced state or accelerometer changes
the model's response. The test then correlates the residual with that sensitivity once the
estimated parameters' sensitivities are projected out, which is the cross-correlation of the
residual with the channel (bias, scale) or its derivative (delay) that the parameters cannot
absorb; the Gauss-Newton step is the error's estimate.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from sid.diagnosis.effects.base import OUTPUT_ERROR, Candidate, Detector, FitContext, noise_level
from sid.estimation.parameters import per_record
from sid.model.spec import ModelSpec
from sid.errors import EstimationError, RecordError
from sid.data.record import FlightRecord
from sid.model.terms import SENSOR_EFFECTS, SensorEffect

CONTROLS = ("de", "da", "dr")
SENSORS = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "ax", "ay", "az")
ANGLES = ("alpha", "beta", "phi", "theta", "psi", "de", "da", "dr")
RATES = ("p", "q", "r")
ATTITUDES = ("phi", "theta", "psi")
"""Attitude angles have no scale-factor error: an inertial platform or AHRS takes them from gyros it
keeps aligned with gravity, and its errors are misalignments, offsets of the angle (the error model
of flight-path reconstruction, :mod:`sid.diagnosis.effects.compatibility`, gives them a bias only).
A scale of an attitude is the same correction in output error as a scale of the rate gyro it
integrates (a model fitted to a rate read 4 % high integrates an attitude 4 % high), so offering it
would let the fit name the wrong instrument."""

EXCITATION = 10.0
"""A channel is excited when its standard deviation exceeds this many times its noise: a scale or a
delay of a channel that holds only noise would be fitted to the noise itself."""


def corrected(record: FlightRecord, effect: SensorEffect, value: float) -> FlightRecord:
    """``record`` with the error ``effect`` of size ``value`` removed (SI units; scale as a fraction, delay in s).

    A delayed control is re-read at ``t + tau`` by linear interpolation, the way the equations of
    motion read inputs between samples. A delayed sensor is shifted band-limited instead
    (:func:`advance`): interpolating its noise would average neighbouring samples and shrink the
    noise variance by up to a half, a gain in likelihood that no delay earned.
    """
    x = record[effect.channel]
    if effect.kind == "bias":
        fixed = x - value
    elif effect.kind == "scale":
        fixed = x / (1.0 + value)
    elif effect.channel in CONTROLS:
        fixed = np.interp(record.t + value, record.t, x)
    else:
        fixed = advance(x, value / record.dt)
    try:
        return record.with_channels(**{effect.channel: fixed})
    except RecordError as err:
        # The correction is the program's guess: what it makes of a channel is not the record's fault.
        raise EstimationError(f"the correction {effect.name} = {describe_value(effect, value)} makes channel "
                              f"'{effect.channel}' implausible ({str(err).split(': ', 1)[-1]})") from None


def advance(x: np.ndarray, samples: float) -> np.ndarray:
    """``x`` read ``samples`` (any real number) later, ``x(t + samples dt)``, by a band-limited shift.

    The phase of every Fourier component of the even extension ``[x, reversed x]`` (continuous
    where it wraps, so no ringing from the record's ends) turns by ``2 pi f samples``: an all-pass
    filter, which keeps white noise white and of the same variance.
    """
    n = len(x)
    spectrum = np.fft.rfft(np.concatenate([x, x[::-1]]))
    f = np.fft.rfftfreq(2 * n)
    return np.fft.irfft(spectrum * np.exp(2j * np.pi * f * samples), n=2 * n)[:n]


def excited(x: np.ndarray) -> bool:
    """Whether ``x`` varies well beyond its noise (see :data:`EXCITATION`)."""
    spread = float(np.std(x))
    return spread > 0.0 and spread > EXCITATION * noise_level(x)


def describe_value(effect: SensorEffect, value: float) -> str:
    """A sensor error in the units an engineer reads: ms, %, deg or deg/s, else SI."""
    if effect.kind == "delay":
        return f"{1e3 * value:.1f} ms"
    if effect.kind == "scale":
        return f"{100.0 * value:+.2f} %"
    if effect.channel in ANGLES:
        return f"{np.degrees(value):+.3f} deg"
    if effect.channel in RATES:
        return f"{np.degrees(value):+.3f} deg/s"
    return f"{value:+.4g} {'m/s' if effect.channel == 'V' else 'm/s^2'}"


@dataclasses.dataclass(frozen=True)
class CorrectionCandidate(Candidate):
    """A sensor error, added by correcting the records with its estimate and fitting again.

    ``start`` is the estimate the correction was found at (by name); an initial state of the
    corrected channel is corrected with it.
    """

    start: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def augment(self, spec: ModelSpec, records: Sequence[FlightRecord]) -> tuple[ModelSpec, list[FlightRecord], dict[str, float]]:
        fixed = [corrected(r, self.effect, self.estimate) for r in records]
        start = dict(self.start)
        initial = {str(p) for p in per_record("x0", [self.effect.channel], len(records))} & set(start)
        for name in initial if self.effect.kind != "delay" else ():
            value = start[name]
            start[name] = value - self.estimate if self.effect.kind == "bias" else value / (1.0 + self.estimate)
        return spec, fixed, start

    def data_term(self, spec: ModelSpec, n_samples: int) -> float:
        # Rescaling a fitted output rescales its residual variance: the likelihood of the data as
        # recorded carries the transformation's Jacobian, 2 N ln(1 + k) in -2 ln L.
        if self.effect.kind == "scale" and self.effect.channel in spec.outputs:
            return 2.0 * n_samples * float(np.log1p(self.estimate))
        return 0.0


class SensorErrors(Detector):
    """Bias, scale and delay of the record's control and sensor channels, by the score test.

    Parameters
    ----------
    channels : channels to examine; default the controls and the kinematic sensors the record has.
    kinds : of ``bias``, ``scale``, ``delay``.
    """

    name = "sensors"

    def __init__(self, channels: Sequence[str] | None = None, kinds: Sequence[str] = SENSOR_EFFECTS) -> None:
        self.channels = tuple(channels) if channels is not None else CONTROLS + SENSORS
        self.kinds = tuple(kinds)

    def _pool(self, context: FitContext) -> list[SensorEffect]:
        pool = []
        for channel in self.channels:
            if not all(channel in r for r in context.records):
                continue
            moving = all(excited(r[channel]) for r in context.records)
            pool += [SensorEffect(kind, channel) for kind in self.kinds
                     if kind == "bias" or (moving and not (kind == "scale" and channel in ATTITUDES))]
        return pool

    def pool_size(self, context: FitContext) -> int:
        return len(self._pool(context))

    def candidates(self, context: FitContext) -> list[Candidate]:
        pool = self._pool(context)
        if not pool:
            return []
        dv: list[list[np.ndarray]] = [[] for _ in pool]
        for k, record in enumerate(context.records):
            variants, steps = [record], []
            for effect in pool:
                step = _step(record, effect)
                signs = (1.0, -1.0) if effect.kind == "delay" else (1.0,)
                variants += [corrected(record, effect, sign * step) for sign in signs]
                steps.append((step, len(signs)))
            residuals = context.variant_residuals(k, variants)
            row = 1
            for i, (effect, (step, count)) in enumerate(zip(pool, steps)):
                low = residuals[row + 1] if count == 2 else residuals[0]
                sensitivity = (residuals[row] - low) / (count * step)
                if effect.kind == "scale" and effect.channel in context.spec.outputs:
                    # Rescaling a fitted output moves it by -k z; its noise would then correlate with
                    # the residual's own. The likelihood of the data as recorded sees -k y instead
                    # (the model output rescaled), and so does the score.
                    j = context.spec.outputs.index(effect.channel)
                    sensitivity[:, j] += residuals[0][:, j]
                dv[i].append(sensitivity)
                row += count
        out = []
        for effect, sensitivity in zip(pool, dv):
            score = context.score(sensitivity)
            if score.statistic <= 0.0:
                continue
            what = {"bias": "an offset of", "scale": "a scale change of", "delay": "a time shift of"}[effect.kind]
            out.append(CorrectionCandidate(
                effect=effect, score=score.statistic, statistic=score.statistic, estimate=score.estimate,
                evidence=(f"residual of {score.output} correlates {score.correlation:+.2f} with the response to {what} "
                          f"{effect.channel}; {effect.name} estimated {describe_value(effect, score.estimate)}"),
                likelihood=OUTPUT_ERROR, inflation=score.inflation, direction=score.direction,
                start=context.start()))
        return sorted(out, key=lambda c: -c.statistic)


def _step(record: FlightRecord, effect: SensorEffect) -> float:
    """Finite-difference step of an error: a quarter sample for a delay, 1e-4 relative otherwise."""
    if effect.kind == "delay":
        return 0.25 * record.dt
    if effect.kind == "scale":
        return 1e-4
    return 1e-4 * max(float(np.sqrt(np.mean(record[effect.channel] ** 2))), 1e-2)
