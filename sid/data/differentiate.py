"""Smoothing and numerical differentiation of uniformly sampled signals.

Equation-error regression needs the angular accelerations (and other derivatives) that a flight
record does not measure; Hall, Gupta and Tyler differentiate the measured rates numerically. Two smoothers:

* :func:`savgol`: local polynomial (Savitzky-Golay) fits, a short FIR filter;
* :func:`fourier_smooth`: global Fourier smoothing (Morelli; Klein & Morelli, *Aircraft System
  Identification*, 2006, sec. 11.2) with a cut-off chosen from the noise floor of the spectrum.

Both take ``x`` of shape ``(n_samples,)`` or ``(n_samples, n_channels)`` sampled every ``dt``
seconds, work on all channels at once, and return a :class:`Smoothed` of the same shape. The
derivative is in units of x per second.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.special

from sid.errors import ModelError

__all__ = ["Smoothed", "fourier_smooth", "savgol"]

# Only numpy and scipy.special: scipy.signal, scipy.stats and scipy.ndimage would add about a second to the
# start of every command that regresses, more than the regression takes on a 600-sample record.

_CHI2_1_MEDIAN = float(scipy.special.chdtri(1, 0.5))
"""Median of chi-square with one degree of freedom: the power of one sine-series coefficient of
white noise is its variance times a chi2(1) variable, so median / this is a robust variance."""

_END_ORDER = 3
"""Degree of the local fits that estimate the values and curvatures at the record ends."""

_FALSE_ALARM = 0.01
"""Probability that noise alone anywhere in the band is taken for signal when choosing a cut-off."""


@dataclass(frozen=True)
class Smoothed:
    """A smoothed signal and its time derivative.

    Attributes
    ----------
    value : ndarray
        Smoothed signal, the shape of the input.
    derivative : ndarray
        Its time derivative, in units of the input per second.
    method : str
        ``"savgol"`` or ``"fourier"``.
    cutoff_hz : float or ndarray or None
        Fourier smoother: cut-off frequency in Hz (one per channel for 2-D input). None for savgol.
    window_s : float or ndarray or None
        Savitzky-Golay: window length in seconds (from first to last sample of the window; one per
        channel for 2-D input). None for the Fourier smoother.
    """

    value: np.ndarray
    derivative: np.ndarray
    method: str
    cutoff_hz: float | np.ndarray | None = None
    window_s: float | np.ndarray | None = None


def savgol(x, dt, window_s=None, order=3) -> Smoothed:
    """Savitzky-Golay smoothing and differentiation (as :func:`scipy.signal.savgol_filter` with ``mode="interp"``).

    Each sample is replaced by the value (and slope) at its centre of a least-squares polynomial of
    degree ``order`` over a window of ``2M + 1`` samples; near the ends the polynomial fitted to the
    first (last) window is evaluated, so there is no edge transient.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, n_channels)
        Uniformly sampled signal(s).
    dt : float
        Sampling interval in seconds.
    window_s : float, optional
        Window length in seconds, ``2 M dt``; rounded to the nearest whole number of sample pairs.
        Default: per channel, the window whose -3 dB frequency (Schafer's approximation,
        ``f_3dB / (fs / 2) = (N + 1) / (3.2 M - 4.6)`` with N the order rounded down to even) equals
        the cut-off that :func:`fourier_smooth` would choose from the noise floor of the spectrum.
    order : int
        Degree of the local polynomial (at least 1, since the slope is wanted).

    Returns
    -------
    Smoothed
        With ``window_s`` the window used, per channel for 2-D input.
    """
    if not isinstance(order, (int, np.integer)) or order < 1:
        raise ModelError(f"The Savitzky-Golay order must be an integer of at least 1; got {order!r}.")
    min_half = _min_half_width(order)
    X, one_d, dt = _check_signal(x, dt, minimum=2 * min_half + 1, what=f"savgol of order {order}")
    n, n_ch = X.shape
    max_half = (n - 1) // 2
    if window_s is None:
        half = _savgol_half_width(_auto_cutoff(_detrend_line(X), dt), dt, order, n)
    else:
        try:
            half_given = int(round(float(window_s) / (2.0 * dt)))
        except (TypeError, ValueError, OverflowError):
            half_given = -1
        if not min_half <= half_given <= max_half:
            raise ModelError(
                f"window_s = {window_s!r} s does not fit: a Savitzky-Golay fit of order {order} on "
                f"{n} samples at dt = {dt:g} s needs a window between {2 * min_half * dt:g} s and "
                f"{2 * max_half * dt:g} s."
            )
        half = np.full(n_ch, half_given)
    value = np.empty_like(X)
    derivative = np.empty_like(X)
    # One filter per distinct window, each over all the channels that share it.
    for h in np.unique(half):
        cols = half == h
        value[:, cols] = _savgol_filter(X[:, cols], h, order, 0, dt)
        derivative[:, cols] = _savgol_filter(X[:, cols], h, order, 1, dt)
    window = 2.0 * half * dt
    return Smoothed(
        value=value[:, 0] if one_d else value,
        derivative=derivative[:, 0] if one_d else derivative,
        method="savgol",
        window_s=float(window[0]) if one_d else window,
    )


def fourier_smooth(x, dt, cutoff_hz=None) -> Smoothed:
    """Global Fourier smoothing and differentiation (after Morelli).

    1. Detrend: remove the cubic that has the signal's values and curvatures (second derivatives) at
       both ends, estimated by local cubic fits over a window matched to the cut-off. The detrended
       signal is zero with zero curvature at both ends, so its odd extension of period ``2 T``
       (``T = (n - 1) dt``) is continuous up to its third derivative: its Fourier coefficients fall
       off as ``1/f^5`` and the truncated series of the derivative barely rings at the record ends.
       (Removing only the straight line through the end points leaves a kink in the slope of the
       extension's derivative: coefficients fall off as ``1/f^3``, the leakage raises the cut-off,
       and for a sum of sines at 1 % noise the derivative error is about twice as large inside the
       record and three times as large over its first and last second.)
    2. FFT of the extension: a sine series with lines every ``1 / (2 T)`` Hz.
    3. Filter. With ``cutoff_hz`` given, keep the lines up to it and drop the rest. Otherwise choose
       the cut-off from the spectrum: the noise floor ``N^2`` (white-noise power per line) is
       estimated robustly (median) over the upper half of the band, which assumes the signal lives
       below half the Nyquist frequency (sampling at four times its bandwidth or more); the cut-off is
       the highest frequency at which the power ``P``, averaged over a few neighbouring lines, still
       exceeds the floor at a 1 % false-alarm rate over the whole band, i.e. where the signal
       spectrum meets the noise floor. Below it each line is weighted by the Wiener gain
       ``S^2 / (S^2 + N^2) = 1 - N^2 / P``, which rolls off towards the floor.
    4. The derivative multiplies each line by ``j omega``; the cubic's derivative is added back.

    Parameters
    ----------
    x : array_like, shape (n,) or (n, n_channels)
        Uniformly sampled signal(s).
    dt : float
        Sampling interval in seconds.
    cutoff_hz : float or array_like, optional
        Cut-off frequency in Hz, in ``(0, 1 / (2 dt)]``; one for all channels or one per channel.
        Default: chosen per channel from the noise floor (above).

    Returns
    -------
    Smoothed
        With ``cutoff_hz`` the cut-off used, per channel for 2-D input. A channel in which no line
        stands out of the noise gets cut-off 0 and is smoothed to the end-fitted cubic.
    """
    X, one_d, dt = _check_signal(x, dt, minimum=8, what="fourier_smooth")
    n, n_ch = X.shape
    nyquist = 0.5 / dt
    if cutoff_hz is None:
        first_guess = _auto_cutoff(_detrend_line(X), dt)
    else:
        cutoff = np.asarray(cutoff_hz, dtype=float).reshape(-1)
        if cutoff.size == 1:
            cutoff = np.full(n_ch, cutoff[0])
        if cutoff.shape != (n_ch,) or not np.all((cutoff > 0) & (cutoff <= nyquist)):
            raise ModelError(
                f"cutoff_hz must be one frequency, or one per channel ({n_ch}), in (0, {nyquist:g}] "
                f"Hz (the Nyquist frequency at dt = {dt:g} s); got {cutoff_hz!r}."
            )
        first_guess = cutoff
    trend, trend_rate = _end_cubic(X, dt, _savgol_half_width(first_guess, dt, _END_ORDER, n))
    xd = X - trend
    xd[[0, -1]] = 0.0  # the end samples are replaced by their local fits
    coef, freq = _odd_spectrum(xd, dt)
    if cutoff_hz is None:
        power = np.abs(coef) ** 2
        floor = _noise_floor(power, freq)
        averaged = _average_lines(power)
        cutoff = _cutoff_from_floor(averaged, floor, freq)
        ratio = np.divide(floor, averaged, out=np.ones_like(averaged), where=averaged > 0)
        gain = np.clip(1.0 - ratio, 0.0, 1.0)
        gain[freq[:, None] > cutoff] = 0.0
    else:
        gain = (freq[:, None] <= cutoff).astype(float)
    filtered = coef * gain
    length = 2 * (n - 1)
    omega = 2.0 * np.pi * freq[:, None]
    value = np.fft.irfft(filtered, n=length, axis=0)[:n] + trend
    derivative = np.fft.irfft(1j * omega * filtered, n=length, axis=0)[:n] + trend_rate
    return Smoothed(
        value=value[:, 0] if one_d else value,
        derivative=derivative[:, 0] if one_d else derivative,
        method="fourier",
        cutoff_hz=float(cutoff[0]) if one_d else cutoff,
    )


def _check_signal(x, dt, *, minimum, what):
    X = np.asarray(x, dtype=float)
    if X.ndim not in (1, 2):
        raise ModelError(
            f"{what} takes a 1-D signal or a 2-D array (samples x channels); got shape {X.shape}."
        )
    one_d = X.ndim == 1
    if one_d:
        X = X[:, None]
    if X.shape[0] < minimum:
        raise ModelError(f"{what} needs at least {minimum} samples; got {X.shape[0]}.")
    bad = np.flatnonzero(~np.all(np.isfinite(X), axis=0))
    if bad.size:
        k = int(np.flatnonzero(~np.isfinite(X[:, bad[0]]))[0])
        channel = "" if one_d else f" in channel {bad[0]}"
        raise ModelError(f"The signal has non-finite values{channel} (the first at sample {k}).")
    try:
        dt = float(dt)
    except (TypeError, ValueError):
        dt = float("nan")
    if not (np.isfinite(dt) and dt > 0):
        raise ModelError(f"The sampling interval dt must be a positive number of seconds; got {dt!r}.")
    return X, one_d, dt


def _detrend_line(X):
    """The signal less the straight line through its end samples (zero at both ends)."""
    n = X.shape[0]
    slope = (X[-1] - X[0]) / (n - 1)
    return X - X[0] - slope * np.arange(n)[:, None]


def _savgol_half_width(cutoff, dt, order, n):
    """Half-width M (samples) of the Savitzky-Golay window whose -3 dB frequency is ``cutoff`` Hz
    (Schafer, IEEE Signal Processing Magazine 28(4), 2011: ``f_3dB / (fs / 2) = (N + 1) / (3.2 M -
    4.6)``, N the order rounded down to even, since orders 2k and 2k + 1 smooth alike), clipped to
    what the order and the record allow."""
    n_even = order - order % 2
    with np.errstate(divide="ignore"):
        half = ((n_even + 1) * 0.5 / (dt * np.asarray(cutoff, dtype=float)) + 4.6) / 3.2
    return np.rint(np.clip(half, _min_half_width(order), (n - 1) // 2)).astype(int)


def _local_fit(half, order, deriv, dt, at):
    """Weights ``(len(at), 2 half + 1)`` that give the ``deriv``-th derivative (per second^deriv), at
    the offsets ``at`` (samples from the window's centre), of the degree-``order`` least-squares
    polynomial through a window of ``2 half + 1`` samples."""
    # in half-widths, so the powers stay near 1 and the fit well conditioned whatever the window
    offsets = np.arange(-half, half + 1) / half
    powers = np.arange(order + 1)
    fit = np.linalg.pinv(offsets[:, None] ** powers)  # polynomial coefficients from the window's samples
    at = np.asarray(at, dtype=float)[:, None] / half
    kept = powers[deriv:]
    basis = scipy.special.poch(kept - deriv + 1, deriv) * at ** (kept - deriv)  # d^deriv/du^deriv of u^k
    return basis @ fit[deriv:] / (half * dt) ** deriv


def _savgol_filter(X, half, order, deriv, dt):
    """The Savitzky-Golay filter of ``X`` (samples x channels) along its samples: each interior
    sample gets the fit centred on it, the first and last ``half`` the fit of the first and last
    window evaluated at their places (scipy's ``mode="interp"``)."""
    w = 2 * half + 1
    centre = _local_fit(half, order, deriv, dt, [0.0])[0]
    windows = np.lib.stride_tricks.sliding_window_view(X, w, axis=0)  # (n - w + 1, channels, w)
    out = np.empty_like(X)
    out[half:X.shape[0] - half] = windows @ centre
    ends = _local_fit(half, order, deriv, dt, np.arange(-half, half + 1))
    out[:half] = (ends @ X[:w])[:half]
    out[X.shape[0] - half:] = (ends @ X[-w:])[half + 1:]
    return out


def _min_half_width(order):
    """Smallest half-width whose odd window ``2 M + 1`` exceeds the polynomial order."""
    return (order + 1) // 2


def _end_cubic(X, dt, half):
    """The cubic through the values and curvatures of each channel at both ends, estimated by cubic
    least-squares fits over the first and last ``2 half + 1`` samples; returns it and its derivative
    (units per second) at every sample."""
    n = X.shape[0]
    ends = np.empty((4, X.shape[1]))  # value at 0, value at T, curvature at 0, curvature at T
    for h in np.unique(half):
        cols = half == h
        w = 2 * h + 1
        for row, deriv in ((0, 0), (2, 2)):
            first, last = _local_fit(h, _END_ORDER, deriv, dt, [-h, h])
            ends[row, cols] = first @ X[:w, cols]
            ends[row + 1, cols] = last @ X[-w:, cols]
    x0, x1, a0, a1 = ends
    T = (n - 1) * dt
    c2 = 0.5 * a0
    c3 = (a1 - a0) / (6.0 * T)
    c1 = (x1 - x0 - c2 * T**2 - c3 * T**3) / T
    t = dt * np.arange(n)[:, None]
    return x0 + t * (c1 + t * (c2 + t * c3)), c1 + t * (2.0 * c2 + 3.0 * c3 * t)


def _odd_spectrum(xd, dt):
    """rfft of the odd extension ``[x_0 .. x_{n-1}, -x_{n-2} .. -x_1]`` (period ``2 (n - 1)``) of a
    signal that is zero at both ends, with the frequency of each line in Hz (0 to Nyquist)."""
    n = xd.shape[0]
    extended = np.concatenate([xd, -xd[-2:0:-1]], axis=0)
    coef = np.fft.rfft(extended, axis=0)
    freq = np.arange(coef.shape[0]) / (2 * (n - 1) * dt)
    return coef, freq


def _noise_floor(power, freq):
    """White-noise power per line, from the median over the upper half of the band."""
    upper = freq > 0.5 * freq[-1]
    return np.median(power[upper], axis=0) / _CHI2_1_MEDIAN


def _average_width(n_lines: int) -> int:
    """Odd number of neighbouring lines to average: about 1 % of the band, at least 5."""
    return max(5, (n_lines // 100) | 1)


def _average_lines(power):
    """The running mean of ``power`` over ``_average_width`` lines, centred, the end lines repeated
    beyond the band."""
    half = _average_width(power.shape[0]) // 2
    padded = np.concatenate([np.repeat(power[:1], half, axis=0), power, np.repeat(power[-1:], half, axis=0)])
    total = np.concatenate([np.zeros((1, power.shape[1])), np.cumsum(padded, axis=0)])
    return (total[2 * half + 1:] - total[:-2 * half - 1]) / (2 * half + 1)


def _cutoff_from_floor(averaged, floor, freq):
    """Highest frequency where the averaged power exceeds the noise floor at the false-alarm rate.

    An average of w lines of white noise is ``floor * chi2(w) / w``; the band holds about
    ``n_lines / w`` independent such averages, hence the Bonferroni-corrected quantile.
    """
    w = _average_width(averaged.shape[0])
    groups = max(1, averaged.shape[0] // w)
    level = scipy.special.chdtri(w, _FALSE_ALARM / groups) / w
    above = averaged[1:] > level * floor
    last = averaged.shape[0] - 1 - np.argmax(above[::-1], axis=0)
    return np.where(np.any(above, axis=0), freq[last], 0.0)


def _auto_cutoff(xd, dt):
    coef, freq = _odd_spectrum(xd, dt)
    power = np.abs(coef) ** 2
    return _cutoff_from_floor(_average_lines(power), _noise_floor(power, freq), freq)
