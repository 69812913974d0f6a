"""The exchange (swap) refinement of stepwise regression: a stand-in the F-in/F-out path kept is
swapped for the true term; without ``exchange`` the procedure is unchanged."""
import numpy as np
import pytest

from sid.errors import ModelError
from sid.structure.exchange import _swap_sse
from sid.structure.stepwise import _Basis, stepwise

TRUTH = {"1", "x1", "x2"}


def stand_in_case(seed, m=400, sigma=0.1, partial_f=4.0):
    """y = x1 + 2 x2 + noise; the candidate s = x1 + x2 + w fits y best alone, so it enters first,
    then x1 or x2; w is sized so that the other true term's partial F given s and the first is
    about ``partial_f``, below the Sidak F-in (about 6.3), while s's given the truth is noise's."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, m)
    x1, x2 = np.sin(2 * np.pi * 3 * t), np.cos(2 * np.pi * 5 * t)
    w = rng.standard_normal(m)
    w -= w.mean()
    w *= np.sqrt(partial_f * sigma**2 / (4 * m)) / np.std(w)
    others = [np.sin(2 * np.pi * k * t + 0.3) for k in (7, 11, 13)]
    X = np.column_stack([np.ones(m), x1, x2, x1 + x2 + w, *others])
    y = x1 + 2 * x2 + sigma * rng.standard_normal(m)
    return X, y, ["1", "x1", "x2", "s", "n1", "n2", "n3"]


def test_exchange_swaps_the_stand_in_for_the_true_term():
    X, y, names = stand_in_case(2)
    plain = stepwise(X, y, names)
    assert set(plain.selected) == {"1", "s", "x2"}
    swapped = stepwise(X, y, names, exchange=True)
    assert set(swapped.selected) == TRUTH
    actions = [(h["action"], h["term"]) for h in swapped.history]
    assert actions[:len(plain.history)] == [(h["action"], h["term"]) for h in plain.history]
    assert ("remove", "s") in actions[len(plain.history):]
    assert swapped.fit.sse < plain.fit.sse


def test_exchange_recovers_the_truth_where_the_path_keeps_the_stand_in():
    # Over 30 draws the path alone keeps s in most (measured: 2 of 30 exact) and the swaps recover
    # the truth in most (measured: 17 of 30); the bounds leave room for either to vary.
    plain = exchanged = 0
    for seed in range(30):
        X, y, names = stand_in_case(seed)
        plain += set(stepwise(X, y, names).selected) == TRUTH
        exchanged += set(stepwise(X, y, names, exchange=True).selected) == TRUTH
    assert plain <= 6
    assert exchanged >= 12


def test_swap_sse_equals_brute_force_refits():
    X, y, names = stand_in_case(0)
    Xs = X / np.linalg.norm(X, axis=0)
    model = [0, 3, 1]
    basis = _Basis(Xs, y, model)
    swaps = _swap_sse(basis, {0})
    assert np.all(np.isinf(swaps[0]))  # the forced constant never leaves
    for pos in (1, 2):
        for j in range(X.shape[1]):
            if j in model:
                assert np.isinf(swaps[pos, j])
                continue
            cols = [c for c in model if c != model[pos]] + [j]
            e = y - Xs[:, cols] @ np.linalg.lstsq(Xs[:, cols], y, rcond=None)[0]
            assert swaps[pos, j] == pytest.approx(e @ e, rel=1e-9)


def test_exchange_leaves_a_model_no_swap_improves():
    for seed in range(30):
        X, y, names = stand_in_case(seed)
        plain = stepwise(X, y, names)
        if set(plain.selected) == TRUTH:
            break
    else:
        pytest.fail("no draw in which the path finds the truth")
    swapped = stepwise(X, y, names, exchange=True)
    assert swapped.selected == plain.selected
    assert swapped.history == plain.history


def test_exchange_needs_the_final_model():
    X, y, names = stand_in_case(0)
    with pytest.raises(ModelError, match="criterion='none'"):
        stepwise(X, y, names, criterion="total_f", exchange=True)


def test_the_swap_made_is_the_best_one_after_which_every_term_passes_f_out():
    # Brute force over random correlated designs: of the swaps that leave every non-forced term above
    # F-out, the one made has the smallest SSE. A rejected trial's undo reorders the model, so a swap
    # scored by position could remove another term than the one scored (and raise the SSE).
    from sid.structure.exchange import best_swap
    from sid.structure.stepwise import _Scorer

    f_out, checked, rejected_first = 2.74, 0, 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        m, n = 60, 8
        X = np.column_stack([np.ones(m), rng.standard_normal((m, n - 1)) @ rng.uniform(-1, 1, (n - 1, n - 1))])
        X /= np.linalg.norm(X, axis=0)
        y = X[:, 1:4] @ rng.uniform(-2, 2, 3) + 0.3 * rng.standard_normal(m)
        model = [0, *rng.choice(np.arange(1, n), 4, replace=False).tolist()]
        names = [f"x{j}" for j in range(n)]
        scorer = _Scorer(y, 0, 1.0, 0.95, "sidak")
        feasible = {}
        for pos in range(1, len(model)):
            for j in set(range(1, n)) - set(model):
                trial = _Basis(X, y, [c for c in model if c != model[pos]] + [j])
                if np.all(trial.model_f()[1:] >= f_out):
                    feasible[(model[pos], j)] = trial.sse()
        basis = _Basis(X, y, model)
        swaps = _swap_sse(basis, {0})
        best_unchecked = np.unravel_index(np.argmin(swaps), swaps.shape)
        swap = best_swap(basis, names, {0}, scorer, f_out)
        wanted = min(feasible, key=feasible.get) if feasible else None
        if wanted is None or feasible[wanted] >= _Basis(X, y, model).sse() * (1 - 1e-9):
            assert swap == []
            continue
        made = (names.index(swap[0]["term"]), names.index(swap[1]["term"]))
        assert made == wanted, (seed, made, wanted)
        assert basis.sse() == pytest.approx(feasible[wanted], rel=1e-9)
        checked += 1
        rejected_first += (model[best_unchecked[0]], int(best_unchecked[1])) != wanted
    assert checked >= 10 and rejected_first >= 3, (checked, rejected_first)


def test_the_swaps_count_against_max_steps():
    X, y, names = stand_in_case(2)
    full = stepwise(X, y, names, exchange=True)
    for budget in range(len(full.history)):
        assert len(stepwise(X, y, names, exchange=True, max_steps=budget).history) <= budget
