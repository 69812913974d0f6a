"""Multisine design: harmonics in a band, orthogonal channels, phases for a low peak factor.

A multisine of period ``T`` (s) is ``x(t) = sum_k a_k cos(2 pi k t / T + phi_k)`` over harmonics
``k`` of the base frequency ``1/T`` (Hz). Channels that share no harmonic are orthogonal over a
whole period, so their effects can be told apart in one maneuver; :func:`interleave` deals the
harmonics of a band out to the channels. The phases do not change a channel's power spectrum, only
its shape, and so its relative peak factor :func:`rpf`: for a given amplitude limit, a lower peak
factor puts more energy into the same maneuver. :func:`schroeder_phases` gives a good closed-form
start; :func:`optimise_phases` lowers the peak factor further. :func:`design_multisines` puts it
together into :class:`~maneuvers.signals.Multisine` signals.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.fft import next_fast_len
from scipy.optimize import brentq, minimize

from maneuvers import parameters as check
from maneuvers.errors import ManeuverError
from maneuvers.signals import Multisine

# Time samples per period of the highest harmonic in the optimisation. The peak between samples is
# then within about 1 % of the sampled one, which is why the candidates are ranked on a 4 times
# finer grid.
_OVERSAMPLING = 24
# Exponents of the smooth peak measure (powers of two, see _power), raised in turn so each stage
# starts near the next one's optimum.
_EXPONENTS = (8.0, 64.0, 512.0)
_CLIPPING_ITERATIONS = 20
_CLIPPING_LEVEL = 0.9
# Quasi-Newton iterations of the first exponent that rank the starts; enough to tell them apart, a fraction
# of what convergence takes (and the survivors go on from there).
_SCREENING_ITERATIONS = 50
_POLISHING_ITERATIONS = 200


def band_harmonics(period: float, f_min: float, f_max: float) -> NDArray[np.int64]:
    """Indices ``k >= 1`` of the harmonics of ``1/period`` (period in s) with ``f_min <= k/period <= f_max`` (Hz).

    The edges are included to a relative 1e-9, so that a band edge written as a round frequency
    keeps the harmonic that sits on it. Raises :class:`ManeuverError` for an empty band.
    """
    period = check.positive("multisine band", "period", period)
    f_min = check.non_negative("multisine band", "f_min", f_min, "Hz")
    f_max = check.positive("multisine band", "f_max", f_max, "Hz")
    first = max(1, math.ceil(f_min * period * (1 - 1e-9)))
    last = math.floor(f_max * period * (1 + 1e-9))
    if last < first:
        raise ManeuverError(
            f"multisine band: no harmonic of 1/T = {1 / period!r} Hz lies in [{f_min!r}, {f_max!r}] Hz; "
            f"widen the band or lengthen the period T = {period!r} s.")
    return np.arange(first, last + 1)


def interleave(harmonics: ArrayLike, n_channels: int,
               assignment: Sequence[int] | None = None) -> tuple[NDArray[np.int64], ...]:
    """Deal ``harmonics`` out to ``n_channels`` channels that share none, so they are orthogonal over T.

    By default channel ``c`` gets the harmonics ``k`` with ``k % n_channels == c``; ``assignment``
    instead gives the channel index (0-based) of each harmonic. Returns one sorted array of
    harmonic indices per channel; refuses a channel left without harmonics.
    """
    k = np.asarray(check.integers("interleave", "harmonics", np.asarray(harmonics).ravel().tolist()))
    n_channels = check.integer("interleave", "n_channels", n_channels)
    if np.unique(k).size != k.size:
        raise ManeuverError(f"interleave: harmonics must be distinct, got {k.tolist()}.")
    if assignment is None:
        channel = k % n_channels
    else:
        channel = np.asarray(check.integers("interleave", "assignment", assignment, minimum=0, length=k.size))
        if channel.max() >= n_channels:
            raise ManeuverError(f"interleave: assignment names channel {int(channel.max())}, but there are "
                                f"only {n_channels} channels (0 to {n_channels - 1}).")
    sets = tuple(np.sort(k[channel == c]) for c in range(n_channels))
    empty = [c for c, s in enumerate(sets) if s.size == 0]
    if empty:
        raise ManeuverError(f"interleave: channel {empty[0]} gets no harmonic of {k.tolist()}; give more "
                            f"harmonics (at least one per channel) or another assignment.")
    return sets


def dyadic(harmonics: ArrayLike, n_channels: int) -> list[int]:
    """An :func:`interleave` assignment by the power of two in ``k``: channel ``c < n_channels - 1``
    gets the ``k`` that are ``2^c`` times an odd number, the last channel the multiples of
    ``2^(n_channels - 1)``.

    Every channel's harmonics are then ``g`` times the odd numbers or ``g`` times all of them, sets
    whose phases reach a peak factor near 1.0. The residues ``k mod n`` of the default cannot for
    ``n = 3`` (see :func:`optimise_phases`). The price is uneven shares: of ``1..N``, half the
    harmonics go to the first channel, a quarter to the second, and so on, and the later channels
    start higher in frequency. For two channels the two assignments are the same.
    """
    k = np.asarray(check.integers("dyadic", "harmonics", np.asarray(harmonics).ravel().tolist(), minimum=1))
    n_channels = check.integer("dyadic", "n_channels", n_channels)
    lowest_bit = np.bitwise_and(k, -k)  # 2^(power of two in k)
    return np.minimum(np.round(np.log2(lowest_bit)).astype(int), n_channels - 1).tolist()


def schroeder_phases(amplitudes: ArrayLike) -> NDArray[np.float64]:
    """Schroeder's phases (rad) for cosines of ``amplitudes`` (rad), in the order of their harmonics.

    ``phi_k = -2 pi sum_{i<k} (k - i) p_i`` with ``p_i`` the power fraction of component ``i``
    (Schroeder 1970); for equal amplitudes ``phi_k = -pi k (k - 1) / K``. The result is a chirp-like
    signal with a low, though not the lowest, peak factor.
    """
    a = np.asarray(check.reals("schroeder phases", "amplitudes", np.ravel(amplitudes).tolist()))
    power = a**2 / np.sum(a**2)
    index = np.arange(a.size)
    # sum_{i<k} (k - i) p_i = k * P_{k-1} - Q_{k-1}, with P, Q the running sums of p_i and i p_i
    below = np.concatenate([[0.0], np.cumsum(power)[:-1]])
    below_moment = np.concatenate([[0.0], np.cumsum(index * power)[:-1]])
    return -2.0 * np.pi * (index * below - below_moment)


def rpf(x: ArrayLike) -> float:
    """Relative peak factor ``(max - min) / (2 sqrt(2) rms)`` of samples ``x``; a single sine has 1.

    Refuses a signal that is zero everywhere.
    """
    x = np.asarray(x, dtype=float)
    rms = np.sqrt(np.mean(x**2))
    if not rms > 0.0:
        raise ManeuverError("relative peak factor: the signal is zero everywhere.")
    return float((x.max() - x.min()) / (2.0 * np.sqrt(2.0) * rms))


def optimise_phases(harmonics: ArrayLike, amplitudes: ArrayLike, *,
                    seed: int | np.random.Generator = 0, starts: int = 8,
                    polished: int = 2) -> NDArray[np.float64]:
    """Phases (rad) that give the cosines of ``harmonics`` and ``amplitudes`` (rad) a low peak factor.

    From Schroeder's phases and ``starts - 1`` random ones (drawn from ``seed``, so the result is
    deterministic), each start goes through

    1. clipping (van der Ouderaa et al. 1988): clip the signal at 90 % of its peak and keep the
       phases of the clipped signal's harmonics, 20 times;
    2. polishing (after Guillaume et al. 1991) with L-BFGS-B on the smooth peak-to-peak measure
       ``||x+||_p + ||x-||_p`` (the p-norms of the positive and negative parts tend to ``max`` and
       ``-min``), gradient exact by FFT: first 50 iterations with ``p = 8`` for every start, then,
       for the ``polished`` starts of lowest peak factor so far, to convergence with ``p = 8``, 64
       and 512 in turn.

    The candidate with the lowest :func:`rpf` on a fine grid wins. Phases are in ``(-pi, pi]``; the
    result depends only on the harmonic indices and the ratios of the amplitudes, not on their scale
    or on the period. Harmonics with a
    common divisor ``g`` are optimised as ``k/g``: the signal is the same one compressed in time,
    with the same peak factor, on ``g`` times fewer samples.

    A channel whose harmonics are ``k = c + n m`` with ``c`` not a multiple of ``n`` (channels
    1 and 2 of three interleaved ones) does not get as low as a contiguous set: its signal is
    ``Re(exp(2 pi j c t/T) y(n t/T))``, whose copies shifted by ``T/n`` are rotations of one
    another. Expect about 1.09 to 1.15 there (hundreds of random starts and a minimax LP polish find
    no lower optimum) against 0.97 to 1.0 for contiguous or odd harmonics, which the
    :func:`dyadic` assignment gives every channel. Equal shares, one harmonic of each block of
    ``n`` per channel, dealt in another order do not get there either: in an order rotated from
    block to block or drawn at random they measured 1.10 to 1.14 on two channels and 1.15 to 1.22
    on three (10 to 40 harmonics each), and the best such dealing found for three, the multiples
    of 3 and the odd and the even others, 1.07 to 1.11.
    """
    k, a = _harmonic_set("optimise phases", harmonics, amplitudes)
    starts = check.integer("optimise phases", "starts", starts)
    polished = check.integer("optimise phases", "polished", polished)
    rng = np.random.default_rng(seed)
    k = k // np.gcd.reduce(k)
    # The peak factor does not see the scale, but the optimiser does: its gradient tolerance is
    # absolute and its first step as long as the gradient, so amplitudes of 0.01 rad stopped
    # elsewhere, later, than the same design in units of 1.
    a = a / np.max(np.abs(a))
    n = _grid_size(k, _OVERSAMPLING)
    fine = 4 * n
    initial = [schroeder_phases(a)] + [rng.uniform(-np.pi, np.pi, k.size) for _ in range(starts - 1)]
    rough = [_polish(k, a, _clip(k, a, phases, n), n, _EXPONENTS[:1], _SCREENING_ITERATIONS)
             for phases in initial]
    order = np.argsort([rpf(_synthesise(k, a, phases, fine)) for phases in rough])
    candidates = [_polish(k, a, rough[i], n, _EXPONENTS, _POLISHING_ITERATIONS) for i in order[:polished]]
    scores = [rpf(_synthesise(k, a, phases, fine)) for phases in candidates]
    return _wrap(candidates[int(np.argmin(scores))])


def start_at_zero(harmonics: ArrayLike, amplitudes: ArrayLike, phases: ArrayLike) -> NDArray[np.float64]:
    """Phases (rad) of the same multisine with its time origin moved to a zero crossing.

    A shift of the origin by ``tau`` (s) adds ``2 pi k tau / T`` to the phase of harmonic ``k``; over
    a whole period this changes neither the spectrum nor the peak factor, and the signal then starts
    and ends at zero (so it leaves trim without a jump). Of all the zero crossings, the one with the
    gentlest slope is taken, to leave trim with the lowest rate; it is located to round-off by Brent's
    method on the exact sum of cosines.
    """
    k, a = _harmonic_set("start at zero", harmonics, amplitudes)
    phi = np.asarray(check.reals("start at zero", "phases", np.ravel(phases).tolist(), length=k.size))
    n = _grid_size(k, 2 * _OVERSAMPLING)
    x = _synthesise(k, a, phi, n)
    slope = _synthesise(k, 2 * np.pi * k * a, phi + np.pi / 2, n)
    following = np.roll(x, -1)
    crossing = np.flatnonzero((x == 0.0) | (np.sign(x) != np.sign(following)))
    if crossing.size == 0:
        raise ManeuverError("start at zero: the multisine has no zero crossing (it has a mean?).")
    best = crossing[np.argmin(np.abs(slope[crossing] + slope[(crossing + 1) % n]))]
    if x[best] == 0.0:
        shift = best / n
    else:
        shift = brentq(lambda s: float(np.sum(a * np.cos(2 * np.pi * k * s + phi))),
                       best / n, (best + 1) / n, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return _wrap(phi + 2 * np.pi * k * shift)


def design_multisines(period: float, harmonics: ArrayLike, amplitudes: ArrayLike, *,
                      n_channels: int = 1, assignment: Sequence[int] | None = None,
                      optimise: bool = True, zero_start: bool = True, periods: int = 1,
                      seed: int | np.random.Generator = 0) -> tuple[Multisine, ...]:
    """Orthogonal multisines, one per channel, over ``harmonics`` of ``1/period`` (period in s).

    ``amplitudes`` (rad) is one value per harmonic, in the order of ``harmonics`` (or one value for
    all); the harmonics are dealt out by :func:`interleave` (``n_channels``, ``assignment``). Phases
    are :func:`optimise_phases` (``optimise=True``, deterministic for ``seed``) or
    :func:`schroeder_phases`, then moved by :func:`start_at_zero` when ``zero_start``. Each signal
    plays ``periods`` whole periods. Returns the channels' :class:`Multisine` in channel order.
    """
    k = np.asarray(check.integers("design multisines", "harmonics", np.ravel(harmonics).tolist()))
    if np.ndim(amplitudes) == 0:
        a = np.full(k.shape, check.real("design multisines", "amplitudes", amplitudes))
    else:
        a = np.asarray(check.reals("design multisines", "amplitudes", np.ravel(amplitudes).tolist(), k.size))
    rng = np.random.default_rng(seed)
    amplitude_of = dict(zip(k.tolist(), a.tolist()))
    signals = []
    for channel in interleave(k, n_channels, assignment):
        ch_a = np.array([amplitude_of[i] for i in channel.tolist()])
        phases = optimise_phases(channel, ch_a, seed=rng) if optimise else schroeder_phases(ch_a)
        if zero_start:
            phases = start_at_zero(channel, ch_a, phases)
        signals.append(Multisine(period=period, harmonics=tuple(channel.tolist()),
                                 amplitudes=tuple(ch_a.tolist()), phases=tuple(phases.tolist()),
                                 periods=periods))
    return tuple(signals)


# --- internals ---------------------------------------------------------------------------------


def _harmonic_set(owner: str, harmonics: ArrayLike, amplitudes: ArrayLike
                  ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    k = np.asarray(check.integers(owner, "harmonics", np.ravel(harmonics).tolist()))
    a = np.asarray(check.reals(owner, "amplitudes", np.ravel(amplitudes).tolist(), length=k.size))
    if np.unique(k).size != k.size:
        raise ManeuverError(f"{owner}: harmonics must be distinct, got {k.tolist()}.")
    if not np.any(a != 0.0):
        raise ManeuverError(f"{owner}: every amplitude is zero, so there is no signal to shape.")
    return k, a


def _grid_size(k: NDArray[np.int64], per_period: int) -> int:
    """A size the FFT handles fast, of at least ``per_period`` samples per period of the highest harmonic."""
    return next_fast_len(max(64, per_period * int(k.max())), real=True)


def _synthesise(k: NDArray[np.int64], a: NDArray[np.float64], phases: NDArray[np.float64],
                n: int) -> NDArray[np.float64]:
    """``sum a cos(2 pi k s + phi)`` at ``s = i/n``, ``i < n``, by one inverse real FFT."""
    spectrum = np.zeros(n // 2 + 1, dtype=complex)
    spectrum[k] = 0.5 * n * a * np.exp(1j * phases)
    return np.fft.irfft(spectrum, n)


def _clip(k: NDArray[np.int64], a: NDArray[np.float64], phases: NDArray[np.float64],
          n: int) -> NDArray[np.float64]:
    for _ in range(_CLIPPING_ITERATIONS):
        x = _synthesise(k, a, phases, n)
        level = _CLIPPING_LEVEL * np.max(np.abs(x))
        # the clipped signal's harmonics keep the wanted amplitudes and take its phases
        phases = np.angle(np.fft.rfft(np.clip(x, -level, level))[k])
    return phases


def _peak_to_peak(phases: NDArray[np.float64], k: NDArray[np.int64], a: NDArray[np.float64],
                  n: int, p: float) -> tuple[float, NDArray[np.float64]]:
    """``||x+||_p + ||x-||_p`` over the grid, and its gradient in the phases."""
    x = _synthesise(k, a, phases, n)
    magnitude = np.abs(x)
    scale = np.max(magnitude)
    z = magnitude / scale
    z_p = _power(z, p)
    # x+ and x- are each zero where the other is not, so one pass over |x| serves both norms
    positive = x > 0.0
    total_positive, total_negative = np.sum(z_p, where=positive), np.sum(z_p, where=~positive)
    value = scale * (total_positive ** (1.0 / p) + total_negative ** (1.0 / p))
    # d||x+||_p/dx_i = (x_i/||x+||_p)^(p-1) = z_i^(p-1) / total^((p-1)/p), and minus that for x-
    weight = np.where(positive, total_positive ** ((1.0 - p) / p), -total_negative ** ((1.0 - p) / p))
    gradient_x = weight * np.divide(z_p, z, out=np.zeros(n), where=z > 0.0)
    # d x_i / d phi_k = Re(j c_k exp(2 pi j k i/n)), so the chain rule is one forward FFT
    gradient = np.real(1j * a * np.exp(1j * phases) * np.conj(np.fft.rfft(gradient_x)[k]))
    return value, gradient


def _power(z: NDArray[np.float64], p: float) -> NDArray[np.float64]:
    """``z**p`` for ``p`` a power of two, by repeated squaring (several times faster than ``**``)."""
    for _ in range(int(round(math.log2(p)))):
        z = z * z
    return z


def _polish(k: NDArray[np.int64], a: NDArray[np.float64], phases: NDArray[np.float64],
            n: int, exponents: tuple[float, ...], iterations: int) -> NDArray[np.float64]:
    # L-BFGS-B rather than BFGS: scipy's BFGS runs its line search in Python, which cost as much
    # as the FFTs of the measure; L-BFGS-B's is compiled. Over 75 designs (1 to 3 channels, 10 to
    # 40 harmonics each, 3 seeds) the peak factors it reaches average the same to 0.001.
    for p in exponents:
        phases = minimize(_peak_to_peak, phases, args=(k, a, n, p), jac=True, method="L-BFGS-B",
                          options={"maxiter": iterations, "gtol": 1e-8}).x
    return phases


def _wrap(phases: NDArray[np.float64]) -> NDArray[np.float64]:
    """Phases (rad) folded into ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - phases, 2 * np.pi)
