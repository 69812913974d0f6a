"""planner.optimal.overdrive (more power within the amplitude limits) and planner.optimal.reach (the
smallest worst bound any input within the limits can give), on the table aircraft's lateral case."""
import dataclasses
import sys

import numpy as np
import pytest

from planner import optimal
from planner.optimal.allocation import score
from planner.optimal.floor import _largest, _toeplitz
from planner.optimal.reach import reach
from sid.estimation.information import Information
from tests.planner.test_optimal import AMPLITUDE, EXCURSION, band, problem, setup  # noqa: F401 (fixtures)

SHORT = {"duration": 10.0, "dt": 0.05}  # 100 harmonics below the Nyquist frequency keep the bound's program small


@pytest.fixture(scope="module")
def free(setup):
    return problem(setup, **SHORT)


@pytest.fixture(scope="module")
def limited(setup):
    return problem(setup, excursion=EXCURSION, **SHORT)


@pytest.fixture(scope="module")
def designs(free, limited, band):
    return {name: optimal.design_multisine(p, band, criterion="worst").maneuver(seed=1)
            for name, p in (("free", free), ("limited", limited))}


def _worst(problem, maneuver):
    """The largest relative variance (CRB / |value|)^2 of ``maneuver`` flown on the linear model."""
    index = list(np.flatnonzero(problem.values != 0.0))
    return -float(score(problem, optimal.record_information(problem, maneuver), "worst", index))


def test_overdrive_keeps_the_limits_and_lowers_the_worst_bound(free, limited, designs):
    designed = designs["free"]
    driven = optimal.overdrive(free, designed, "worst")
    assert driven.gain > 1.0
    samples = driven.maneuver.sample(1.0 / free.dt)
    for channel, limit in AMPLITUDE.items():
        assert np.max(np.abs(getattr(samples, channel))) <= limit * (1 + 1e-12), channel
    # its predicted bounds are those of the clipped record, and its worst bound is below the design's
    M = optimal.record_information(free, driven.maneuver)
    np.testing.assert_allclose(driven.crb, np.sqrt(np.diag(np.linalg.inv(M))), rtol=1e-6)
    assert _worst(free, driven.maneuver) < 0.9 * _worst(free, designed)
    # under excursion limits the gain is the largest whose linear responses keep them
    driven = optimal.overdrive(limited, designs["limited"], "worst")
    for output, peak in optimal.record_peaks(limited, driven.maneuver).items():
        assert peak <= limited.excursion[output], output


def test_a_design_past_its_excursion_limits_is_scaled_down_to_them(free, designs):
    # a phase set can pass the response peak factor the design assumed: with limits at 0.9 of the
    # design's own peaks no gain of 1 or more keeps them, so the largest gain below 1 that does is flown
    designed = designs["free"]
    peaks = optimal.record_peaks(limited := dataclasses.replace(free, excursion=EXCURSION), designed)
    tight = dataclasses.replace(limited, excursion={y: 0.9 * p for y, p in peaks.items()})
    driven = optimal.overdrive(tight, designed, "worst")
    assert 0.89 < driven.gain < 0.9
    assert all(peak <= tight.excursion[y] for y, peak in optimal.record_peaks(tight, driven.maneuver).items())
    np.testing.assert_allclose(driven.crb, Information.from_matrix(optimal.record_information(tight, driven.maneuver),
                                                                   tight.parameters).crb, rtol=1e-6)


def test_overdrive_keeps_the_rate_limit(free, designs):
    designed = designs["free"]
    samples = designed.sample(1.0 / free.dt)
    slope = {c: float(np.max(np.abs(np.diff(getattr(samples, c))))) / free.dt for c in AMPLITUDE}
    # a rate limit just above the design's own slopes leaves no room to scale it up
    driven = optimal.overdrive(free, designed, "worst", rate={c: 1.1 * s for c, s in slope.items()})
    assert driven.gain == 1.0 and driven.maneuver is designed


@pytest.mark.slow
def test_no_flown_design_beats_the_reach_and_the_reach_scales_with_the_amplitude(setup, free, limited, designs):
    bound = reach(limited)
    name, worst = bound.worst
    assert name in limited.parameters and worst > 0.0
    # the multisine and its overdriven version, on the linear model over the record, stay above it
    designed = designs["limited"]
    for maneuver in (designed, optimal.overdrive(limited, designed, "worst").maneuver):
        assert _worst(limited, maneuver) >= worst**2
    # with only the amplitudes binding, M grows as A^2: every relative bound halves with twice the amplitudes
    unlimited = reach(free)
    doubled = reach(problem(setup, amplitude={c: 2.0 * a for c, a in AMPLITUDE.items()}, **SHORT))
    assert set(unlimited.binding) == {"amplitude da", "amplitude dr"}
    np.testing.assert_allclose(doubled.rel, unlimited.rel / 2.0, rtol=2e-3)
    assert unlimited.worst[1] <= worst * (1 + 1e-6)  # the excursion limits can only cost


@pytest.mark.slow
def test_the_loop_flies_the_best_scoring_of_each_assignment_and_phase_set(free, band):
    from planner.inputs import PHASE_DRAWS, InputRequest, multisine_input

    request = InputRequest(free, band, "worst", None, index=1, seed=2)
    chosen = _worst(free, multisine_input(request).maneuver)
    tried, designs = [], {}
    for assignment in optimal.ASSIGNMENTS:
        designed = designs[assignment] = optimal.design_multisine(free, band, criterion="worst", assignment=assignment)
        for draw in range(PHASE_DRAWS):
            driven = optimal.overdrive(free, designed.maneuver(seed=request.seed * PHASE_DRAWS + draw), "worst")
            # the score it is chosen by is that of its record from rest on the linear model
            assert driven.score == pytest.approx(-_worst(free, driven.maneuver), rel=1e-6)
            tried.append(-driven.score)
    assert chosen == pytest.approx(min(tried), rel=1e-6)
    # one phase set of one assignment, as the loop flew before, scores worse: by 3 % or more when the score
    # saw the terms of degree one alone, by 1.4 % (1.204 against 1.221) since it counts the constants,
    # initial states and powers of alpha the fit estimates too (planner.unknowns.Unknowns), which take
    # part of every candidate's information alike
    single = optimal.overdrive(free, designs["interleave"].maneuver(seed=request.seed), "worst")
    assert chosen < 0.995 * -single.score, (chosen, -single.score, sorted(tried))


def test_overdrive_stays_within_the_held_gain_where_a_control_law_flies(free, designs):
    import dataclasses

    from planner.optimal.overdrive import HELD_GAIN

    assert optimal.overdrive(free, designs["free"], "worst").gain > HELD_GAIN
    # a law of zero gains flies the same airframe: only the cap differs
    held = dataclasses.replace(free, feedback={"da": {"p": 0.0}})
    assert optimal.overdrive(held, designs["free"], "worst").gain == HELD_GAIN


@pytest.mark.slow  # about 28 s on 2 loaded cores: two floors of 5 s each (counting the constants) and a multisine design
def test_the_floor_is_below_every_designed_input_and_scales_with_the_amplitude(setup, free, band):
    floor = optimal.floor(free)
    name, worst = floor.worst
    assert name in free.parameters and worst > 0.0
    # no input flown from rest beats it: the multisine, overdriven
    designed = optimal.design_multisine(free, band, criterion="worst")
    start = designed.maneuver(seed=1)
    for maneuver in (start, optimal.overdrive(free, start, "worst").maneuver):
        assert _worst(free, maneuver) >= worst**2
    # the information grows as A^2 at most: twice the amplitudes, half the floor
    doubled = optimal.floor(problem(setup, amplitude={c: 2.0 * a for c, a in AMPLITUDE.items()}, **SHORT))
    np.testing.assert_allclose(doubled.worst[1], worst / 2.0, rtol=2e-2)



@pytest.mark.slow  # about 21 s on 2 loaded cores: two floors, one counting the nuisances, and a multisine design
def test_the_counted_floor_is_below_every_designed_input_that_the_fit_counts_alike(free, band):
    import dataclasses

    fitted = dataclasses.replace(free, spec=dataclasses.replace(free.spec, fit_initial_state=True, output_bias=("ay",)))
    counted, alone = optimal.floor(fitted), optimal.floor(dataclasses.replace(fitted, count_unknowns=False))
    assert np.all(counted.rel >= alone.rel) and counted.worst[1] > 1.1 * alone.worst[1]
    # the designed multisine and its overdriven version, their bounds counting the same nuisances and more
    start = optimal.design_multisine(fitted, band, criterion="worst").maneuver(seed=1)
    for maneuver in (start, optimal.overdrive(fitted, start, "worst").maneuver):
        assert _worst(fitted, maneuver) >= counted.worst[1] ** 2


def test_the_floor_from_its_starting_directions_is_the_dense_formula(setup, monkeypatch):
    # The floor builds H_z from one pulse per channel, by the linear model's shift invariance, and takes
    # sigma_max by Lanczos; the module docstring's bound from every pulse simulated and a full SVD must agree
    # (the parameters alone here: the nuisances counted are the next test's).
    small = problem(setup, duration=2.0, dt=0.1, count_unknowns=False)
    got = optimal.floor(small)
    n_t, n_ch, n_out = 20, len(small.channels), len(small.outputs)
    n = n_t * n_ch
    pulses = np.zeros((n, n_t, n_ch))
    pulses[np.arange(n), np.arange(n) // n_ch, np.arange(n) % n_ch] = 1.0
    ds = small.linear.simulate(pulses, small.dt)[1][:, :, :n_out, :]
    limit = np.tile([small.amplitude[c] for c in small.channels], n_t)
    H = np.moveaxis(ds / np.sqrt(small.variances)[:, None] * limit[:, None, None, None], 0, -2).reshape(n_t * n_out, n, -1)
    white = np.einsum("rap,raq->pq", H, H) + small.prior
    index = [small.parameters.index(p) for p in got.parameters]
    dense = []
    for j, z in zip(index, np.linalg.solve(white, np.eye(len(small.parameters))[:, index]).T):
        sigma = np.linalg.svd(H @ z, compute_uv=False)[0]
        dense.append(abs(z[j]) / np.sqrt(n * sigma**2 + z @ small.prior @ z) / abs(small.values[j]))
    dense = np.array(dense)
    # the search raises only the SEARCHED largest starting floors, judged in the parameters' units
    searched = np.argsort(dense * np.abs(small.values[index]))[-3:]
    others = np.setdiff1d(np.arange(len(dense)), searched)
    np.testing.assert_allclose(got.rel[others], dense[others], rtol=1e-10)
    assert np.all(got.rel[searched] >= dense[searched] * (1 - 1e-12))
    # and the search's sigma_max and its gradient are the dense matrix's
    amplitude = np.array([small.amplitude[c] for c in small.channels])
    base = ds[:n_ch] / np.sqrt(small.variances)[:, None] * amplitude[:, None, None, None]
    z = np.random.default_rng(0).standard_normal(len(small.parameters))
    sigma, gradient = _largest(base, z, *_toeplitz(n_t, n_out, n_ch))
    dense_sigma = lambda z: np.linalg.svd(H @ z, compute_uv=False)[0]  # noqa: E731
    assert sigma == pytest.approx(dense_sigma(z), rel=1e-12)
    step = 1e-6 * np.eye(len(z))
    np.testing.assert_allclose(gradient, [(dense_sigma(z + h) - dense_sigma(z - h)) / 2e-6 for h in step],
                               rtol=1e-6, atol=1e-8 * np.max(np.abs(gradient)))
    # where Lanczos does not converge (clustered singular values), the full SVD gives the same triple
    floor_module = sys.modules["planner.optimal.floor"]  # the package's ``floor`` is the function

    def unconverged(*args, **kwargs):
        raise floor_module.ArpackNoConvergence("no convergence", np.empty(0), np.empty((0, 0)))

    monkeypatch.setattr(floor_module, "svds", unconverged)
    fallback = _largest(base, z, *_toeplitz(n_t, n_out, n_ch))
    assert fallback[0] == pytest.approx(sigma, rel=1e-12)
    np.testing.assert_allclose(np.abs(fallback[1]), np.abs(gradient), rtol=1e-9)


@pytest.fixture(scope="module")
def fitted(setup):
    """The short problem of a fit that also estimates the initial states and a bias on ay, beside the constants."""
    import dataclasses

    small = problem(setup, duration=2.0, dt=0.1)
    return dataclasses.replace(small, spec=dataclasses.replace(small.spec, fit_initial_state=True, output_bias=("ay",)))


def test_the_counted_floor_is_the_dense_formula_and_no_input_beats_it(fitted, monkeypatch):
    # The bound counting the nuisances, from one pulse per channel and Lanczos, against the module
    # docstring's from every pulse simulated, the nuisances' sensitivities from rest by
    # Unknowns.sensitivities, the projection off their span and a full SVD.
    import dataclasses

    from planner.optimal.floor import _Bound, _fixed
    from planner.optimal.problem import flown_information

    n_t, n_ch, n_out = 20, len(fitted.channels), len(fitted.outputs)
    n = n_t * n_ch
    # on the symmetric airframe the lateral constants' forcing does not change to first order with the
    # lateral input: with the initial states and the bias, every nuisance of this fit is counted
    assert fitted.unknowns.names == ("CY: 1", "Cl: 1", "Cn: 1", "initial beta", "initial p", "initial r",
                                     "initial phi", "bias ay")
    pulses = np.zeros((n, n_t, n_ch))
    pulses[np.arange(n), np.arange(n) // n_ch, np.arange(n) % n_ch] = 1.0
    ds = fitted.linear.simulate(pulses, fitted.dt)[1][:, :, :n_out, :]
    weight = 1.0 / np.sqrt(fitted.variances)[:, None]
    limit = np.tile([fitted.amplitude[c] for c in fitted.channels], n_t)
    H = np.moveaxis(ds * weight * limit[:, None, None, None], 0, -2).reshape(n_t * n_out, n, -1)
    _, _, rest = fitted.linear.flight(np.zeros((n_t, n_ch)), fitted.dt)
    G = (fitted.unknowns.sensitivities(fitted.linear, rest, fitted.dt)[:, :n_out, :] * weight).reshape(n_t * n_out, -1)
    Pi = np.eye(len(G)) - G @ np.linalg.pinv(G)
    prior = np.diag(1e4 / fitted.values**2)  # a prior, so that its term is checked too

    def dense(z, j):
        return z[j] / np.sqrt(n * np.linalg.svd(Pi @ (H @ z), compute_uv=False)[0] ** 2 + z @ prior @ z)

    amplitude = np.array([fitted.amplitude[c] for c in fitted.channels])[:, None, None, None]
    bound = _Bound(ds[:n_ch] * weight * amplitude, prior, (_fixed(fitted, pulses[:n_ch]) * weight).reshape(n_t * n_out, -1))
    rng = np.random.default_rng(1)
    for j in (0, 3):
        z = rng.standard_normal(len(fitted.parameters))
        value, gradient = bound.negative(z, j)
        assert -value == pytest.approx(dense(z, j), rel=1e-9)
        step = 1e-6 * np.eye(len(z))
        np.testing.assert_allclose(-gradient, [(dense(z + h, j) - dense(z - h, j)) / 2e-6 for h in step],
                                   rtol=1e-5, atol=1e-7 * np.max(np.abs(gradient)))

    # the floor projects off that span, noise-weighted
    floor_module = sys.modules["planner.optimal.floor"]
    built = []
    monkeypatch.setattr(floor_module, "_Bound", lambda *args: built.append(_Bound(*args)) or built[-1])
    got = optimal.floor(fitted)
    assert built[0].span is None and built[1].span.shape[1] == G.shape[1]
    np.testing.assert_allclose(built[1].span @ built[1].span.T, np.eye(len(G)) - Pi, atol=1e-9)
    monkeypatch.undo()

    # counting the nuisances raises the floor (here by a third on CY: phat), never lowers it, and no
    # input within the limits beats it on any parameter, counted as the design counts them
    alone = optimal.floor(dataclasses.replace(fitted, count_unknowns=False))
    assert np.all(got.rel >= alone.rel) and np.max(got.rel / alone.rel) > 1.2
    index = [fitted.parameters.index(p) for p in got.parameters]
    limits = np.array([fitted.amplitude[c] for c in fitted.channels])
    for draw in range(8):
        u = limits * (np.sign(rng.standard_normal((n_t, n_ch))) if draw % 2 else rng.uniform(-1, 1, (n_t, n_ch)))
        crb = np.sqrt(np.diag(np.linalg.inv(flown_information(fitted, u)[1])))[index]
        assert np.all(crb / np.abs(fitted.values[index]) >= got.rel), draw


@pytest.mark.slow
def test_a_worst_bound_multisine_designed_in_a_pool_is_the_one_designed_in_this_process(free, band):
    import dataclasses

    from planner.inputs import InputRequest, multisine_input
    from planner.parallel import design_pool

    request = InputRequest(free, band, "worst", None, index=1, seed=2)
    with design_pool(2) as pool:
        pooled = multisine_input(dataclasses.replace(request, pool=pool))
    here = multisine_input(request)
    assert pooled.maneuver == here.maneuver and pooled.predicted == here.predicted
    assert pooled.description == here.description
