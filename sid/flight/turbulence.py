"""Dryden atmospheric turbulence (MIL-F-8785C form), the process noise of simulated flights.

Only the translational gusts are modelled (the rotational ones matter for long, flexible wings
rather than for identification maneuvers). Gusts are frozen turbulence swept past at the trim
airspeed: a time series of body-axis wind velocity that the aerodynamics see and the kinematics
do not.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from sid.errors import ConfigError

INTENSITIES = {"light": 1.0, "moderate": 2.0, "severe": 4.0}
"""Turbulence intensity (RMS vertical gust, m/s) of the usual categories at medium altitude."""


@dataclasses.dataclass(frozen=True)
class Dryden:
    """Dryden spectra of the three gust components.

    Attributes
    ----------
    sigma_u, sigma_v, sigma_w : RMS gust velocities along body x, y, z, m/s.
    L_u, L_v, L_w : scale lengths, m (MIL-F-8785C above 2000 ft: 533 m, 267 m, 267 m).
    """

    sigma_u: float = 2.0
    sigma_v: float = 2.0
    sigma_w: float = 2.0
    L_u: float = 533.4
    L_v: float = 266.7
    L_w: float = 266.7

    @classmethod
    def from_intensity(cls, intensity: str | float) -> Dryden:
        """Isotropic turbulence of a named intensity (``light``, ``moderate``, ``severe``) or an RMS in m/s."""
        if isinstance(intensity, str):
            if intensity not in INTENSITIES:
                raise ConfigError(f"turbulence intensity '{intensity}' is unknown (known: {', '.join(INTENSITIES)}, or an RMS in m/s)")
            sigma = INTENSITIES[intensity]
        else:
            sigma = float(intensity)
        if not sigma >= 0.0:
            raise ConfigError(f"turbulence RMS must be non-negative, got {sigma}")
        return cls(sigma, sigma, sigma)

    def psd(self, omega: np.ndarray, airspeed_mps: float) -> np.ndarray:
        """One-sided power spectral densities ``(len(omega), 3)`` in (m/s)^2 per rad/s of time frequency."""
        V = airspeed_mps
        out = []
        for sigma, L, lateral in ((self.sigma_u, self.L_u, False), (self.sigma_v, self.L_v, True), (self.sigma_w, self.L_w, True)):
            x = (L * omega / V) ** 2
            if lateral:
                out.append(sigma**2 * L / (np.pi * V) * (1.0 + 3.0 * x) / (1.0 + x) ** 2)
            else:
                out.append(sigma**2 * 2.0 * L / (np.pi * V) / (1.0 + x))
        return np.stack(out, axis=-1)

    def body_gusts(self, t: np.ndarray, airspeed_mps: float, rng: np.random.Generator) -> np.ndarray:
        """A gust time history ``(len(t), 3)``, m/s, at uniform times ``t`` (s), by spectral synthesis.

        Synthesised over twice the record length so the sum of harmonics does not repeat within it.
        """
        n = len(t)
        dt = (t[-1] - t[0]) / (n - 1)
        m = 2 * n
        omega = 2.0 * np.pi * np.fft.rfftfreq(m, dt)
        d_omega = omega[1]
        amplitude = np.sqrt(self.psd(omega, airspeed_mps) * d_omega)  # (m//2+1, 3)
        amplitude[0] = 0.0
        coeff = 0.5 * m * amplitude * (rng.standard_normal(amplitude.shape) - 1j * rng.standard_normal(amplitude.shape))
        return np.fft.irfft(coeff, n=m, axis=0)[:n]
