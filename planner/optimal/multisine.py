"""The multisine form of input design: optimal powers of the harmonics of ``1/duration`` in a band,
each harmonic on one channel, phased for a low peak factor."""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

import cvxpy as cp
import numpy as np
from scipy.optimize import minimize_scalar

from maneuvers import Maneuver, ManeuverError, Multisine, band_harmonics, design_multisines, interleave
from planner.optimal.allocation import Allocation, allocate, score, target_index
from planner.optimal.problem import DesignProblem, harmonic_information, multisine_information
from sid.display import Summarised, json_number
from sid.errors import ConfigError
from sid.estimation.information import Information

ASSIGNMENTS: tuple[str, ...] = ("solver", "interleave")

_NEGLIGIBLE = 1e-3  # power (of the channel's largest) below which a harmonic is left out
PEAK_FACTOR_ROUNDS = 3  # designs with the peak factor the phases reach; the best is kept
_PEAK_FACTOR_SLACK = 0.02  # a peak factor this close to the one assumed ends the rounds


@dataclasses.dataclass(frozen=True, repr=False)
class MultisineDesign(Summarised):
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

    def to_json(self) -> dict[str, Any]:
        """The design as plain data: harmonics (Hz), amplitudes (rad), predicted bounds, binding limits."""
        return {"criterion": self.criterion, "period": self.period, "log_det": self.log_det(),
                "channels": {c: {"harmonics": list(k), "frequencies_hz": self.frequencies_hz(c).tolist(),
                                 "amplitudes": list(self.amplitudes[c])} for c, k in self.harmonics.items()},
                "crb": dict(zip(self.parameters, map(json_number, self.crb))), "binding": list(self.binding)}

    def summary(self) -> str:
        lines = [f"{self.criterion}-optimal multisine of {self.period:g} s, log det M = {self.log_det():.4g}; "
                 f"binding: {', '.join(self.binding) or 'none'}"]
        for c in self.harmonics:
            f = self.frequencies_hz(c)
            lines.append(f"  {c}: {len(f)} harmonics, {f.min():.3g}-{f.max():.3g} Hz, "
                         f"amplitudes {', '.join(f'{a:.3g}' for a in self.amplitudes[c])} rad")
        lines += [f"  CRB {n}: {b:.3g}" for n, b in zip(self.parameters, self.crb)]
        return "\n".join(lines)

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
    try:
        k = band_harmonics(problem.duration, band_hz[0], min(band_hz[1], (1.0 - 1e-9) / (2.0 * problem.dt)))
    except ManeuverError as err:
        raise ConfigError(f"channels {', '.join(problem.channels)}: {err}") from None
    program = _HarmonicProgram(problem, k, criterion, targets, response_rpf)
    if assignment == "interleave":
        try:
            sets = interleave(k, len(problem.channels))
        except ManeuverError as err:
            raise ConfigError(f"channels {', '.join(problem.channels)}: {err}") from None
        allowed = np.stack([np.isin(k, s) for s in sets], axis=1)
    else:
        pairs, relaxed = program.solve(np.ones((len(k), len(problem.channels)), dtype=bool),
                                       (program.limit / rpf) ** 2 / 2.0)
        share = np.zeros((len(k), len(problem.channels)))
        share[pairs[:, 0], pairs[:, 1]] = relaxed.weights
        allowed = _assign(share)
    harmonics, amplitudes, M, allocation = _peak_factor_rounds(program, allowed, rpf)
    return MultisineDesign(
        period=problem.duration, harmonics=harmonics, amplitudes=amplitudes, parameters=problem.parameters,
        information=M, crb=Information.from_matrix(M, problem.parameters).crb, binding=allocation.binding,
        criterion=criterion, amplitude_limits={c: problem.amplitude[c] for c in harmonics}, program=allocation.program,
    )


@dataclasses.dataclass(frozen=True)
class _HarmonicProgram:
    """The allocation over harmonics ``k`` of ``1/duration``: their information per unit power, the
    excursion outputs' gains and the channels' amplitude limits (rad)."""

    problem: DesignProblem
    k: np.ndarray
    criterion: str
    targets: Sequence[str] | None
    response_rpf: float
    info: np.ndarray = dataclasses.field(init=False, repr=False)  # (n_k, n_ch, q, q) per unit power
    gain: np.ndarray = dataclasses.field(init=False, repr=False)  # (n_k, n_exc, n_ch) |G|^2
    limit: np.ndarray = dataclasses.field(init=False, repr=False)  # (n_ch,) rad

    def __post_init__(self) -> None:
        problem, freqs = self.problem, self.k / self.problem.duration
        object.__setattr__(self, "info", harmonic_information(problem, freqs))
        object.__setattr__(self, "gain", np.abs(problem.linear.response(freqs)[:, problem.excursion_index()]) ** 2)
        object.__setattr__(self, "limit", np.array([problem.amplitude[c] for c in problem.channels]))

    def solve(self, allowed: np.ndarray, budget: np.ndarray) -> tuple[np.ndarray, Allocation]:
        """The optimal shares of ``budget`` (rad^2 per channel) on the ``allowed`` (harmonic, channel)
        pairs: the pairs ``(n, 2)`` (harmonic index, channel index) and their allocation."""
        problem = self.problem
        pairs = np.argwhere(allowed)
        power = budget[pairs[:, 1]]
        limits = {f"amplitude {c}": (pairs[:, 1] == j).astype(float) for j, c in enumerate(problem.channels)}
        for i, (output, limit) in enumerate(problem.excursion.items()):
            limits[f"excursion {output}"] = (power * self.gain[pairs[:, 0], i, pairs[:, 1]]
                                             / ((limit / self.response_rpf) ** 2 / 2.0))
        allocation = allocate(problem, self.info[pairs[:, 0], pairs[:, 1]] * power[:, None, None], limits,
                              self.criterion, self.targets)
        return pairs, allocation


def _peak_factor_rounds(program: _HarmonicProgram, allowed: np.ndarray, rpf: float):
    """Harmonics, amplitudes, information and allocation of the best of the peak-factor rounds.

    The budget assumes a peak factor that the phases may not reach on the harmonics the solver
    keeps (an optimum is often sparse, and two or three sines cannot reach 1.1): such a channel is
    scaled down to its limit and loses power. The design is solved again with the peak factors
    reached, and of the rounds the one whose maneuver, so scaled, scores best is kept.
    """
    problem, limit = program.problem, program.limit
    index = target_index(problem, program.targets) if program.criterion != "D" else []
    peak_factor = np.full(len(problem.channels), float(rpf))
    best = None
    for _ in range(PEAK_FACTOR_ROUNDS):
        budget = (limit / peak_factor) ** 2 / 2.0
        pairs, allocation = program.solve(allowed, budget)
        harmonics, amplitudes = _kept(problem, program.k, pairs, allocation.weights * budget[pairs[:, 1]])
        reached = peak_factor.copy()
        for channel, (_, peak) in _phased(problem.duration, harmonics, amplitudes).items():
            j = problem.channels.index(channel)
            reached[j] = peak / np.sqrt(np.sum(np.square(amplitudes[channel])))  # max |u| / (sqrt(2) rms)
            shrink = min(1.0, limit[j] / peak)
            amplitudes[channel] = tuple(a * shrink for a in amplitudes[channel])
        M = multisine_information(problem, problem.duration, harmonics, amplitudes)
        value = float(score(problem, M, program.criterion, index))
        if best is None or value > best[0]:
            best = (value, harmonics, amplitudes, M, allocation)
        if np.all(np.abs(reached / peak_factor - 1.0) <= _PEAK_FACTOR_SLACK):
            break
        peak_factor = np.maximum(reached, 1.0)
    return best[1:]


def _kept(problem: DesignProblem, k: np.ndarray, pairs: np.ndarray, power: np.ndarray):
    """Per channel the harmonics with a power not negligible beside its largest, and their amplitudes (rad)."""
    harmonics, amplitudes = {}, {}
    for j, channel in enumerate(problem.channels):
        mine = pairs[:, 1] == j
        if not np.any(power[mine] > 0.0):
            continue
        keep = mine & (power >= _NEGLIGIBLE * power[mine].max())
        harmonics[channel] = tuple(int(i) for i in k[pairs[keep, 0]])
        amplitudes[channel] = tuple(float(a) for a in np.sqrt(2.0 * power[keep]))
    return harmonics, amplitudes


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
