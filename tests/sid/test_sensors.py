"""Sensor errors, Dryden turbulence and the truth interface's record packing."""
import numpy as np
import pytest

from sid.flight.condition import Condition
from sid.errors import ConfigError
from sid.flight.sensors import SensorModel
from sid.truth.tables import TableTruth
from sid.flight.turbulence import Dryden


def test_sensor_errors_are_applied_as_documented():
    t = np.arange(0.0, 10.0, 0.01)
    clean = {"t": t, "q": np.sin(t), "alpha": np.full_like(t, 0.1)}
    model = SensorModel(noise={"q": 0.01}, bias={"alpha": 0.02}, scale={"q": 0.05}, delay={"q": 0.1})
    out = model.apply(clean, 1)
    np.testing.assert_allclose(out["alpha"], 0.12)
    expected_q = 1.05 * np.sin(t - 0.1)
    residual = (out["q"] - expected_q)[20:]
    assert residual.std() == pytest.approx(0.01, rel=0.1)
    assert abs(residual.mean()) < 0.002
    np.testing.assert_array_equal(out["t"], t)


def test_sensor_noise_is_deterministic_for_a_seed():
    clean = {"t": np.arange(5.0), "p": np.zeros(5)}
    a, b, c = SensorModel().apply(clean, 7), SensorModel().apply(clean, 7), SensorModel().apply(clean, 8)
    np.testing.assert_array_equal(a["p"], b["p"])
    assert not np.array_equal(a["p"], c["p"])


def test_bad_sensor_settings_name_the_channel():
    with pytest.raises(ConfigError, match="noise of 'p'"):
        SensorModel(noise={"p": -1.0})


def test_dryden_gusts_have_the_asked_intensity_and_spectrum():
    model = Dryden.from_intensity("moderate")
    t = np.arange(0.0, 2000.0, 0.05)
    g = model.body_gusts(t, 150.0, np.random.default_rng(3))
    np.testing.assert_allclose(g.std(axis=0), 2.0, rtol=0.1)
    # Dryden u-spectrum: correlation time L/V, so gusts 10 s apart are nearly independent
    # while gusts 0.1 s apart are almost the same.
    lag = lambda k: np.corrcoef(g[:-k, 0], g[k:, 0])[0, 1]
    assert lag(2) > 0.95 and abs(lag(400)) < 0.2
    with pytest.raises(ConfigError, match="unknown"):
        Dryden.from_intensity("extreme")


def test_turbulence_is_process_noise_in_the_record():
    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(6.0)))
    t = np.arange(0.0, 10.0, 0.05)
    calm = truth.fly({"t": t}, trim, sensors=SensorModel.noiseless(), seed=1)
    rough = truth.fly({"t": t}, trim, sensors=SensorModel.noiseless(), turbulence=Dryden.from_intensity("light"), seed=1)
    again = truth.fly({"t": t}, trim, sensors=SensorModel.noiseless(), turbulence=Dryden.from_intensity("light"), seed=1)
    assert np.ptp(calm["q"]) < 1e-9
    assert np.ptp(rough["q"]) > 1e-3 and np.ptp(rough["p"]) > 1e-3
    np.testing.assert_array_equal(rough["q"], again["q"])
    assert rough.meta["truth"] == "table" and rough.aircraft.name == "table-fighter"
