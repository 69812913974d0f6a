"""Sensor models: what the instruments add to the true motion.

Each recorded channel may carry white noise, a constant bias, a scale-factor error and a pure time
delay. Noise draws come from a caller's seeded generator, so a Monte Carlo of K draws is one clean
flight plus K cheap calls of :meth:`SensorModel.apply`.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping

import numpy as np

from sid.errors import ConfigError

DEFAULT_NOISE: Mapping[str, float] = {
    "V": 0.2, "alpha": 0.0017, "beta": 0.0017,
    "p": 0.0017, "q": 0.0017, "r": 0.0017,
    "phi": 0.0017, "theta": 0.0017, "psi": 0.0017,
    "ax": 0.05, "ay": 0.05, "az": 0.05, "h": 1.0,
}
"""Default noise standard deviations (SI units): 0.2 m/s airspeed, 0.1 deg (0.0017 rad) on angles,
0.1 deg/s on rates, 0.05 m/s^2 (about 5 mg) on accelerometers, 1 m altitude; surfaces, thrust and
time are recorded without noise. These are typical of flight-test instrumentation after filtering."""


@dataclasses.dataclass(frozen=True)
class SensorModel:
    """Errors added to true channels: ``measured(t) = (1 + scale) * true(t - delay) + bias + noise``.

    Attributes
    ----------
    noise : channel -> standard deviation of white noise, in the channel's SI unit.
    bias : channel -> constant offset, SI unit.
    scale : channel -> scale-factor error, fraction (0.03 is 3 % high).
    delay : channel -> pure time delay, s (interpolated, so fractions of a sample are exact for
        band-limited signals to first order).
    """

    noise: Mapping[str, float] = dataclasses.field(default_factory=lambda: dict(DEFAULT_NOISE))
    bias: Mapping[str, float] = dataclasses.field(default_factory=dict)
    scale: Mapping[str, float] = dataclasses.field(default_factory=dict)
    delay: Mapping[str, float] = dataclasses.field(default_factory=dict)

    @classmethod
    def noiseless(cls) -> SensorModel:
        return cls(noise={})

    def __post_init__(self) -> None:
        for kind in ("noise", "bias", "scale", "delay"):
            for channel, value in getattr(self, kind).items():
                if channel == "t":
                    raise ConfigError(f"sensor {kind}: the time channel 't' cannot carry sensor errors")
                if not np.isfinite(value) or (kind in ("noise", "delay") and value < 0.0):
                    raise ConfigError(f"sensor {kind} of '{channel}' must be a finite non-negative number, got {value!r}")

    def apply(self, clean: Mapping[str, np.ndarray], rng: np.random.Generator | int | None = None) -> dict[str, np.ndarray]:
        """Return the measured channels for the true ``clean`` ones (``t`` required, s).

        Channels the model does not mention pass unchanged; a channel the model mentions but
        ``clean`` lacks is ignored (the record simply has no such sensor).
        """
        rng = np.random.default_rng(rng)
        t = np.asarray(clean["t"], dtype=float)
        out = {}
        for name, values in clean.items():
            x = np.asarray(values, dtype=float)
            if name == "t":
                out[name] = x
                continue
            if self.delay.get(name, 0.0) > 0.0:
                x = np.interp(t - self.delay[name], t, x)
            x = (1.0 + self.scale.get(name, 0.0)) * x + self.bias.get(name, 0.0)
            sigma = self.noise.get(name, 0.0)
            if sigma > 0.0:
                x = x + sigma * rng.standard_normal(x.shape)
            out[name] = x
        return out
