"""Fisher information, Cramér-Rao bounds, coloured-residual correction, weak directions."""
import numpy as np

from sid.estimation.information import Information, coloured_covariance, fisher_information


def test_information_is_the_sum_over_samples():
    rng = np.random.default_rng(0)
    S = rng.normal(size=(50, 3, 4))
    R = np.array([0.1, 0.2, 0.5])
    M = sum(S[k].T @ np.diag(1 / R) @ S[k] for k in range(50))
    np.testing.assert_allclose(fisher_information(S, R), M, rtol=1e-12)
    np.testing.assert_allclose(fisher_information(S, np.diag(R)), M, rtol=1e-12)


def test_coloured_covariance_matches_the_double_sum():
    rng = np.random.default_rng(1)
    n, n_out, p = 80, 2, 3
    S = rng.normal(size=(n, n_out, p))
    white = rng.normal(size=(n + 5, n_out))
    v = np.stack([np.convolve(white[:, i], np.ones(5) / 5, mode="valid")[:n] for i in range(n_out)], axis=1)
    R = np.mean(v**2, axis=0)
    Minv = np.linalg.inv(fisher_information(S, R))
    middle = np.zeros((p, p))
    for i in range(n_out):
        r = np.array([np.sum(v[: n - tau, i] * v[tau:, i]) / n for tau in range(n)])
        A = S[:, i, :] / R[i]
        for a in range(n):
            for b in range(n):
                middle += np.outer(A[a], A[b]) * r[abs(a - b)]
    np.testing.assert_allclose(coloured_covariance(S, v, R, Minv), Minv @ middle @ Minv, rtol=1e-9)


def test_coloured_bounds_exceed_plain_for_coloured_residuals():
    rng = np.random.default_rng(2)
    n = 500
    S = rng.normal(size=(n, 1, 2)).cumsum(axis=0) / 10  # smooth sensitivities
    v = np.convolve(rng.normal(size=n + 20), np.ones(20) / 20, mode="valid")[:n, None]
    R = np.mean(v**2, axis=0)
    info = Information.from_sensitivities(S, R, ["a", "b"])
    coloured = np.sqrt(np.diag(coloured_covariance(S, v, R, info.covariance)))
    assert np.all(coloured > 1.5 * info.crb)


def test_weak_directions_name_the_collinear_parameters():
    rng = np.random.default_rng(3)
    x = rng.normal(size=200)
    S = np.stack([x, 2 * x + 1e-6 * rng.normal(size=200), rng.normal(size=200)], axis=-1)[:, None, :]
    info = Information.from_sensitivities(S, np.array([1.0]), ["Cl: beta", "Cl: alpha*beta", "Cl: da"])
    weak = info.unidentifiable()
    assert len(weak) == 1
    assert set(weak[0].combination) == {"Cl: beta", "Cl: alpha*beta"}
    assert "Cl: beta" in weak[0].describe()


def test_unexcited_parameter_is_reported():
    S = np.zeros((10, 1, 2))
    S[:, 0, 0] = np.arange(10.0)
    info = Information.from_sensitivities(S, np.array([1.0]), ["CY: beta", "CY: da"])
    assert info.unidentifiable()[0].combination == {"CY: da": 1.0}


def test_round_off_below_zero_on_the_diagonal_is_no_information():
    # The inverse of an ill-conditioned covariance can put -1e-12 where the data give nothing.
    M = np.array([[4.0, 0.0], [0.0, -1e-12]])
    info = Information.from_matrix(M, ["Cm: alpha", "Cm: de"])
    with np.errstate(invalid="raise"):
        normalised = info.normalised()
        weak = info.unidentifiable(np.array([-0.5, -1.0]))
    assert np.allclose(normalised, [[1.0, 0.0], [0.0, 0.0]])
    assert weak[0].combination == {"Cm: de": 1.0}
