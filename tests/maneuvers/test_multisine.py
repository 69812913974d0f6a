"""Multisine design: band, interleaving, orthogonality, peak factor, phase optimisation, zero start."""
from __future__ import annotations

import numpy as np
import pytest

from maneuvers.errors import ManeuverError
from maneuvers.multisine import (
    band_harmonics,
    design_multisines,
    dyadic,
    interleave,
    optimise_phases,
    rpf,
    schroeder_phases,
    start_at_zero,
)
from maneuvers.signals import Multisine


def _one_period(harmonics, amplitudes, phases, n=1 << 15):
    """``sum a cos(2 pi k s + phi)`` on a fine grid over one period (s = t/T)."""
    s = np.arange(n) / n
    return np.cos(2 * np.pi * np.outer(s, harmonics) + phases) @ np.asarray(amplitudes, dtype=float)


def test_band_harmonics_include_the_edges():
    assert band_harmonics(10.0, 0.1, 1.5).tolist() == list(range(1, 16))
    assert band_harmonics(12.0, 0.25, 1.0).tolist() == list(range(3, 13))
    assert band_harmonics(10.0, 0.0, 0.35).tolist() == [1, 2, 3]
    with pytest.raises(ManeuverError, match="no harmonic of 1/T = 0.1 Hz lies in"):
        band_harmonics(10.0, 0.12, 0.18)


def test_interleave_deals_harmonics_by_residue_or_assignment():
    channels = interleave(np.arange(2, 12), 3)
    assert [c.tolist() for c in channels] == [[3, 6, 9], [4, 7, 10], [2, 5, 8, 11]]
    given = interleave([1, 2, 3, 4], 2, assignment=[0, 0, 1, 1])
    assert [c.tolist() for c in given] == [[1, 2], [3, 4]]
    with pytest.raises(ManeuverError, match="channel 2 gets no harmonic"):
        interleave([1, 3, 4], 3)
    with pytest.raises(ManeuverError, match="names channel 2, but there are only 2 channels"):
        interleave([1, 2], 2, assignment=[0, 2])


def test_dyadic_assignment_reaches_a_low_peak_factor_on_three_channels():
    assert dyadic(range(1, 13), 3) == [0, 1, 0, 2, 0, 1, 0, 2, 0, 1, 0, 2]
    assert dyadic(range(1, 9), 2) == [k % 2 == 0 for k in range(1, 9)]  # the same as k mod 2
    k = np.arange(1, 31)
    by_residue = design_multisines(10.0, k, 0.01, n_channels=3)
    by_twos = design_multisines(10.0, k, 0.01, n_channels=3, assignment=dyadic(k, 3))
    peaks = lambda signals: [rpf(s.sample(np.arange(8192) * 10.0 / 8192)) for s in signals]  # noqa: E731
    assert max(peaks(by_twos)) <= 1.05 < max(peaks(by_residue))
    assert sorted(h for s in by_twos for h in s.harmonics) == k.tolist()


def test_interleaved_channels_are_orthogonal_over_the_period():
    period = 12.0
    signals = design_multisines(period, band_harmonics(period, 0.1, 1.5), 0.02, n_channels=3, seed=1)
    t = np.arange(4096) * period / 4096  # far above twice the highest harmonic
    x = np.array([s.sample(t) for s in signals])
    gram = x @ x.T / t.size
    correlation = gram / np.sqrt(np.outer(np.diag(gram), np.diag(gram)))
    assert np.max(np.abs(correlation - np.eye(3))) < 1e-13
    assert sorted(k for s in signals for k in s.harmonics) == list(range(2, 19))


def test_relative_peak_factor_of_known_shapes():
    s = np.arange(12000) / 12000  # the sine's peaks and troughs fall on samples
    assert rpf(0.3 * np.sin(2 * np.pi * 3 * s)) == pytest.approx(1.0, abs=1e-12)
    assert rpf(np.sign(np.sin(2 * np.pi * s + 1e-3))) == pytest.approx(1 / np.sqrt(2), rel=1e-12)
    with pytest.raises(ManeuverError, match="zero everywhere"):
        rpf(np.zeros(5))


def test_schroeder_phases_closed_form_for_a_flat_spectrum():
    k = np.arange(1, 12)
    assert np.allclose(schroeder_phases(np.ones(11)), -np.pi * k * (k - 1) / 11, atol=1e-12)
    # unequal amplitudes: the running sums of the power fractions, written out
    a = np.array([1.0, 2.0, 0.5, 1.5])
    p = a**2 / np.sum(a**2)
    expected = [-2 * np.pi * sum((j - i) * p[i] for i in range(j)) for j in range(4)]
    assert np.allclose(schroeder_phases(a), expected, atol=1e-12)


@pytest.mark.parametrize("harmonics", [np.arange(1, 11), np.arange(3, 15), np.arange(1, 25, 2)],
                         ids=["1-10", "3-14", "odd 1-23"])
def test_optimised_phases_reach_a_low_peak_factor_and_beat_schroeder(harmonics):
    a = np.ones(harmonics.size)
    optimised = rpf(_one_period(harmonics, a, optimise_phases(harmonics, a, seed=0)))
    schroeder = rpf(_one_period(harmonics, a, schroeder_phases(a)))
    assert optimised <= 1.10
    assert optimised < schroeder - 0.05


def test_optimisation_handles_unequal_amplitudes():
    k = np.arange(2, 12)
    a = np.linspace(1.0, 0.3, k.size)
    optimised = rpf(_one_period(k, a, optimise_phases(k, a, seed=0)))
    assert optimised <= 1.10
    assert optimised < rpf(_one_period(k, a, schroeder_phases(a)))


def test_optimised_phases_do_not_depend_on_the_amplitude_scale():
    k = np.arange(2, 14)
    a = np.linspace(1.0, 0.4, k.size)
    # a power of two, so the scaled amplitudes are exact and any difference is the optimiser's
    assert np.array_equal(optimise_phases(k, a / 128, seed=0), optimise_phases(k, a, seed=0))


def test_optimisation_is_deterministic_for_a_seed():
    k, a = np.arange(1, 9), np.ones(8)
    first = optimise_phases(k, a, seed=7)
    assert np.array_equal(first, optimise_phases(k, a, seed=7))
    assert np.array_equal(first, optimise_phases(k, a, seed=np.random.default_rng(7)))
    assert np.all((first > -np.pi) & (first <= np.pi))


def test_start_at_zero_shifts_the_origin_without_changing_spectrum_or_peak_factor():
    k = np.arange(1, 11)
    a = np.linspace(1.0, 0.5, 10)
    phases = optimise_phases(k, a, seed=0)
    shifted = start_at_zero(k, a, phases)
    assert abs(np.sum(a * np.cos(shifted))) < 1e-14 * np.sum(a)
    before, after = _one_period(k, a, phases), _one_period(k, a, shifted)
    assert rpf(after) == pytest.approx(rpf(before), abs=2e-4)
    # a pure time shift: phase differences grow linearly with k
    step = np.angle(np.exp(1j * (shifted - phases)))
    tau = step[0] / (2 * np.pi)
    assert np.allclose(np.angle(np.exp(1j * (shifted - phases - 2 * np.pi * k * tau))), 0.0, atol=1e-9)
    # of all zero crossings it takes the gentlest, so no sample of |slope| at a crossing is lower
    slope = lambda ph: np.sum(-2 * np.pi * k * a * np.sin(ph))  # noqa: E731
    s = np.arange(1 << 14) / (1 << 14)
    x = _one_period(k, a, phases, 1 << 14)
    crossings = np.flatnonzero(np.sign(x) != np.sign(np.roll(x, -1)))
    slopes = [abs(slope(phases + 2 * np.pi * k * s[i])) for i in crossings]
    assert abs(slope(shifted)) <= min(slopes) * 1.01


def test_design_multisines_keeps_the_amplitude_of_each_harmonic():
    period = 10.0
    harmonics = band_harmonics(period, 0.1, 1.2)
    amplitudes = 0.01 * (1 + np.arange(harmonics.size))
    signals = design_multisines(period, harmonics, amplitudes, n_channels=2, periods=2, seed=3)
    assert all(isinstance(s, Multisine) and s.duration == 20.0 for s in signals)
    by_harmonic = {k: a for s in signals for k, a in zip(s.harmonics, s.amplitudes)}
    assert by_harmonic == dict(zip(harmonics.tolist(), amplitudes.tolist()))
    for s in signals:
        assert abs(s.sample(0.0)) < 1e-14 and abs(s.sample(np.nextafter(20.0, 0.0))) < 1e-12
    again = design_multisines(period, harmonics, amplitudes, n_channels=2, periods=2, seed=3)
    assert again == signals
    with pytest.raises(ManeuverError, match="amplitudes must have 12 items"):
        design_multisines(period, harmonics, [0.1, 0.2])


def test_schroeder_only_design_and_energy_at_the_harmonics():
    period = 10.0
    (signal,) = design_multisines(period, [2, 3, 4, 5], 0.05, optimise=False, zero_start=False)
    assert np.allclose(signal.phases, schroeder_phases(np.ones(4)))
    omega = 2 * np.pi * np.arange(0, 8) / period
    energy = signal.energy_spectrum(omega)
    # over whole periods each harmonic's transform is a*T/2 exactly and the others vanish there
    assert np.allclose(energy[2:6], (0.05 * period / 2) ** 2, rtol=1e-12)
    assert np.all(energy[[0, 1, 6, 7]] < 1e-28)
