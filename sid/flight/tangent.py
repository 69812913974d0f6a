"""A fixed-step RK4 trajectory and its sensitivities, solved over the whole record at once.

The trajectory is the solution of the recursion ``x_{s+1} = F(x_s, theta)``, ``s < M``, of RK4
steps from a given ``x_0``. Stepping it in a Python loop evaluates the equations once per stage and
step: about 2400 calls for a 60 s record at 10 Hz, whatever the batch, and the interpreter's cost
per call (about 0.2 ms) sets the time of every output-error iteration. Newton's method on the
recursion evaluates the equations at one stage of EVERY step in one call, four calls a sweep, with
the state and coefficient perturbations that give the stage Jacobians in the same calls (a
parameter's derivative is its coefficient's times its term: a lateral model's 19 parameters take 3
rows, not 19, of the 8 each call evaluates); the loop
left is the forward substitution of the linearised recursion, one small matrix product per step.
From a guess near the solution (the measured states, or the last iterate's trajectory moved along
its sensitivities) it converges quadratically to the trajectory the loop would give, and the
derivative of the RK4 map that it builds gives the sensitivities to the parameters and to the
initial states: those of the discrete recursion itself, with the stage Jacobians from forward
differences.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from sid.model.aero import PolynomialAero
from sid.flight.aircraft import Aircraft
from sid.flight.dynamics import N_STATES, StageSeries, in_envelope
from sid.errors import SimulationError

MAX_SWEEPS = 12
TOLERANCE = 1e-10
"""Newton stops when no integrated state moves by more than this fraction of its largest value
over the record (plus a floor of its unit), or would not in the next sweep (:func:`solve`): the
remaining error is then round-off."""
_RELATIVE_STEP = 1e-7  # forward differences: about sqrt(eps), enlarged for the round-off of the equations
_STATE_FLOOR = 1e-2  # rad, rad/s, m/s, m: a state that stays near zero still gets a step its rate notices
_PARAMETER_FLOOR = 0.1  # per unit of the term: a parameter near zero still gets a step the outputs notice
_COEFFICIENT_STEP = 1e-7
"""Step of the declared coefficients (nondimensional, of order 0.01 to 1): the equations are affine
in them, so it sets the round-off alone."""
BLOCK_STEPS = 2048
"""Steps evaluated together: (rows x block) temporaries of a few hundred kB, which stay in cache."""
_OFFSETS = (0.0, 0.5, 0.5, 1.0)
"""The RK4 stages' offsets ``c_i`` within a step, of the step ``h``."""
_CHUNK = 64
"""Steps of the forward substitution stepped together, one chunk after the other (:func:`_substitute`)."""


class NotConverged(SimulationError):
    """Newton's method did not reach the trajectory: it departs, or the guess was too far from it.

    The caller steps the recursion in the loop instead (:func:`sid.flight.dynamics.simulate`), which
    gives the same trajectory or tells where it departs."""


@dataclasses.dataclass(frozen=True)
class Tangent:
    """A trajectory on the RK4 step grid and its first derivatives.

    Attributes
    ----------
    states : ``(M + 1, N_STATES)``, forced states included (read from their series).
    sensitivities : ``(M + 1, n_x, p + n_x)``: the integrated states' derivatives with respect to
        the aerodynamic parameters, then to the initial integrated states.
    sweeps : Newton sweeps taken.
    """

    states: np.ndarray
    sensitivities: np.ndarray
    sweeps: int

    def predict(self, integrated: np.ndarray, change: np.ndarray) -> np.ndarray:
        """States ``(M + 1, N_STATES)`` moved to first order by ``change`` of ``(theta, x0)``: the
        guess that Newton starts from after a Gauss-Newton step."""
        guess = self.states.copy()
        guess[:, integrated] += self.sensitivities @ change
        return guess


@dataclasses.dataclass(frozen=True)
class Rows:
    """The parameter sets one evaluation of the equations carries to give their derivatives: the
    nominal, one per integrated state (the caller steps the states), then the steps whose differences
    give the derivatives by the parameters.

    Those steps are the declared coefficients' (three for a lateral model), chained to the
    parameters by the terms' values (:meth:`~sid.model.aero.PolynomialAero.by_parameters`): the
    parameters enter the equations through the coefficients alone, and linearly. Where alpha-dot
    is solved from the forces it enters, the terms of ``alphadot_hat`` depend on the parameters as
    well, and the steps are the parameters' own, one row each.

    Attributes
    ----------
    aero : the model with one parameter set per row.
    n_x : integrated states.
    steps : the steps of the rows after the states' (none without sensitivities).
    chained : whether those are the coefficients' steps.
    nominal : the model at the nominal parameters, one set.
    """

    aero: PolynomialAero
    n_x: int
    steps: np.ndarray
    chained: bool
    nominal: PolynomialAero

    @classmethod
    def of(cls, aero: PolynomialAero, n_x: int, d_theta: np.ndarray, *, solves_alphadot: bool,
           sensitivities: bool = True) -> Rows:
        """Rows about ``aero`` (one parameter set), with parameter steps ``d_theta`` where they are
        needed; ``solves_alphadot`` as :attr:`sid.flight.dynamics.StageSeries.solves_alphadot`."""
        theta = np.asarray(aero.theta, dtype=float)
        chained = not (aero.uses_alphadot and solves_alphadot)
        if chained:
            n_c = len(aero.coefficient_names) if sensitivities else 0
            steps = np.full(n_c, _COEFFICIENT_STEP)
            shifts = np.zeros((1 + n_x + n_c, len(aero.coefficient_names)))
            shifts[1 + n_x + np.arange(n_c), np.arange(n_c)] = steps
            return cls(aero.shifted(shifts), n_x, steps, True, aero)
        steps = d_theta if sensitivities else d_theta[:0]
        rows = np.tile(theta, (1 + n_x + len(steps), 1))
        rows[1 + n_x + np.arange(len(steps)), np.arange(len(steps))] += steps
        return cls(aero.with_parameters(rows), n_x, steps, False, aero)

    def by_parameters(self, f: np.ndarray, variables) -> np.ndarray:
        """Derivatives ``(..., k, p)`` by the parameters of ``f`` evaluated over the rows
        (``(rows, ..., k)``) at ``variables`` (the evaluation's :attr:`Derivatives.variables`)."""
        return self.to_parameters(self.by_steps(f), variables)

    def by_steps(self, f: np.ndarray) -> np.ndarray:
        """Derivatives ``(..., k, len(steps))`` of ``f`` (``(rows, ..., k)``) by the steps' rows."""
        return np.moveaxis((f[1 + self.n_x:] - f[0]) / self.steps[:, None, None], 0, -1)

    def to_parameters(self, by_steps: np.ndarray, variables) -> np.ndarray:
        """Derivatives ``(..., k, p)`` by the parameters from ``by_steps`` (or any linear map of
        them along ``k``) at the evaluation's ``variables``."""
        if not self.chained or not len(self.steps):
            return by_steps
        nominal = {k: v[0] if np.ndim(v) == by_steps.ndim - 1 else v for k, v in variables.items()}
        return self.nominal.by_parameters(by_steps, nominal)


def solve(
    aero: PolynomialAero,
    aircraft: Aircraft,
    series: StageSeries,
    x0: np.ndarray,
    integrated: np.ndarray,
    guess: np.ndarray,
    *,
    max_sweeps: int = MAX_SWEEPS,
    tol: float = TOLERANCE,
    sensitivities: bool = True,
) -> Tangent:
    """The RK4 trajectory of ``aero`` (one parameter set, ``(p,)``) from ``x0`` (``(N_STATES,)``)
    over ``series`` (built with ``batch=1``), integrating the states ``integrated`` (indices), and
    its sensitivities, by Newton's method from ``guess`` (``(M + 1, N_STATES)``). Without
    ``sensitivities`` only the trajectory is solved for (a line search's candidates), which needs
    the equations at the state steps alone, not at the coefficient steps (:class:`Rows`).

    Raises :class:`NotConverged` when ``max_sweeps`` sweeps do not bring the largest change below
    ``tol`` of the states' scale, or the trajectory leaves the envelope.
    """
    theta = np.asarray(aero.theta, dtype=float)
    if theta.ndim != 1:
        raise SimulationError("the tangent solver flies one parameter set at a time")
    integrated = np.asarray(integrated, dtype=int)
    nx, M = len(integrated), series.n_steps
    p = len(theta) if sensitivities else 0
    X = np.array(guess, dtype=float)
    if X.shape != (M + 1, N_STATES):
        raise SimulationError(f"the guess has shape {X.shape}, expected {(M + 1, N_STATES)}")
    X[0] = x0
    rows = Rows.of(aero, nx, difference_steps(X[:, integrated], theta)[1], solves_alphadot=series.solves_alphadot,
                   sensitivities=sensitivities)
    start = np.zeros((nx, 1 + p + (nx if sensitivities else 0)))
    if sensitivities:
        start[:, 1 + p:] = np.eye(nx)
    Z = np.empty((M + 1,) + start.shape)
    # A guess far off can overflow on its way out of the envelope; that is detected below, not warned of.
    previous = 0.0
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for sweep in range(1, max_sweeps + 1):
            d_x, _, scale = difference_steps(X[:, integrated], theta)
            # Block by block of steps: the equations' temporaries over (rows, block) stay in cache and
            # their memory is bounded, where whole-record arrays grew past the cache (and past 2 GB at
            # 100,000 samples). Each block's forcing is written into Z, then the forward substitution
            # of the linearised recursion adds the propagated part: the Newton correction (column 0)
            # and the sensitivities to the parameters and initial states (the rest) in one pass.
            Z[0] = start
            for a in range(0, M, BLOCK_STEPS):
                b = min(a + BLOCK_STEPS, M)
                step_map, mapped, by_theta = _steps(rows, aircraft, series, X[a:b], integrated, d_x, a)
                Z[a + 1:b + 1, :, 0] = mapped - X[a + 1:b + 1, integrated]
                Z[a + 1:b + 1, :, 1:1 + p] = by_theta
                Z[a + 1:b + 1, :, 1 + p:] = 0.0
                _substitute(step_map, Z[a:b + 1])
            # A value that is not finite carries to every later step of its column (0 * nan is nan),
            # so the last step tells, without a pass over the whole record.
            if not np.isfinite(Z[-1]).all():
                break
            change = Z[..., 0]
            X[:, integrated] += change
            if not in_envelope(X).all():
                break
            size = float(np.max(np.abs(change) / scale))
            # Newton converges quadratically: the next sweep would change the states by about
            # size^3 / previous^2. When that is below tol, and the trajectory this sweep's Jacobians
            # (so the sensitivities) were taken at was already within the forward differences' own
            # relative error, the confirming sweep would change neither: a third of the sweeps.
            if size < tol or (size < _RELATIVE_STEP and size**3 < tol * previous**2):
                _fill_forced(X, series)
                return Tangent(X, Z[..., 1:], sweep)
            previous = size
    raise NotConverged(f"Newton's method on the RK4 recursion did not converge in {max_sweeps} sweeps")


def difference_steps(states: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Forward-difference steps for the integrated ``states`` (``(n, n_x)``, over a record) and the
    parameters ``theta`` (``(p,)``), each in its own unit, and the states' scale (their largest
    magnitude plus a floor), against which Newton's changes are judged."""
    scale = np.max(np.abs(states), axis=0) + _STATE_FLOOR
    return _RELATIVE_STEP * scale, _RELATIVE_STEP * np.maximum(np.abs(theta), _PARAMETER_FLOOR), scale


def _steps(rows: Rows, aircraft: Aircraft, series: StageSeries, base: np.ndarray,
           integrated: np.ndarray, d_x: np.ndarray, first: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The RK4 steps ``first``, ``first + 1``, ... from the states ``base`` (``(m, N_STATES)``, one
    per step) at once: each step's derivative with respect to its start state (``(m, n_x, n_x)``),
    where it lands (``(m, n_x)``) and its derivative with respect to the parameters (``(m, n_x, p)``).

    The integrated states of ``rows``' state rows are stepped by ``d_x``. The stage Jacobians
    ``A_i``, ``B_i`` (forward differences at the nominal stage points) chain as the stages do:
    ``dk_i = A_i (dx + c_i h dk_{i-1}) + B_i dtheta``.
    """
    nx = len(integrated)
    eye = np.eye(nx)
    perturb = np.zeros((1 + nx + len(rows.steps), 1, N_STATES))
    perturb[1 + np.arange(nx), 0, integrated] = d_x
    h = series.h
    slopes, A, G, at = [], [], [], []
    for d in _OFFSETS:
        point = base if not slopes else base + (d * h) * slopes[-1]
        evaluated = series.derivatives(rows.aero, aircraft, point[None] + perturb, series.stages[d][:, 0, first:first + len(base)])
        slopes.append(evaluated.xdot[0])
        fi = evaluated.xdot[..., integrated]
        A.append(np.moveaxis((fi[1:1 + nx] - fi[0]) / d_x[:, None, None], 0, -1))
        G.append(rows.by_steps(fi))
        at.append(evaluated.variables)
    K = [A[0]]
    for i in (1, 2, 3):
        K.append(A[i] @ (eye + _OFFSETS[i] * h * K[-1]))
    weights = (h / 6.0) * np.array([1.0, 2.0, 2.0, 1.0])
    step_map = eye + sum(w * k for w, k in zip(weights, K))
    # by_theta = sum_i w_i L_i with L_i = B_i + c_i h A_i L_{i-1} (B_i = rows.to_parameters(G_i)),
    # summed backwards: sum_j V_j B_j with V_3 = w_3 and V_j = w_j + c_{j+1} h V_{j+1} A_{j+1}. The
    # products stay as narrow as the steps (a few coefficients), not the parameters, until each
    # stage's terms chain them to the parameters.
    V = weights[3] * eye
    by_theta = rows.to_parameters(V @ G[3], at[3])
    for j in (2, 1, 0):
        V = weights[j] * eye + (_OFFSETS[j + 1] * h) * (V @ A[j + 1])
        by_theta = by_theta + rows.to_parameters(V @ G[j], at[j])
    mapped = base[:, integrated] + (h / 6.0) * (slopes[0] + 2.0 * slopes[1] + 2.0 * slopes[2] + slopes[3])[:, integrated]
    return step_map, mapped, by_theta


def _substitute(step_map: np.ndarray, Z: np.ndarray) -> None:
    """The forward substitution ``Z[s + 1] += step_map[s] @ Z[s]``, in place (``Z``: ``(m + 1, n_x,
    k)``, the start then the forcing), chunk by chunk: within every chunk of :data:`_CHUNK` steps
    from a zero start, all chunks together, then the chunks' starts one after the other, then each
    chunk's start carried in. Some 100 vector operations a block instead of a Python loop over its
    2048 steps, which took a fifth of a sweep; the sums are the same up to their order."""
    m, nx = step_map.shape[:2]
    chunks = -(-m // _CHUNK)
    pad = chunks * _CHUNK - m  # identity maps and zero forcing past the end
    maps = np.concatenate([step_map, np.broadcast_to(np.eye(nx), (pad, nx, nx))]).reshape(chunks, _CHUNK, nx, nx)
    local = np.concatenate([Z[1:], np.zeros((pad,) + Z.shape[1:])]).reshape((chunks, _CHUNK) + Z.shape[1:])
    through = np.empty_like(maps)  # each step's map from its chunk's start
    through[:, 0] = maps[:, 0]
    for j in range(1, _CHUNK):
        local[:, j] += maps[:, j] @ local[:, j - 1]
        through[:, j] = maps[:, j] @ through[:, j - 1]
    starts = np.empty((chunks,) + Z.shape[1:])
    starts[0] = Z[0]
    for k in range(1, chunks):
        starts[k] = local[k - 1, -1] + through[k - 1, -1] @ starts[k - 1]
    local += through @ starts[:, None]
    Z[1:] = local.reshape((-1,) + Z.shape[1:])[:m]


def _fill_forced(X: np.ndarray, series: StageSeries) -> None:
    """Put the forced states' series into ``X`` at every step time (they are read, not solved for)."""
    if len(series.forced_idx):
        X[:-1, series.forced_idx] = series.forced(series.stages[0.0][:, 0]).T
        X[-1, series.forced_idx] = series.forced(series.stages[1.0][:, 0, -1])
