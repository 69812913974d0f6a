"""Smoothing and differentiation of known signals."""
import numpy as np
import pytest

from sid.data.differentiate import fourier_smooth, savgol
from sid.errors import ModelError

DT = 0.02  # 50 Hz
T = np.arange(0.0, 20.0, DT)
AMPLITUDES = (1.0, 0.6, 0.3)
FREQUENCIES_HZ = (0.3, 0.8, 1.7)
PHASES = (0.3, 1.1, 2.0)


def _sum_of_sines():
    x = sum(a * np.sin(2 * np.pi * f * T + p) for a, f, p in zip(AMPLITUDES, FREQUENCIES_HZ, PHASES))
    dx = sum(a * 2 * np.pi * f * np.cos(2 * np.pi * f * T + p)
             for a, f, p in zip(AMPLITUDES, FREQUENCIES_HZ, PHASES))
    return x, dx


def _rms(e):
    return float(np.sqrt(np.mean(np.square(e))))


@pytest.mark.parametrize("smoother", [savgol, fourier_smooth])
@pytest.mark.parametrize("seed", range(3))
def test_derivative_of_noisy_sines_within_bound(smoother, seed):
    # 1 % noise (of the signal's RMS) at 50 Hz: RMS derivative error under 5 % of the derivative's
    # RMS over the whole record, ends included (measured: about 2 % savgol, 1.2 % Fourier).
    x, dx = _sum_of_sines()
    rng = np.random.default_rng(seed)
    noisy = x + 0.01 * _rms(x) * rng.standard_normal(x.size)
    smoothed = smoother(noisy, DT)
    assert _rms(smoothed.derivative - dx) < 0.05 * _rms(dx)
    assert _rms(smoothed.value - x) < 0.01 * _rms(x)  # smoothing removes noise


def test_fourier_derivative_at_the_record_ends():
    # The ends are one-sided estimates and the worst part of the record; the end-matched cubic keeps
    # them within 5 % (a straight-line detrend leaves about 8 % there, and twice the interior error).
    x, dx = _sum_of_sines()
    rng = np.random.default_rng(11)
    noisy = x + 0.01 * _rms(x) * rng.standard_normal(x.size)
    error = fourier_smooth(noisy, DT).derivative - dx
    ends = np.r_[error[:50], error[-50:]]
    assert _rms(ends) < 0.05 * _rms(dx)
    assert _rms(error[50:-50]) < 0.015 * _rms(dx)


def test_fourier_cutoff_lies_between_the_signal_band_and_nyquist():
    x, _ = _sum_of_sines()
    rng = np.random.default_rng(2)
    smoothed = fourier_smooth(x + 0.01 * _rms(x) * rng.standard_normal(x.size), DT)
    assert max(FREQUENCIES_HZ) < smoothed.cutoff_hz < 0.25 / DT
    assert smoothed.method == "fourier" and smoothed.window_s is None


def test_pure_noise_is_smoothed_away():
    rng = np.random.default_rng(3)
    noise = rng.standard_normal(1000)
    smoothed = fourier_smooth(noise, DT)
    assert smoothed.cutoff_hz < 1.0
    assert _rms(smoothed.value) < 0.2


@pytest.mark.parametrize("smoother", [savgol, fourier_smooth])
def test_cubic_polynomial_is_differentiated_exactly(smoother):
    x = 1.0 - 0.5 * T + 0.2 * T**2 - 0.01 * T**3
    dx = -0.5 + 0.4 * T - 0.03 * T**2
    smoothed = smoother(x, DT)
    np.testing.assert_allclose(smoothed.derivative, dx, atol=1e-9 * _rms(dx))
    np.testing.assert_allclose(smoothed.value, x, atol=1e-9 * _rms(x))


@pytest.mark.parametrize("smoother", [savgol, fourier_smooth])
def test_channels_are_independent(smoother):
    x, _ = _sum_of_sines()
    rng = np.random.default_rng(4)
    channels = np.column_stack([x, 3.0 * np.cos(2 * np.pi * 0.5 * T) + 0.5 * T, x[::-1]])
    channels += 0.01 * rng.standard_normal(channels.shape)
    together = smoother(channels, DT)
    for c in range(channels.shape[1]):
        alone = smoother(channels[:, c], DT)
        np.testing.assert_allclose(together.value[:, c], alone.value, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(together.derivative[:, c], alone.derivative, rtol=1e-12,
                                   atol=1e-12)
    setting = together.cutoff_hz if smoother is fourier_smooth else together.window_s
    assert setting.shape == (3,)


def test_given_settings_are_used():
    x, dx = _sum_of_sines()
    assert savgol(x, DT, window_s=0.36).window_s == pytest.approx(0.36)
    assert fourier_smooth(x, DT, cutoff_hz=4.0).cutoff_hz == 4.0
    # Noise-free, a generous cut-off differentiates the sines to a fraction of a percent.
    assert _rms(fourier_smooth(x, DT, cutoff_hz=10.0).derivative - dx) < 2e-3 * _rms(dx)


@pytest.mark.parametrize(
    "call, fragment",
    [
        (lambda x: savgol(x, DT, window_s=0.01), "window_s"),
        (lambda x: savgol(x, DT, order=0), "order"),
        (lambda x: fourier_smooth(x, DT, cutoff_hz=40.0), "cutoff_hz"),
        (lambda x: fourier_smooth(x, -1.0), "dt"),
        (lambda x: fourier_smooth(np.r_[x[:-1], np.nan], DT), "non-finite"),
        (lambda x: savgol(x[:3], DT), "samples"),
    ],
)
def test_bad_input_is_refused(call, fragment):
    x, _ = _sum_of_sines()
    with pytest.raises(ModelError, match=fragment):
        call(x)


@pytest.mark.parametrize("window_s, order", [(0.2, 3), (0.5, 2), (0.9, 5), (0.06, 1)])
def test_savgol_is_scipys_filter_with_its_ends_interpolated(window_s, order):
    # scipy's savgol_filter is the reference; ours avoids importing scipy.signal on every command
    import scipy.signal

    rng = np.random.default_rng(3)
    x = np.column_stack([_sum_of_sines()[0], rng.normal(size=T.size).cumsum()])
    got = savgol(x, DT, window_s=window_s, order=order)
    kw = dict(window_length=2 * round(window_s / (2 * DT)) + 1, polyorder=order, axis=0, mode="interp")
    np.testing.assert_allclose(got.value, scipy.signal.savgol_filter(x, **kw), rtol=0, atol=1e-10 * np.abs(x).max())
    slope = scipy.signal.savgol_filter(x, deriv=1, delta=DT, **kw)
    np.testing.assert_allclose(got.derivative, slope, rtol=0, atol=1e-10 * np.abs(slope).max())


def test_structure_determination_and_estimation_load_no_slow_scipy_module():
    # scipy.signal and scipy.stats take longer to import than a 600-sample identify takes to run
    import subprocess
    import sys

    code = ("import sys, sid.structure.determine, sid.estimation.output_error; "
            "print(sorted(m for m in ('scipy.signal', 'scipy.stats', 'scipy.ndimage', 'scipy.optimize', 'control') "
            "if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert loaded == "[]"
