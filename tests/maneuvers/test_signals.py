"""Each signal's defining properties: shape, widths, mean, spectra, validation, dict round trip."""
from __future__ import annotations

import numpy as np
import pytest

from maneuvers.errors import ManeuverError
from maneuvers.signals import (
    SIGNAL_KINDS,
    Doublet,
    HalfSinePulse,
    Multisine,
    Multistep,
    Pulse,
    Sine,
    SineDoublet,
    Step,
    Sweep,
    Tabulated,
    signal_from_dict,
)

EXAMPLES = [
    Step(0.1, 2.0, rise_time=0.1),
    Pulse(0.2, 1.0),
    Doublet(0.1, 0.5, rise_time=0.05),
    Multistep(0.05, 0.3),
    Multistep(-0.05, 0.4, pattern=(2, 1, 1)),
    HalfSinePulse(0.17, 2.5),
    SineDoublet(0.12, 2.5),
    Sine(0.1, 0.5, 4.0, phase=0.3),
    Sweep(0.1, 0.2, 2.0, 10.0, law="linear", fade=1.0),
    Sweep(0.1, 0.2, 2.0, 10.0, law="log"),
    Multisine(10.0, (1, 3, 7), (0.1, 0.05, 0.02), (0.1, 1.0, 2.0)),
    Tabulated((0.0, 0.3, 1.0, 2.0), (0.1, -0.1, 0.05, 0.2)),
]


def _edges(signal, step=1e-4):
    """Times (s) where the sampled signal jumps."""
    t = np.arange(0.0, signal.duration + 2 * step, step)
    jumps = np.flatnonzero(np.abs(np.diff(signal.sample(t))) > 1e-9)
    return t[jumps + 1]


def _peak_frequency(signal, omega):
    return omega[np.argmax(signal.energy_spectrum(omega))]


@pytest.mark.parametrize("signal", EXAMPLES, ids=lambda s: f"{s.kind}")
def test_fourier_transform_matches_quadrature_of_samples(signal):
    """The analytic (or fine-sampling) transform equals a direct trapezoid integral of the samples."""
    # edges at multiples of 1e-5 s fall on this grid, so the quadrature sees them exactly
    t = np.linspace(0.0, signal.duration, int(round(signal.duration * 1e5)) + 1)
    u = signal.sample(t)
    if not isinstance(signal, Tabulated):
        u[-1] = u[-2]  # the left limit at the end, not the value after the release
    omega = np.array([0.0, 1e-6, 0.4, 1.3, 2.9, 7.0, 15.0])
    direct = np.trapezoid(u * np.exp(-1j * omega[:, None] * t), t, axis=1)
    assert np.allclose(signal.fourier_transform(omega), direct, rtol=0, atol=2e-4 * np.abs(direct).max())


SMOOTH = [
    Doublet(0.1, 0.5, rise_time=0.05),
    HalfSinePulse(0.17, 2.5),
    SineDoublet(0.12, 2.5),
    Sine(0.1, 0.5, 4.0),
    Sweep(0.1, 0.2, 1.0, 8.0, fade=1.0),
]


@pytest.mark.parametrize("signal", SMOOTH, ids=lambda s: f"{s.kind}")
def test_parseval(signal):
    """Energy in time equals (1/pi) times the energy spectrum integrated over w >= 0."""
    t = np.linspace(0.0, signal.duration, 200001)
    in_time = np.trapezoid(signal.sample(t) ** 2, t)
    # without ideal edges the spectrum decays at least as 1/w^4, so 300 rad/s holds nearly all of it
    omega = np.linspace(0.0, 300.0, 15001)
    in_frequency = np.trapezoid(signal.energy_spectrum(omega), omega) / np.pi
    assert in_frequency == pytest.approx(in_time, rel=1e-4)


def test_doublet_has_zero_mean_two_equal_halves_and_energy_at_2_3_over_dt():
    dt = 0.4
    doublet = Doublet(0.1, dt)
    assert doublet.duration == pytest.approx(2 * dt)
    assert np.allclose(_edges(doublet), [dt, 2 * dt], atol=2e-4)
    assert doublet.sample([0.1, 0.5]) == pytest.approx([0.1, -0.1])
    assert abs(doublet.fourier_transform(0.0)) < 1e-15  # U(0) is the integral: zero mean
    omega = np.linspace(0.01, 30.0, 30000)
    peak = _peak_frequency(doublet, omega)
    assert peak * dt == pytest.approx(2.3, rel=0.05)
    assert peak * dt == pytest.approx(2.331, abs=2e-3)  # the root of tan(x/2) = x


def test_3211_widths_mean_and_energy_near_1_6_over_dt():
    dt, a = 0.5, 0.05
    signal = Multistep(a, dt)
    assert np.allclose(_edges(signal), dt * np.cumsum([3, 2, 1, 1]), atol=2e-4)
    assert signal.sample(dt * np.array([1.5, 4.0, 5.5, 6.5])) == pytest.approx([a, -a, a, -a])
    # equal amplitudes and widths 3-2-1-1: the positive steps hold 4 dt, the negative 3 dt
    mean = signal.fourier_transform(0.0).real / signal.duration
    assert mean == pytest.approx(a / 7, rel=1e-12)
    # the 3-2-1-1's lobe over the mode band 1/dt to 3/dt, and the median of its energy, lie near 1.6/dt
    omega = np.linspace(1.0 / dt, 3.0 / dt, 20001)
    assert _peak_frequency(signal, omega) * dt == pytest.approx(1.6, rel=0.1)
    wide = np.linspace(0.0, 400.0 / dt, 400001)
    cumulative = np.cumsum(signal.energy_spectrum(wide))
    median = wide[np.searchsorted(cumulative, 0.5 * cumulative[-1])]
    assert median * dt == pytest.approx(1.6, rel=0.1)


def test_multistep_patterns_and_sign():
    signal = Multistep(-0.1, 0.2, pattern=(2, 1, 1))
    assert signal.duration == pytest.approx(0.8)
    assert signal.sample([0.1, 0.5, 0.7]) == pytest.approx([-0.1, 0.1, -0.1])
    one_one = Multistep(0.1, 0.3, pattern=(1, 1))
    omega = np.linspace(0.0, 40.0, 401)
    assert np.allclose(one_one.energy_spectrum(omega), Doublet(0.1, 0.3).energy_spectrum(omega), rtol=1e-12)


def test_ramped_edges_rise_linearly_and_release_to_zero():
    step = Step(0.1, 2.0, rise_time=0.2)
    assert step.sample([0.0, 0.1, 0.2, 1.9]) == pytest.approx([0.0, 0.05, 0.1, 0.1])
    assert step.sample(2.0) == 0.0  # its support ends at its duration
    pulse = Pulse(0.1, 1.0, rise_time=0.1)
    assert pulse.duration == pytest.approx(1.1)
    assert pulse.sample([0.05, 0.5, 1.05, 1.2]) == pytest.approx([0.05, 0.1, 0.05, 0.0])
    with pytest.raises(ManeuverError, match="rise_time"):
        Doublet(0.1, 0.2, rise_time=0.2)


def test_pulse_spectrum_is_a_sinc():
    pulse = Pulse(0.2, 0.5)
    assert pulse.energy_spectrum(0.0) == pytest.approx((0.2 * 0.5) ** 2)
    assert pulse.energy_spectrum(2 * np.pi / 0.5) == pytest.approx(0.0, abs=1e-30)


def test_half_sine_pulse_and_sine_doublet_shapes():
    pulse = HalfSinePulse(0.17, 2.5)
    assert pulse.sample([0.0, 1.25, 2.5]) == pytest.approx([0.0, 0.17, 0.0], abs=1e-16)
    assert pulse.energy_spectrum(0.0) == pytest.approx((2 * 0.17 * 2.5 / np.pi) ** 2, rel=1e-12)
    doublet = SineDoublet(0.12, 2.5)
    assert doublet.sample([0.625, 1.875]) == pytest.approx([0.12, -0.12])
    assert abs(doublet.fourier_transform(0.0)) < 1e-15


def test_sine_takes_whole_periods_only():
    sine = Sine(0.1, 0.4, 25.0)
    omega = np.linspace(0.1, 6.0, 5901)
    # ten periods: the image at -w pulls the finite sine's peak off 2 pi f by well under 1 %
    assert _peak_frequency(sine, omega) == pytest.approx(2 * np.pi * 0.4, rel=5e-3)
    assert abs(sine.fourier_transform(0.0)) < 1e-15
    with pytest.raises(ManeuverError, match=r"whole number of periods.*nearest whole duration is 5\.0 s"):
        Sine(0.1, 0.4, 5.1)
    assert Sine(0.1, 0.3, 10.0).duration == 10.0  # 3.0000000000000004 periods: whole to round-off


@pytest.mark.parametrize("law", ["linear", "log"])
def test_sweep_instantaneous_frequency_follows_its_law(law):
    f0, f1, duration = 0.2, 3.0, 20.0

    def expected_law(t):
        return f0 + (f1 - f0) * t / duration if law == "linear" else f0 * (f1 / f0) ** (t / duration)

    sweep = Sweep(0.1, f0, f1, duration, law=law)
    t = np.linspace(0.0, duration, 2_000_001)[:-1]
    u = sweep.sample(t)
    crossing = np.flatnonzero(np.sign(u[1:]) != np.sign(u[:-1]))
    times = t[crossing] - u[crossing] * (t[1] - t[0]) / (u[crossing + 1] - u[crossing])
    times = times[times > 0.0]
    # half a cycle between neighbouring zero crossings: 0.5 / gap is the law's mean over the gap
    measured = 0.5 / np.diff(times)
    law_mean = np.array([np.mean(expected_law(np.linspace(a, b, 2001))) for a, b in zip(times[:-1], times[1:])])
    assert np.allclose(measured, law_mean, rtol=2e-4)
    assert measured[0] < 0.5 and measured[-1] > 2.8  # the crossings cover the sweep
    assert np.allclose(sweep.frequency(times), expected_law(times), rtol=1e-12)


def test_sweep_fades_in_and_out():
    sweep = Sweep(0.1, 0.5, 2.0, 10.0, fade=1.0)
    assert sweep.envelope([0.0, 0.5, 1.0, 5.0, 9.5, 10.0]) == pytest.approx([0.0, 0.5, 1.0, 1.0, 0.5, 0.0])
    assert np.max(np.abs(sweep.sample(np.linspace(0.0, 0.1, 101)))) < 0.1 * 0.03
    with pytest.raises(ManeuverError, match="fade"):
        Sweep(0.1, 0.5, 2.0, 10.0, fade=6.0)


def test_multisine_is_its_sum_of_cosines():
    signal = Multisine(8.0, (2, 5), (0.1, 0.05), (0.3, -1.0), periods=2)
    t = np.linspace(0.0, 15.9, 300)
    expected = 0.1 * np.cos(2 * np.pi * 2 * t / 8 + 0.3) + 0.05 * np.cos(2 * np.pi * 5 * t / 8 - 1.0)
    assert np.allclose(signal.sample(t), expected, atol=1e-15)
    assert signal.duration == 16.0
    assert signal.sample(16.0) == 0.0
    assert signal.frequencies == pytest.approx([0.25, 0.625])
    with pytest.raises(ManeuverError, match="harmonics must be distinct"):
        Multisine(8.0, (2, 2), (0.1, 0.1), (0.0, 0.0))
    with pytest.raises(ManeuverError, match="phases must have 2 items"):
        Multisine(8.0, (2, 3), (0.1, 0.1), (0.0,))


def test_tabulated_interpolates_and_keeps_its_last_sample():
    table = Tabulated((0.5, 1.0, 2.0), (0.1, 0.3, -0.1))
    assert table.sample([0.0, 0.5, 0.75, 1.5, 2.0, 2.1]) == pytest.approx([0.0, 0.1, 0.2, 0.1, -0.1, 0.0])
    assert table.duration == 2.0
    with pytest.raises(ManeuverError, match=r"t\[2\] = 1.0 s follows t\[1\] = 1.0 s"):
        Tabulated((0.0, 1.0, 1.0), (0.0, 0.1, 0.2))


@pytest.mark.parametrize("signal", EXAMPLES, ids=lambda s: f"{s.kind}")
def test_dict_round_trip_is_exact(signal):
    data = signal.to_dict()
    assert data["kind"] in SIGNAL_KINDS
    again = signal_from_dict(data)
    assert again == signal and type(again) is type(signal)


def test_invalid_parameters_are_named():
    with pytest.raises(ManeuverError, match="doublet: dt must be a positive number of s, got -0.5"):
        Doublet(0.1, -0.5)
    with pytest.raises(ManeuverError, match="pulse: amplitude must be a number, got True"):
        Pulse(True, 1.0)
    with pytest.raises(ManeuverError, match=r"multistep: pattern\[1\] must be at least 1"):
        Multistep(0.1, 0.2, pattern=(3, 0, 1))
    with pytest.raises(ManeuverError, match="law must be one of linear, log"):
        Sweep(0.1, 0.2, 2.0, 10.0, law="quadratic")
    with pytest.raises(ManeuverError, match="unknown parameter 'width'.*amplitude, dt, rise_time"):
        signal_from_dict({"kind": "doublet", "amplitude": 0.1, "width": 0.2})
    with pytest.raises(ManeuverError, match="missing parameter 'dt'"):
        signal_from_dict({"kind": "doublet", "amplitude": 0.1})
    with pytest.raises(ManeuverError, match="signal kind 'square' is not known"):
        signal_from_dict({"kind": "square"})
