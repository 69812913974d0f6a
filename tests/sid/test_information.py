"""Fisher information, Cramér-Rao bounds, coloured-residual correction, weak directions."""
import json

import numpy as np
import pytest

from sid.estimation.information import Information, coloured_covariance, fisher_information, undetermined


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


def test_an_unexcited_parameter_is_listed_once_then_the_weakest_of_the_rest():
    # Its row of the normalised information is zero, an eigenvector of eigenvalue 0 as well.
    rng = np.random.default_rng(7)
    x = rng.normal(size=200)
    S = np.stack([x, 2 * x + 1e-3 * rng.normal(size=200), np.zeros(200), rng.normal(size=200)], axis=-1)[:, None, :]
    info = Information.from_sensitivities(S, np.array([1.0]), ["Cl: beta", "Cl: alpha*beta", "Cl: da", "Cl: dr"])
    weak = info.weak_directions(count=4)
    assert sum("Cl: da" in w.combination for w in weak) == 1
    assert weak[0].combination == {"Cl: da": 1.0} and len(weak) == 4
    assert set(weak[1].combination) == {"Cl: beta", "Cl: alpha*beta"} and 0.0 < weak[1].eigenvalue < 1e-4
    assert weak[1].eigenvalue <= weak[2].eigenvalue <= weak[3].eigenvalue


def test_round_off_below_zero_on_the_diagonal_is_no_information():
    # The inverse of an ill-conditioned covariance can put -1e-12 where the data give nothing.
    M = np.array([[4.0, 0.0], [0.0, -1e-12]])
    info = Information.from_matrix(M, ["Cm: alpha", "Cm: de"])
    with np.errstate(invalid="raise"):
        normalised = info.normalised()
        weak = info.unidentifiable(np.array([-0.5, -1.0]))
    assert np.allclose(normalised, [[1.0, 0.0], [0.0, 0.0]])
    assert weak[0].combination == {"Cm: de": 1.0}


def test_an_unexcited_parameter_has_an_infinite_bound_not_zero():
    # The pseudo-inverse gives a parameter with no information a variance of 0: perfectly determined.
    x = np.random.default_rng(5).normal(size=200)
    S = np.stack([x, np.zeros(200)], axis=-1)[:, None, :]
    info = Information.from_sensitivities(S, np.array([0.5]), ["Cl: beta", "Cl: da"])
    assert info.crb[0] == pytest.approx(1.0 / np.sqrt(np.sum(x**2) / 0.5), rel=1e-12)
    assert np.isinf(info.crb[1])
    assert "Cl: da     CRB not identifiable" in info.summary()
    written = json.loads(json.dumps(info.to_json(), allow_nan=False))
    assert written["crb"] == [pytest.approx(info.crb[0]), None]


def test_an_exactly_collinear_pair_has_infinite_bounds_and_the_rest_its_own():
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=200), rng.normal(size=200)
    S = np.stack([x, 2 * x, y + 0.3 * x], axis=-1)[:, None, :]
    info = Information.from_sensitivities(S, np.array([0.5]), ["a", "b", "c"])
    assert np.all(np.isinf(info.crb[:2]))
    # c's bound is the one with the pair replaced by the single column they span.
    alone = Information.from_sensitivities(S[:, :, [0, 2]], np.array([0.5]), ["a", "c"])
    assert info.crb[2] == pytest.approx(alone.crb[1], rel=1e-9)


def test_every_exactly_dependent_parameter_has_an_infinite_bound():
    # inv returned without error on about half of these exactly singular matrices (round-off keeps
    # them invertible), which gave the dependent parameter a huge finite bound; the rank test is first.
    rng = np.random.default_rng(0)
    for _ in range(200):
        p, n = rng.integers(3, 12), int(rng.choice([200, 2000, 20000]))
        X = rng.normal(size=(n, p)) * 10.0 ** rng.uniform(-4, 4, size=p)  # decades apart, as states and derivatives
        k = rng.integers(1, p)
        X[:, k] = X[:, :k] @ rng.normal(size=k)
        info = Information.from_sensitivities(X[:, None, :], np.array([0.3]), [f"C{i}" for i in range(p)])
        assert np.isinf(info.crb[k]) and np.all(np.isfinite(info.crb[k + 1:]))


def test_an_information_negative_in_one_direction_gives_infinite_bounds_never_zero():
    # An information (a sum of squares) has no negative eigenvalue but by round-off; one beyond the
    # rank test's threshold, inverted, made every diagonal of the covariance negative, and the floor
    # at zero turned that into bounds of 0: perfect knowledge, where the matrix holds none to trust.
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(4, 4)))
    M = (Q * np.array([3.0, 1.0, 0.5, -1e-12])) @ Q.T
    info = Information.from_matrix(M, list("abcd"))
    assert np.all(np.isinf(info.crb)) and undetermined(M).all()
    # As the same matrix with that direction exactly null.
    proper = (Q[:, :3] * np.array([3.0, 1.0, 0.5])) @ Q[:, :3].T
    np.testing.assert_array_equal(Information.from_matrix(proper, list("abcd")).crb, info.crb)


def test_a_well_determined_set_has_no_undetermined_parameter():
    S = np.random.default_rng(6).normal(size=(100, 2, 3))
    M = fisher_information(S, np.array([1.0, 2.0]))
    assert not undetermined(M).any()
    np.testing.assert_allclose(Information.from_matrix(M, list("abc")).crb, np.sqrt(np.diag(np.linalg.inv(M))), rtol=1e-12)


def test_a_covariance_marks_what_its_information_could_not_determine():
    # A sandwich built on a pseudo-inverse carries the undetermined parameter's finite (wrong) variance.
    info = Information.from_covariance(np.diag([0.04, 0.09]), ["a", "b"], np.array([False, True]))
    assert info.crb[0] == pytest.approx(0.2) and np.isinf(info.crb[1])
