"""Fourier transforms of finite input signals, and the band that holds their energy.

Conventions: ``U(w) = integral of u(t) exp(-j w t) dt`` over the signal's support, ``w`` in rad/s,
``u`` in rad, so ``U`` is in rad·s and the energy spectrum ``|U(jw)|^2`` in rad²·s². By Parseval,
``integral of u^2 dt = (1/pi) * integral over w >= 0 of |U(jw)|^2 dw`` for a real signal.

Two exact building blocks cover every signal of :mod:`maneuvers.signals`: piecewise-linear pieces
(steps, pulses, multisteps with or without ramped edges, tabulated inputs; with no ramps these are
the familiar sinc sums) and finite sums of sines (sine pulses, sine doublets, multisines). A signal
with neither form (a sweep) is sampled finely and transformed as a piecewise-linear signal.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from maneuvers.errors import ManeuverError

# Cap on the (frequencies x segments) block evaluated at once: 2**20 complex values, 16 MB.
_BLOCK = 1 << 20


def piecewise_linear_transform(t: ArrayLike, u: ArrayLike, omega: ArrayLike) -> NDArray[np.complex128]:
    """Exact Fourier transform of the piecewise-linear signal through the knots ``(t, u)``.

    ``t`` (s) must be non-decreasing; a repeated time is a jump. The signal is zero outside
    ``[t[0], t[-1]]``. Each segment of length ``h`` about its midpoint ``m`` contributes
    ``exp(-j w m) h (mean(u) g(w h) + j du g'(w h))`` with ``g(x) = sin(x/2)/(x/2)``; with no slope
    (a step) that is the sinc term of a rectangular pulse. Returns ``U(jw)`` (rad·s) for ``omega``
    (rad/s), same shape as ``omega``.
    """
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float)
    omega = np.asarray(omega, dtype=float)
    h = np.diff(t)
    keep = h > 0.0  # a zero-length segment (a jump) has no area
    h = h[keep]
    mid = (0.5 * (t[:-1] + t[1:]))[keep]
    mean = (0.5 * (u[:-1] + u[1:]))[keep]
    rise = np.diff(u)[keep]
    flat = omega.ravel()
    result = np.empty(flat.shape, dtype=complex)
    step = max(1, _BLOCK // max(1, h.size))
    for first in range(0, flat.size, step):
        w = flat[first:first + step, None]
        x = w * h
        g = np.sinc(x / (2.0 * np.pi))
        small = np.abs(x) < 1e-3
        # the closed form of g' cancels badly near 0, where its series is exact to round-off
        safe = np.where(small, 1.0, x)
        g_prime = np.where(small, -x / 12.0 + x**3 / 480.0, (np.cos(x / 2.0) - g) / safe)
        terms = np.exp(-1j * w * mid) * h * (mean * g + 1j * rise * g_prime)
        result[first:first + step] = terms.sum(axis=1)
    return result.reshape(omega.shape)


def sine_sum_transform(omega: ArrayLike, amplitudes: ArrayLike, frequencies_rad_s: ArrayLike,
                       phases: ArrayLike, duration: float) -> NDArray[np.complex128]:
    """Exact Fourier transform of ``sum_k a_k sin(nu_k t + psi_k)`` on ``[0, duration)``.

    ``amplitudes`` (rad), ``frequencies_rad_s`` ``nu_k`` (rad/s) and ``phases`` ``psi_k`` (rad) are
    1-D and of one length; ``duration`` in s. Each sine is two complex exponentials, and a finite
    exponential ``exp(j nu t)`` on ``[0, D)`` transforms to ``D exp(j (nu - w) D/2) sinc((nu - w) D/2)``.
    Returns ``U(jw)`` (rad·s), same shape as ``omega`` (rad/s).
    """
    omega = np.asarray(omega, dtype=float)
    a = np.asarray(amplitudes, dtype=float)
    nu = np.asarray(frequencies_rad_s, dtype=float)
    psi = np.asarray(phases, dtype=float)
    flat = omega.ravel()
    result = np.empty(flat.shape, dtype=complex)
    step = max(1, _BLOCK // max(1, a.size))
    for first in range(0, flat.size, step):
        w = flat[first:first + step, None]
        up = _exponential(w, nu, duration) * np.exp(1j * psi)
        down = _exponential(w, -nu, duration) * np.exp(-1j * psi)
        result[first:first + step] = (-0.5j * a * (up - down)).sum(axis=1)
    return result.reshape(omega.shape)


def _exponential(w: NDArray, nu: NDArray, duration: float) -> NDArray[np.complex128]:
    """Transform of ``exp(j nu t)`` on ``[0, duration)`` at ``w``, broadcast."""
    delta = nu - w
    return duration * np.exp(0.5j * delta * duration) * np.sinc(delta * duration / (2.0 * np.pi))


def energy_band(u: ArrayLike, rate_hz: float, fractions: tuple[float, float] = (0.05, 0.95)
                ) -> tuple[float, float]:
    """Frequencies (Hz) below which the given ``fractions`` of a sampled signal's energy lie.

    ``u`` (rad) is sampled uniformly at ``rate_hz``. The energy spectrum is taken from a zero-padded
    FFT (four times the length, so that the bins are finer than the signal's own resolution) and
    accumulated over positive frequencies; the band edges are interpolated between bins. Raises
    :class:`ManeuverError` for a signal with no energy.
    """
    u = np.asarray(u, dtype=float)
    lower, upper = fractions
    if not 0.0 <= lower < upper <= 1.0:
        raise ManeuverError(f"energy band: fractions must satisfy 0 <= low < high <= 1, got {fractions}.")
    n = 1 << int(np.ceil(np.log2(max(2, 4 * u.size))))
    power = np.abs(np.fft.rfft(u, n)) ** 2
    power[1:(n + 1) // 2] *= 2.0  # fold negative frequencies (every bin but DC and Nyquist)
    total = power.sum()
    if total <= 0.0:
        raise ManeuverError("energy band: the signal is zero everywhere, so it has no energy band.")
    cumulative = np.cumsum(power) / total
    spacing = rate_hz / n
    # first bin reaching each fraction; interpolate within the bin that crosses it
    index = np.minimum(np.searchsorted(cumulative, [lower, upper], side="left"), cumulative.size - 1)
    before = np.where(index > 0, cumulative[np.maximum(index - 1, 0)], 0.0)
    crossed = cumulative[index] - before
    within = np.where(crossed > 0.0, ([lower, upper] - before) / np.where(crossed > 0.0, crossed, 1.0), 0.0)
    edges = np.maximum(index - 1 + within, 0.0) * spacing
    return float(edges[0]), float(edges[1])
