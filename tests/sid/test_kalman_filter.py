"""The filter-error estimator's Kalman filter against the case solved in closed form.

With the body rates zero, the bank angle's equation is ``phi' = 0``: with process noise of spectral
density ``F^2`` and white measurement noise of variance ``R`` it is a random walk observed in
noise, whose steady Kalman filter is known (the Riccati equation's root): predicted variance
``P = (Q + sqrt(Q^2 + 4 Q R)) / 2`` with ``Q = F^2 dt``, and the innovations of the optimal filter
are white with variance ``P + R``. A filter that corrects its state by the wrong amount (half the
gain, say) leaves innovations that are larger and correlated from one sample to the next, which no
test on a fitted aircraft catches quickly (the process noise estimate absorbs much of it).
"""
import numpy as np
import pytest

from sid.estimation.filter_error import _RecordFilter
from sid.estimation.record_model import RecordModel
from sid.data.record import FlightRecord
from sid.truth.tables import FIGHTER
from tests.known_truth import model_spec

BANK_MODEL = """
[model]
name = "bank"
states = ["phi"]
outputs = ["phi"]
[coefficients.Cl]
terms = []
"""


def random_walk_record(n: int, dt: float, Q: float, R: float, seed: int) -> FlightRecord:
    rng = np.random.default_rng(seed)
    phi = np.cumsum(rng.normal(0.0, np.sqrt(Q), n))
    t = np.arange(n) * dt
    zero, one = np.zeros(n), np.ones(n)
    data = {"t": t, "phi": phi + rng.normal(0.0, np.sqrt(R), n), "V": 150.0 * one, "alpha": 0.05 * one, "beta": zero,
            "p": zero, "q": zero, "r": zero, "theta": 0.05 * one, "psi": zero, "h": 4572.0 * one,
            "de": zero, "da": zero, "dr": zero}
    return FlightRecord(data=data, aircraft_data=FIGHTER, rho=0.77, source="<random walk>")


def test_innovations_of_a_random_walk_are_white_with_the_riccati_variance():
    dt, R = 0.02, 1e-4
    Q = R  # the steady gain is then 0.618, the golden ratio's inverse
    n = 1000
    record = random_walk_record(n, dt, Q, R, seed=0)
    model = RecordModel(record, model_spec(BANK_MODEL))
    F = np.sqrt(Q / dt)
    nu, cov, departed = _RecordFilter(model, [0]).run(np.zeros((1, 1)), model.x0[None], np.zeros((1, 1)),
                                                    np.array([[F]]), np.array([[R]]))
    assert not departed.any()
    P = (Q + np.sqrt(Q**2 + 4.0 * Q * R)) / 2.0
    assert cov[0, -1, 0, 0] == pytest.approx(P + R, rel=1e-6)  # the covariance recursion reaches steady state
    steady = nu[0, 100:, 0]
    # 900 innovations: their variance is known within 4.7 % and a lag-one correlation within 0.033 (one
    # sigma); half the gain gives 1.18 times the variance and a correlation of 0.37.
    assert np.mean(steady**2) / (P + R) == pytest.approx(1.0, abs=0.14)
    lag_one = np.mean(steady[1:] * steady[:-1]) / np.mean(steady**2)
    assert abs(lag_one) < 0.1, lag_one
