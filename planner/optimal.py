"""Input design as a convex problem: input power over harmonics, or weights over candidate signals.

Step 2 of the loop (``shared/design/architecture.md``), after Mehra's and Morelli's frequency-domain
design: on the identification model linearised at trim (:mod:`planner.linear`) the Fisher
information of an input is linear in the power it puts at each frequency, so choosing the powers
that maximise ``log det M`` (D-optimal) or minimise relative variances under power and response
limits is a convex problem, solved here with cvxpy.

Information of a sinusoid (the constant of the multisine form). Let channel ``c`` carry
``u(t) = a cos(w t + phi)`` (rad) for a whole number of periods of a record of ``T`` s sampled every
``dt`` s (``N = T/dt`` samples), in periodic steady state. The output sensitivities are
``s(t) = Re(S a exp(j(w t + phi)))`` with ``S = dG_c(jw)/dtheta`` (``n_out x p``, from
:meth:`~planner.linear.PerturbedLinearization.sensitivities`), and with ``R`` the per-sample noise
covariance (diagonal, the variances of :data:`sid.sensors.DEFAULT_NOISE`)::

    M = sum_n s(t_n)^T R^-1 s(t_n) = (N a^2 / 2) Re(S^H R^-1 S)

since the terms in ``exp(2j w t)`` sum to zero over whole periods (for ``0 < w < pi/dt``). With
the power ``w_ck = a^2/2`` (rad^2, the mean square) of harmonic ``k`` on channel ``c``::

    M(w) = M_prior + sum_ck w_ck M_ck,    M_ck = (T / dt) Re(S_ck^H R^-1 S_ck).

(For unit amplitude instead of unit power and a continuous-time noise density ``R dt`` this is
the familiar ``(T/2) Re(S^H R^-1 S)``.) Orthogonal harmonics add their information, their powers and
their responses' powers, which is what makes the limits linear in ``w``:

- amplitude, by a design relative peak factor ``RPF`` (``peak = sqrt(2) RPF rms`` for a
  symmetric signal): ``sum_k w_ck <= (A_c / RPF)^2 / 2``. The alternative bound on the sum of
  amplitudes, ``sum_k sqrt(2 w_ck) <= A_c``, is not convex in the powers (a sum of concave
  functions bounded above), so it is not used;
- response excursion of output ``y`` (peak ``L_y`` with a response peak factor ``RPF_y``):
  ``sum_ck w_ck |G_yc(j w_k)|^2 <= (L_y / RPF_y)^2 / 2``.

The classical form weighs candidate doublets, 3-2-1-1s and pulses instead; their information and
peak responses come from simulating the linearised sensitivities over the record
(:meth:`~planner.linear.PerturbedLinearization.simulate`), not from Parseval's infinite-time form,
because the spiral (time constant of tens of seconds) does not die out within a record and would
credit inputs with a mean for information the record never sees.
"""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence

import cvxpy as cp
import numpy as np
from scipy.optimize import minimize_scalar

from maneuvers import (Doublet, Maneuver, ManeuverError, Multisine, Multistep, Pulse, Signal, band_harmonics,
                       design_multisines, interleave)
from planner.linear import PerturbedLinearization, linearize_perturbed
from sid.aircraft import Aircraft
from sid.condition import TrimPoint
from sid.errors import ConfigError
from sid.information import Information, fisher_information
from sid.model import ModelSpec
from sid.sensors import DEFAULT_NOISE
from sid.terms import CONSTANT

CRITERIA: tuple[str, ...] = ("D", "A", "worst")
"""``D``: maximise ``log det M``. ``A``: minimise the sum of the targets' relative variances
``[M^-1]_ii / theta_i^2``. ``worst``: minimise the largest of them."""

ASSIGNMENTS: tuple[str, ...] = ("solver", "interleave")

KIND_FACTORS: Mapping[str, float] = {"doublet": 2.3, "3211": 1.6, "pulse": np.pi}
"""Classical candidates: the width ``factor / w`` (s) that puts a signal's energy at ``w`` (rad/s):
a doublet's pulse width, a 3-2-1-1's unit step, and for a pulse half a period."""

_SOLVERS = ("CLARABEL", "SCS")
_BINDING = 1e-3  # relative slack below which a constraint counts as binding
_NEGLIGIBLE = 1e-3  # power (of the channel's largest) below which a harmonic is left out
PEAK_FACTOR_ROUNDS = 3  # designs with the peak factor the phases reach; the best is kept
_PEAK_FACTOR_SLACK = 0.02  # a peak factor this close to the one assumed ends the rounds
_UNEXCITED = 1e-12  # relative information (of the best excited parameter's) that is round-off
_SUPPORT = 1e-3  # share of the duration below which the rounding ignores a candidate


@dataclasses.dataclass(frozen=True)
class DesignProblem:
    """What an input design needs: the identification model at its prior, the flight and the limits.

    Attributes
    ----------
    spec, theta : the identification model and its prior parameter values (``spec`` order).
    aircraft, trim : mass, inertia, geometry and the trimmed flight (of the truth) to design at.
    channels : the control channels the design may use (``de``, ``da``, ``dr``).
    amplitude : channel -> largest deflection from trim, rad.
    duration : length of the maneuver (the record), s.
    dt : sample interval of the record, s.
    noise : output -> noise standard deviation per sample (SI units), for every output.
    excursion : output -> largest response from trim (rad, rad/s, m/s^2); any output of the
        linearised model (:data:`sid.dynamics.LINEAR_MEASUREMENTS` or an integrated state).
    parameters : the parameters to design for; default every term of degree one. A linearisation
        sees neither the constants (their information comes from the trim, not the maneuver) nor
        the terms of degree two or more: expanded about the reference (the trim), they are second
        order in the deviations from it (the seed's Eq. (1); large-amplitude flight identifies them).
    prior : information already held about ``parameters`` (``(q, q)``), e.g. from earlier flights.
    outputs : the outputs the likelihood fits; default ``spec.outputs``.
    """

    spec: ModelSpec
    theta: np.ndarray
    aircraft: Aircraft
    trim: TrimPoint
    channels: tuple[str, ...]
    amplitude: Mapping[str, float]
    duration: float
    dt: float = 0.02
    noise: Mapping[str, float] = dataclasses.field(default_factory=lambda: dict(DEFAULT_NOISE))
    excursion: Mapping[str, float] = dataclasses.field(default_factory=dict)
    parameters: tuple[str, ...] | None = None
    prior: np.ndarray | None = None
    outputs: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        theta = np.asarray(self.theta, dtype=float)
        names = self.spec.parameter_names
        if theta.shape != (len(names),):
            raise ConfigError(f"the prior has {theta.size} values for the {len(names)} parameters of {self.spec.name}")
        if self.parameters is None:
            parameters = tuple(e.name for e in self.spec.parameters if e.term.degree == 1)
        else:
            parameters = tuple(self.parameters)
        unknown = [p for p in parameters if p not in names]
        if unknown:
            raise ConfigError(f"parameter(s) {', '.join(unknown)} are not in the model {self.spec.name} ({', '.join(names)})")
        outputs = tuple(self.spec.outputs if self.outputs is None else self.outputs)
        for channel in self.channels:
            if channel not in ("de", "da", "dr"):
                raise ConfigError(f"unknown design channel '{channel}' (channels: de, da, dr)")
            if not self.amplitude.get(channel, 0.0) > 0.0:
                raise ConfigError(f"channel {channel}: the amplitude limit must be a positive deflection (rad), "
                                  f"got {self.amplitude.get(channel)!r}")
        for output, limit in self.excursion.items():
            if not limit > 0.0:
                raise ConfigError(f"excursion limit of {output} must be positive, got {limit!r}")
        for output in outputs:
            if not self.noise.get(output, 0.0) > 0.0:
                raise ConfigError(f"output {output} needs a positive noise standard deviation for its information")
        if not self.duration > 0.0 or not 0.0 < self.dt < self.duration:
            raise ConfigError(f"the maneuver needs 0 < dt < duration, got dt {self.dt!r} s and duration {self.duration!r} s")
        prior = np.zeros((len(parameters),) * 2) if self.prior is None else np.asarray(self.prior, dtype=float)
        if prior.shape != (len(parameters),) * 2:
            raise ConfigError(f"the prior information must be {len(parameters)} x {len(parameters)}, got {prior.shape}")
        object.__setattr__(self, "theta", theta)
        object.__setattr__(self, "parameters", parameters)
        object.__setattr__(self, "outputs", outputs)
        object.__setattr__(self, "prior", prior)

    @functools.cached_property
    def linear(self) -> PerturbedLinearization:
        """The linearisations behind every prediction: outputs first, then further excursion outputs."""
        extra = tuple(y for y in self.excursion if y not in self.outputs)
        return linearize_perturbed(self.spec, self.theta, self.aircraft, self.trim, self.outputs + extra,
                                   self.channels, parameters=self.parameters)

    @property
    def values(self) -> np.ndarray:
        """Prior values of :attr:`parameters`."""
        names = self.spec.parameter_names
        return self.theta[[names.index(p) for p in self.parameters]]

    @property
    def variances(self) -> np.ndarray:
        return np.array([self.noise[y] for y in self.outputs]) ** 2

    def excursion_index(self) -> list[int]:
        return [self.linear.outputs.index(y) for y in self.excursion]


# --- predicted information -------------------------------------------------------------------


def multisine_information(problem: DesignProblem, period: float, harmonics: Mapping[str, Sequence[int]],
                          amplitudes: Mapping[str, Sequence[float]]) -> np.ndarray:
    """Predicted information (prior included) of multisines of ``period`` (s) in periodic steady state.

    ``harmonics[c]`` are the indices ``k`` (``f = k / period`` Hz) on channel ``c`` and
    ``amplitudes[c]`` their amplitudes (rad); channels must share no harmonic. The record is
    ``problem.duration`` s at ``problem.dt`` (see the module docstring for the constant).
    """
    M = problem.prior.copy()
    for channel, k in harmonics.items():
        freqs = np.asarray(k, dtype=float) / period
        power = np.asarray(amplitudes[channel], dtype=float) ** 2 / 2.0
        M += np.einsum("k,kpq->pq", power, _harmonic_information(problem, freqs)[:, problem.channels.index(channel)])
    return M


def _harmonic_information(problem: DesignProblem, freqs_hz: np.ndarray) -> np.ndarray:
    """``(T/dt) Re(S^H R^-1 S)`` per unit power at each frequency and channel: ``(n_freq, n_channels, q, q)``."""
    S = problem.linear.sensitivities(freqs_hz)[:, : len(problem.outputs)]
    weighted = np.einsum("kicp,i,kicq->kcpq", np.conj(S), 1.0 / problem.variances, S).real
    return weighted * (problem.duration / problem.dt)


def record_information(problem: DesignProblem, maneuver: Maneuver) -> np.ndarray:
    """Information (prior included) of ``maneuver`` flown from trim on the linearised model.

    Simulated at ``problem.dt`` over the maneuver's duration with zero-order hold: transients from
    rest and responses cut off at the record's end included.
    """
    _, ds = _fly(problem, maneuver)
    return problem.prior + fisher_information(ds[:, : len(problem.outputs)], problem.variances)


def record_peaks(problem: DesignProblem, maneuver: Maneuver) -> dict[str, float]:
    """Largest response from trim of each excursion output when ``maneuver`` is flown on the linear model."""
    y, _ = _fly(problem, maneuver)
    return {name: float(np.max(np.abs(y[:, i]))) for name, i in zip(problem.excursion, problem.excursion_index())}


def _fly(problem: DesignProblem, maneuver: Maneuver) -> tuple[np.ndarray, np.ndarray]:
    samples = maneuver.sample(1.0 / problem.dt)
    u = np.stack([getattr(samples, c) for c in problem.channels], axis=-1)
    return problem.linear.simulate(u, problem.dt)


# --- the convex allocation -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class _Allocation:
    weights: np.ndarray
    usage: dict[str, float]
    binding: tuple[str, ...]
    program: cp.Problem


def _allocate(
    problem: DesignProblem,
    candidates: np.ndarray,
    limits: Mapping[str, np.ndarray],
    criterion: str,
    targets: Sequence[str] | None,
) -> _Allocation:
    """Weights ``v >= 0`` of ``candidates`` (``(n, q, q)`` information at weight 1) under ``limits``.

    ``limits`` maps a constraint's name to its row ``g`` (``g @ v <= 1``). The problem is solved
    in the coordinates ``D M D`` with ``D = diag(M_all)^-1/2`` (``M_all`` the prior plus every
    candidate at weight 1), which leaves the D-optimum unchanged and keeps the solver's numbers near
    one.
    """
    if criterion not in CRITERIA:
        raise ConfigError(f"unknown design criterion '{criterion}' (criteria: {', '.join(CRITERIA)})")
    names = problem.parameters
    total = problem.prior + candidates.sum(axis=0)
    # information on each parameter alone, relative to its size: 1 / (relative bound)^2
    alone = np.diag(total) * np.maximum(np.abs(problem.values), 0.01) ** 2
    unexcited = [names[i] for i in np.flatnonzero(alone <= _UNEXCITED * alone.max())]
    if unexcited:
        raise ConfigError(
            f"no candidate input on {', '.join(problem.channels)} excites {', '.join(unexcited)}; add a channel "
            "that moves it, an output that sees it, or prior information"
        )
    weak = Information.from_matrix(total, names).unidentifiable()
    if weak:
        raise ConfigError(
            f"no input on {', '.join(problem.channels)} can separate {weak[0].describe()}; add a channel, an "
            "output or prior information"
        )
    scale = 1.0 / np.sqrt(np.diag(total))
    outer = np.outer(scale, scale)
    q, n = len(names), len(candidates)
    v = cp.Variable(n, nonneg=True)
    flat = (candidates * outer).reshape(n, q * q)
    M = problem.prior * outer + cp.reshape(flat.T @ v, (q, q), order="C")
    M = (M + M.T) / 2.0
    rows = np.array([limits[name] for name in limits])
    constraints = [rows @ v <= 1.0]
    if criterion == "D":
        objective = cp.Maximize(cp.log_det(M))
    else:
        index = _target_index(problem, targets)
        values = problem.values
        # Schur complement: [[M, I_t], [I_t^T, Z]] >= 0 (I_t the targets' columns of the identity)
        # gives Z >= the targets' block of (DMD)^-1, variances near 1 in the scaled coordinates; the
        # relative variance is [M^-1]_ii / theta_i^2 = (D_ii / theta_i)^2 Z_ii.
        selection = np.eye(q)[:, index]
        weight = (scale[index] / values[index]) ** 2
        weight /= weight.max()
        Z = cp.Variable((len(index), len(index)), symmetric=True)
        constraints.append(cp.bmat([[M, selection], [selection.T, Z]]) >> 0)
        relative = cp.multiply(weight, cp.diag(Z))
        objective = cp.Minimize(cp.sum(relative) if criterion == "A" else cp.max(relative))
    design = cp.Problem(objective, constraints)
    assert design.is_dcp(), "the design problem must follow the DCP rules"
    status = "not solved"
    for solver in _SOLVERS:
        try:
            design.solve(solver=solver)
        except cp.SolverError:
            continue
        status = design.status
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            break
    else:
        raise ConfigError(
            f"the {criterion}-optimal input design found no solution ({status}) under the constraints "
            f"{', '.join(limits)}; relax the tightest of them"
        )
    weights = np.maximum(np.asarray(v.value, dtype=float), 0.0)
    usage = {name: float(row @ weights) for name, row in zip(limits, rows)}
    binding = tuple(name for name, used in usage.items() if used >= 1.0 - _BINDING)
    return _Allocation(weights, usage, binding, design)


def _target_index(problem: DesignProblem, targets: Sequence[str] | None) -> list[int]:
    names = problem.parameters
    chosen = list(names) if targets is None else list(targets)
    unknown = [t for t in chosen if t not in names]
    if unknown:
        raise ConfigError(f"target(s) {', '.join(unknown)} are not among the design's parameters ({', '.join(names)})")
    index = [names.index(t) for t in chosen]
    zero = [t for t, i in zip(chosen, index) if problem.values[i] == 0.0]
    if zero:
        raise ConfigError(f"target(s) {', '.join(zero)} have the prior value 0, so their relative variance is undefined")
    return index


def _score(problem: DesignProblem, M: np.ndarray, criterion: str, index: list[int]) -> np.ndarray:
    """The criterion of information matrices ``M`` (``(..., q, q)``) as a number to maximise."""
    if criterion == "D":
        return np.linalg.slogdet(M)[1]
    relative = np.diagonal(np.linalg.inv(M), axis1=-2, axis2=-1)[..., index] / problem.values[index] ** 2
    return -(relative.sum(axis=-1) if criterion == "A" else relative.max(axis=-1))


# --- multisine form --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class MultisineDesign:
    """An optimal multisine: per channel harmonics of ``1/period`` and their amplitudes.

    Attributes
    ----------
    period : T, s (one period fills the maneuver).
    harmonics : channel -> harmonic indices ``k`` (``f = k / T`` Hz), disjoint across channels.
    amplitudes : channel -> amplitude of each harmonic, rad.
    parameters : the parameters designed for.
    information : predicted Fisher information (prior included), periodic steady state.
    crb : predicted Cramér-Rao bounds of ``parameters`` (their units).
    binding : names of the constraints at their limit (``amplitude da``, ``excursion beta``).
    criterion : the criterion optimised.
    amplitude_limits : channel -> largest deflection (rad), which :meth:`maneuver` keeps.
    program : the solved cvxpy problem (the final assignment's), for its duals and checks.
    """

    period: float
    harmonics: Mapping[str, tuple[int, ...]]
    amplitudes: Mapping[str, tuple[float, ...]]
    parameters: tuple[str, ...]
    information: np.ndarray
    crb: np.ndarray
    binding: tuple[str, ...]
    criterion: str
    amplitude_limits: Mapping[str, float]
    program: cp.Problem = dataclasses.field(repr=False, compare=False)

    def frequencies_hz(self, channel: str) -> np.ndarray:
        return np.asarray(self.harmonics[channel], dtype=float) / self.period

    def log_det(self) -> float:
        return float(np.linalg.slogdet(self.information)[1])

    def maneuver(self, *, seed: int = 0, name: str = "optimal multisine") -> Maneuver:
        """The design as a :class:`~maneuvers.Maneuver`: phases for a low peak factor, starting at zero.

        Phases come from :func:`maneuvers.design_multisines` (optimised, deterministic for ``seed``).
        Where the achieved peak factor exceeds the design's, so that a channel would pass its
        amplitude limit, that channel is scaled down to the limit (losing power as the square of the
        ratio). :func:`design_multisine` has already scaled the design for ``seed=0``'s phases, so only
        another seed can lose power the design's ``information`` does not show.
        """
        channels = {}
        for channel, (signal, peak) in _phased(self.period, self.harmonics, self.amplitudes, seed).items():
            limit = self.amplitude_limits[channel]
            if peak > limit:
                signal = dataclasses.replace(signal, amplitudes=tuple(a * limit / peak for a in signal.amplitudes))
            channels[channel] = [(0.0, signal)]
        return Maneuver(channels=channels, duration=self.period, name=name)


def design_multisine(
    problem: DesignProblem,
    band_hz: tuple[float, float],
    *,
    criterion: str = "D",
    targets: Sequence[str] | None = None,
    rpf: float = 1.1,
    response_rpf: float = 1.5,
    assignment: str = "interleave",
) -> MultisineDesign:
    """The optimal powers of the harmonics of ``1/duration`` in ``band_hz`` (Hz) on the problem's channels.

    Parameters
    ----------
    criterion : one of :data:`CRITERIA`; ``targets`` names the parameters of ``A`` and ``worst``
        (default all of the design's).
    rpf : design peak factor of the inputs, ``max |u| / (sqrt(2) rms)``: the power budget of channel
        ``c`` is ``(A_c / rpf)^2 / 2`` rad^2. Where the phases reach another one on the
        harmonics the solution keeps, the design is solved again with the one reached (up to
        :data:`PEAK_FACTOR_ROUNDS` rounds); a channel whose phases overshoot its limit is scaled down
        to it, and the round whose scaled design scores best is returned, its information that of
        the maneuver :meth:`MultisineDesign.maneuver` gives.
    response_rpf : peak factor assumed of the responses: the excursion limit ``L`` of an output
        bounds its response power by ``(L / response_rpf)^2 / 2``.
    assignment : how harmonics go to channels, each to one. ``interleave``: harmonic ``k`` to
        channel ``k mod n_channels`` (:func:`maneuvers.interleave`), fixed before solving.
        ``solver``: solve with every channel on every harmonic, give each harmonic to the channel
        that used the larger share of its budget there (the other channel moving to the nearest
        free harmonic, :func:`_assign`), and solve again on that assignment. On the table aircraft's
        lateral case (20 s, 7 harmonics in the band) interleaving reaches ``log det`` 242.0 and
        the solver's assignment 237.0: its channels keep fewer, less even sines, whose peak factors
        (1.49 and 1.32) cost power.

    Harmonics at or above the Nyquist frequency ``1/(2 dt)`` are left out; so are harmonics whose
    optimal power is below 1e-3 of the channel's largest (the bounds barely notice).
    """
    if assignment not in ASSIGNMENTS:
        raise ConfigError(f"unknown harmonic assignment '{assignment}' (assignments: {', '.join(ASSIGNMENTS)})")
    if not rpf >= 1.0 or not response_rpf >= 1.0:
        raise ConfigError(f"peak factors must be at least 1 (a single sine), got rpf {rpf!r} and response_rpf {response_rpf!r}")
    T = problem.duration
    try:
        k = band_harmonics(T, band_hz[0], min(band_hz[1], (1.0 - 1e-9) / (2.0 * problem.dt)))
    except ManeuverError as err:
        raise ConfigError(f"channels {', '.join(problem.channels)}: {err}") from None
    n_ch = len(problem.channels)
    info = _harmonic_information(problem, k / T)  # (n_k, n_ch, q, q) per unit power
    gain = np.abs(problem.linear.response(k / T)[:, problem.excursion_index()]) ** 2  # (n_k, n_exc, n_ch)
    limit = np.array([problem.amplitude[c] for c in problem.channels])

    def solve(allowed: np.ndarray, budget: np.ndarray) -> tuple[np.ndarray, _Allocation]:
        pairs = np.argwhere(allowed)  # (n, 2): harmonic index, channel index
        power = budget[pairs[:, 1]]
        limits = {f"amplitude {c}": (pairs[:, 1] == j).astype(float) for j, c in enumerate(problem.channels)}
        for i, (output, limit) in enumerate(problem.excursion.items()):
            limits[f"excursion {output}"] = power * gain[pairs[:, 0], i, pairs[:, 1]] / ((limit / response_rpf) ** 2 / 2.0)
        allocation = _allocate(problem, info[pairs[:, 0], pairs[:, 1]] * power[:, None, None], limits, criterion, targets)
        return pairs, allocation

    if assignment == "interleave":
        try:
            sets = interleave(k, n_ch)
        except ManeuverError as err:
            raise ConfigError(f"channels {', '.join(problem.channels)}: {err}") from None
        allowed = np.stack([np.isin(k, s) for s in sets], axis=1)
    else:
        pairs, relaxed = solve(np.ones((len(k), n_ch), dtype=bool), (limit / rpf) ** 2 / 2.0)
        share = np.zeros((len(k), n_ch))
        share[pairs[:, 0], pairs[:, 1]] = relaxed.weights
        allowed = _assign(share)
    # The budget assumes a peak factor that the phases may not reach on the harmonics the solver
    # keeps (an optimum is often sparse, and two or three sines cannot reach 1.1): such a channel is
    # scaled down to its limit and loses power. The design is solved again with the peak factors
    # reached, and of the rounds the one whose maneuver, so scaled, scores best is kept.
    index = _target_index(problem, targets) if criterion != "D" else []
    peak_factor = np.full(n_ch, float(rpf))
    best = None
    for _ in range(PEAK_FACTOR_ROUNDS):
        pairs, allocation = solve(allowed, (limit / peak_factor) ** 2 / 2.0)
        power = allocation.weights * ((limit / peak_factor) ** 2 / 2.0)[pairs[:, 1]]
        harmonics, amplitudes = {}, {}
        for j, channel in enumerate(problem.channels):
            mine = pairs[:, 1] == j
            if not np.any(power[mine] > 0.0):
                continue
            keep = mine & (power >= _NEGLIGIBLE * power[mine].max())
            harmonics[channel] = tuple(int(i) for i in k[pairs[keep, 0]])
            amplitudes[channel] = tuple(float(a) for a in np.sqrt(2.0 * power[keep]))
        reached = peak_factor.copy()
        for channel, (_, peak) in _phased(T, harmonics, amplitudes).items():
            j = problem.channels.index(channel)
            reached[j] = peak / np.sqrt(np.sum(np.square(amplitudes[channel])))  # max |u| / (sqrt(2) rms)
            shrink = min(1.0, limit[j] / peak)
            amplitudes[channel] = tuple(a * shrink for a in amplitudes[channel])
        M = multisine_information(problem, T, harmonics, amplitudes)
        score = float(_score(problem, M, criterion, index))
        if best is None or score > best[0]:
            best = (score, harmonics, amplitudes, M, allocation)
        if np.all(np.abs(reached / peak_factor - 1.0) <= _PEAK_FACTOR_SLACK):
            break
        peak_factor = np.maximum(reached, 1.0)
    _, harmonics, amplitudes, M, allocation = best
    return MultisineDesign(
        period=T, harmonics=harmonics, amplitudes=amplitudes, parameters=problem.parameters, information=M,
        crb=Information.from_matrix(M, problem.parameters).crb, binding=allocation.binding, criterion=criterion,
        amplitude_limits={c: problem.amplitude[c] for c in harmonics}, program=allocation.program,
    )


def _phased(period: float, harmonics: Mapping[str, tuple[int, ...]], amplitudes: Mapping[str, tuple[float, ...]],
            seed: int = 0) -> dict[str, tuple[Multisine, float]]:
    """Per channel the multisine with phases for a low peak factor (:func:`maneuvers.design_multisines`,
    deterministic for ``seed``) and its largest ``|u|`` (rad, :func:`_peak`)."""
    rng = np.random.default_rng(seed)
    out = {}
    for channel, k in harmonics.items():
        (signal,) = design_multisines(period, k, amplitudes[channel], seed=rng)
        out[channel] = (signal, _peak(signal))
    return out


def _peak(signal: Multisine) -> float:
    """Largest ``|u|`` (rad) of a multisine: the best of a grid, polished by a bounded 1-D search."""
    t = np.linspace(0.0, signal.duration, 64 * max(signal.harmonics) * signal.periods + 1)
    x = np.abs(signal.sample(t))
    i = int(np.argmax(x))
    polish = minimize_scalar(lambda s: -abs(float(signal.sample(s))), method="bounded",
                             bounds=(t[max(i - 1, 0)], t[min(i + 1, len(t) - 1)]), options={"xatol": 1e-12})
    return max(float(x[i]), -float(polish.fun))


def _assign(share: np.ndarray) -> np.ndarray:
    """Each harmonic to one channel, from the relaxed shares ``(n_k, n_channels)`` of the channels' budgets.

    Wishes are served largest first: a channel gets the harmonic it wants if that is free, else the
    nearest free one (the relaxation let two channels share a frequency; the neighbour carries
    nearly the same information). Harmonics nobody wants are dealt out in turn, as by
    :func:`maneuvers.interleave`.
    """
    n_k, n_ch = share.shape
    owner = np.full(n_k, -1)
    for flat in np.argsort(-share, axis=None, kind="stable"):
        i, c = divmod(int(flat), n_ch)
        if share[i, c] <= 0.0 or owner[i] == c:
            continue
        free = np.flatnonzero(owner < 0)
        if free.size == 0:
            break
        owner[free[np.argmin(np.abs(free - i))]] = c
    idle = np.flatnonzero(owner < 0)
    owner[idle] = np.arange(idle.size) % n_ch
    return owner[:, None] == np.arange(n_ch)[None, :]


# --- classical form --------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A candidate signal of the classical form.

    Attributes
    ----------
    channel : ``de``, ``da`` or ``dr``.
    kind : a key of :data:`KIND_FACTORS`.
    width_s : the doublet's pulse width, the 3-2-1-1's unit step, the pulse's width (s).
    signal : the signal at the largest amplitude its channel's amplitude and excursion limits allow.
    slot_s : the time it takes in a schedule: its duration and the settling time after it, s.
    limited_by : the limit that set its amplitude (``amplitude dr``, ``excursion beta``).
    """

    channel: str
    kind: str
    width_s: float
    signal: Signal
    slot_s: float
    limited_by: str


@dataclasses.dataclass(frozen=True)
class ClassicalDesign:
    """A schedule of classical signals in sequence, chosen by the relaxed D-/A-optimal weights.

    Attributes
    ----------
    schedule : ``(start_s, channel, signal)`` in time order; each signal has its slot to itself.
    duration : the maneuver's length, s.
    candidates : every candidate considered, and ``plays`` their relaxed optimal number of plays.
    parameters : the parameters designed for.
    information : Fisher information of the schedule flown on the linear model (prior included).
    crb : Cramér-Rao bounds from ``information``.
    binding : constraints at their limit: ``duration`` for the relaxed problem, the limits that
        set the scheduled signals' amplitudes, and ``excursion y (schedule)`` where the responses of
        successive signals overlapped beyond a limit and the whole schedule was scaled down to it.
    criterion : the criterion optimised.
    program : the solved relaxed cvxpy problem.
    """

    schedule: tuple[tuple[float, str, Signal], ...]
    duration: float
    candidates: tuple[Candidate, ...]
    plays: np.ndarray
    parameters: tuple[str, ...]
    information: np.ndarray
    crb: np.ndarray
    binding: tuple[str, ...]
    criterion: str
    program: cp.Problem = dataclasses.field(repr=False, compare=False)

    def log_det(self) -> float:
        return float(np.linalg.slogdet(self.information)[1])

    def maneuver(self, name: str = "optimal classical inputs") -> Maneuver:
        return _scheduled(self.schedule, self.duration, name)


def design_classical(
    problem: DesignProblem,
    band_hz: tuple[float, float],
    *,
    kinds: Sequence[str] = ("doublet", "3211", "pulse"),
    n_widths: int = 8,
    settle: float = 2.0,
    criterion: str = "D",
    targets: Sequence[str] | None = None,
) -> ClassicalDesign:
    """Choose and weigh doublets, 3-2-1-1s and pulses on the problem's channels; round to a schedule.

    Candidates: for each channel and kind, ``n_widths`` widths ``KIND_FACTORS[kind] / w`` for ``w``
    spaced geometrically over ``band_hz`` (as rad/s), each at the largest amplitude that keeps its
    channel's amplitude limit and every excursion limit (peaks of its simulated linear response
    over its slot). A candidate's information ``M_j`` is that of one play, its response over its
    slot (duration plus ``settle`` s) simulated on the linearised sensitivities.

    Relaxation: weights ``v_j >= 0``, the fractions of the maneuver's duration ``T`` given to each
    candidate, ``sum v_j <= 1`` (``duration``), information ``M = M_prior + sum_j v_j (T / slot_j) M_j``:
    linear in ``v``, so the criterion is convex. Rounding to a schedule in sequence (:func:`_round`):
    a greedy fill from the relaxed support, then Fedorov exchanges. Where the schedule's responses,
    overlapping from one signal to the next, pass an excursion limit, the whole schedule is scaled
    down to meet it. Its information is that of the whole maneuver flown on the linear model
    (:func:`record_information`), overlapping tails included.
    """
    unknown = [kind for kind in kinds if kind not in KIND_FACTORS]
    if unknown:
        raise ConfigError(f"unknown candidate kind(s) {', '.join(unknown)} (kinds: {', '.join(KIND_FACTORS)})")
    T, dt = problem.duration, problem.dt
    omega = 2.0 * np.pi * np.geomspace(band_hz[0], band_hz[1], n_widths)
    shapes = [(c, kind, KIND_FACTORS[kind] / w) for c in problem.channels for kind in kinds for w in omega]
    slots = np.array([_signal(kind, width).duration + settle for _, kind, width in shapes])
    if not np.any(slots <= T):
        raise ConfigError(f"duration: no candidate signal with its {settle} s to settle fits the maneuver's "
                          f"{T} s; lengthen the maneuver or narrow the band to higher frequencies")
    shapes = [s for s, slot in zip(shapes, slots) if slot <= T]
    slots = slots[slots <= T]
    t = np.arange(int(np.ceil(slots.max() / dt))) * dt
    u = np.zeros((len(shapes), len(t), len(problem.channels)))
    for j, (channel, kind, width) in enumerate(shapes):
        u[j, :, problem.channels.index(channel)] = _signal(kind, width).sample(t)
    y, ds = problem.linear.simulate(u, dt)
    inside = t[None, :] < slots[:, None]  # (n, n_t): each candidate seen over its own slot
    ds = ds[..., : len(problem.outputs), :] * inside[:, :, None, None]
    unit = np.einsum("jtip,i,jtiq->jpq", ds, 1.0 / problem.variances, ds)
    candidates = tuple(_candidate(problem, shape, slot, y[j, inside[j]]) for j, (shape, slot) in enumerate(zip(shapes, slots)))
    per_play = unit * np.array([c.signal.amplitude for c in candidates])[:, None, None] ** 2
    allocation = _allocate(problem, per_play * (T / slots)[:, None, None], {"duration": np.ones(len(slots))},
                           criterion, targets)
    index = _target_index(problem, targets) if criterion != "D" else []
    relaxed = np.einsum("j,jpq->pq", allocation.weights * T / slots, per_play)
    picks = _round(problem, per_play, slots, T, allocation.weights >= _SUPPORT, criterion, index,
                   problem.prior + _SUPPORT * relaxed)
    schedule = [(float(np.sum(slots[picks[:i]])), candidates[j].channel, candidates[j].signal) for i, j in enumerate(picks)]
    binding = allocation.binding + tuple(sorted({candidates[j].limited_by for j in picks}))
    # Responses still ringing when the next signal starts add up: scale the schedule to its limits.
    peaks = record_peaks(problem, _scheduled(schedule, T))
    excess = {output: peaks[output] / problem.excursion[output] for output in peaks}
    if excess and max(excess.values()) > 1.0:
        worst = max(excess, key=excess.get)
        schedule = [(start, channel, dataclasses.replace(signal, amplitude=signal.amplitude / excess[worst]))
                    for start, channel, signal in schedule]
        binding += (f"excursion {worst} (schedule)",)
    M = record_information(problem, _scheduled(schedule, T))
    return ClassicalDesign(
        schedule=tuple(schedule), duration=T, candidates=candidates, plays=allocation.weights * T / slots,
        parameters=problem.parameters, information=M, crb=Information.from_matrix(M, problem.parameters).crb,
        binding=binding, criterion=criterion, program=allocation.program,
    )


def _candidate(problem: DesignProblem, shape: tuple[str, str, float], slot: float, response: np.ndarray) -> Candidate:
    """A candidate at the largest amplitude its limits allow, from its unit-amplitude ``response`` (``(n_t, n_y)``)."""
    channel, kind, width = shape
    allowed = {f"amplitude {channel}": problem.amplitude[channel]}
    for output, i in zip(problem.excursion, problem.excursion_index()):
        peak = np.max(np.abs(response[:, i]))
        if peak > 0.0:
            allowed[f"excursion {output}"] = problem.excursion[output] / peak
    limit = min(allowed, key=allowed.get)
    return Candidate(channel, kind, float(width), _signal(kind, width, allowed[limit]), float(slot), limit)


def _signal(kind: str, width: float, amplitude: float = 1.0) -> Signal:
    if kind == "doublet":
        return Doublet(amplitude, width)
    if kind == "3211":
        return Multistep(amplitude, width, (3, 2, 1, 1))
    return Pulse(amplitude, width)


def _round(problem: DesignProblem, per_play: np.ndarray, slots: np.ndarray, duration: float, support: np.ndarray,
           criterion: str, index: list[int], base: np.ndarray) -> list[int]:
    """Candidates to play in sequence within ``duration``: greedy fill, then Fedorov exchanges.

    Greedy: the candidate with the largest gain in the criterion per second of its slot that still
    fits, from the relaxed ``support`` first and then from all. Exchange: replace one scheduled
    signal by the candidate that improves the criterion most and still fits, until none does.
    Information adds over plays (tails are not shared); ``base`` (the prior plus a little of the
    relaxed optimum) keeps the criterion of a schedule that alone is singular finite, for ranking.
    """
    def value(chosen: list[int]) -> float:
        return float(_score(problem, base + per_play[chosen].sum(axis=0), criterion, index))

    picks: list[int] = []
    for pool in (support, np.ones_like(support)):
        while np.any(fits := pool & (slots <= duration - slots[picks].sum() + 1e-9)):
            M = base + per_play[picks].sum(axis=0)
            gain = (_score(problem, M + per_play, criterion, index) - _score(problem, M, criterion, index)) / slots
            picks.append(int(np.argmax(np.where(fits, gain, -np.inf))))
    best = value(picks)
    for _ in range(4 * len(slots)):
        trials = [(value(picks[:i] + [j] + picks[i + 1:]), i, j) for i in range(len(picks)) for j in range(len(slots))
                  if j != picks[i] and slots[picks].sum() - slots[picks[i]] + slots[j] <= duration + 1e-9]
        if not trials or max(trials)[0] <= best + 1e-9:
            break
        best, i, j = max(trials)
        picks[i] = j
    return picks


def _scheduled(schedule: Sequence[tuple[float, str, Signal]], duration: float, name: str = "") -> Maneuver:
    channels: dict[str, list[tuple[float, Signal]]] = {}
    for start, channel, signal in schedule:
        channels.setdefault(channel, []).append((start, signal))
    return Maneuver(channels=channels, duration=duration, name=name)
