"""The input design problem: the identification model at its prior, the flight, the limits, and the
information an input is predicted to give on the model linearised at trim (see :mod:`planner.optimal`)."""
from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping, Sequence

import numpy as np

from maneuvers import Maneuver
from planner.linear import PerturbedLinearisation, linearise_perturbed
from planner.unknowns import Unknowns, unknowns
from sid.flight.aircraft import Aircraft
from sid.flight.condition import TrimPoint
from sid.errors import ConfigError
from sid.model.spec import ModelSpec
from sid.model.terms import AeroEffect
from sid.flight.sensors import DEFAULT_NOISE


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
        linearised model (:data:`sid.flight.dynamics.LINEAR_MEASUREMENTS` or an integrated state).
    parameters : the parameters to design for; default every term of degree one. A linearisation
        sees neither the constants (their information comes from the trim, not the maneuver) nor
        the terms of degree two or more: expanded about the reference (the trim), they are second
        order in the deviations from it (Hall, Gupta and Tyler's Eq. (1); large-amplitude flight identifies them).
        The fit estimates them all the same, and the initial states: the information of a record
        flown from rest (:func:`record_information`) counts them as :attr:`unknowns` and leaves
        them out of the bounds of ``parameters`` (the periodic steady state of the allocation,
        :func:`multisine_information`, does not: there they carry nothing).
    prior : information already held about ``parameters`` (``(q, q)``), e.g. from earlier flights.
    outputs : the outputs the likelihood fits; default ``spec.outputs``.
    added : terms the fit may add to ``spec`` (structure determination on the flight), counted
        among the :attr:`unknowns`.
    count_unknowns : whether the information of a record counts :attr:`unknowns` (False: the
        parameters alone, as if the fit knew the rest).
    feedback : control -> state -> gain of a law flown with the input (the pitch hold), deviations:
        the predictions are the closed loop's (:func:`~planner.linear.linearise_perturbed`); the
        amplitude limit then holds for the command.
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
    feedback: Mapping[str, Mapping[str, float]] = dataclasses.field(default_factory=dict)
    added: tuple[AeroEffect, ...] = ()
    count_unknowns: bool = True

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
    def linear(self) -> PerturbedLinearisation:
        """The linearisations behind every prediction: outputs first, then further excursion outputs."""
        extra = tuple(y for y in self.excursion if y not in self.outputs)
        return linearise_perturbed(self.spec, self.theta, self.aircraft, self.trim, self.outputs + extra,
                                   self.channels, parameters=self.parameters, feedback=self.feedback)

    @functools.cached_property
    def unknowns(self) -> Unknowns:
        """What the fit estimates beside :attr:`parameters` (:class:`~planner.unknowns.Unknowns`)."""
        return unknowns(self.spec, self.theta, self.aircraft, self.trim, self.parameters, self.added)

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
        M += np.einsum("k,kpq->pq", power, harmonic_information(problem, freqs)[:, problem.channels.index(channel)])
    return M


def harmonic_information(problem: DesignProblem, freqs_hz: np.ndarray) -> np.ndarray:
    """``(T/dt) Re(S^H R^-1 S)`` per unit power at each frequency and channel: ``(n_freq, n_channels, q, q)``."""
    S = problem.linear.sensitivities(freqs_hz)[:, : len(problem.outputs)]
    weighted = np.einsum("kicp,i,kicq->kcpq", np.conj(S), 1.0 / problem.variances, S).real
    return weighted * (problem.duration / problem.dt)


def record_information(problem: DesignProblem, maneuver: Maneuver) -> np.ndarray:
    """Information (prior included) of ``maneuver`` flown from trim on the linearised model.

    Simulated at ``problem.dt`` over the maneuver's duration with zero-order hold: transients from
    rest and responses cut off at the record's end included; the :attr:`DesignProblem.unknowns`
    counted (:func:`flown_information`).
    """
    return flown_information(problem, _commands(problem, maneuver))[1]


def flown_information(problem: DesignProblem, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outputs (``(..., n_t, n_outputs)``, every output of the linearisation) and information on the
    parameters (``(..., q, q)``, prior included) of commands ``u`` (``(..., n_t, n_channels)``, rad)
    flown from trim on the linear model. With :attr:`DesignProblem.count_unknowns` the information
    is that left to the parameters once the fit has estimated the unknowns beside them too (the
    Schur complement of the unknowns' block: its inverse is the parameters' block of the whole
    inverse), so that a bound that an unknown correlates with is predicted as wide as it flies."""
    y, ds, flight = problem.linear.flight(u, problem.dt)
    n_out, q = len(problem.outputs), len(problem.parameters)
    S = ds[..., :n_out, :]
    if problem.count_unknowns and problem.unknowns.names:
        S = np.concatenate([S, problem.unknowns.sensitivities(problem.linear, flight, problem.dt)[..., :n_out, :]], axis=-1)
    W = S / np.sqrt(problem.variances)[:, None]
    W = W.reshape(W.shape[:-3] + (-1, W.shape[-1]))
    M = np.swapaxes(W, -1, -2) @ W
    if M.shape[-1] > q:
        scale = np.sqrt(np.maximum(np.diagonal(M, axis1=-2, axis2=-1), np.finfo(float).tiny))
        scaled = M / (scale[..., :, None] * scale[..., None, :])  # unit diagonal, so one tolerance fits all units
        cross = scaled[..., :q, q:]
        kept = scaled[..., :q, :q] - cross @ np.linalg.pinv(scaled[..., q:, q:], rcond=1e-12, hermitian=True) @ np.swapaxes(cross, -1, -2)
        M = kept * (scale[..., :q, None] * scale[..., None, :q])
    return y, problem.prior + M


def _commands(problem: DesignProblem, maneuver: Maneuver) -> np.ndarray:
    samples = maneuver.sample(1.0 / problem.dt)
    return np.stack([getattr(samples, c) for c in problem.channels], axis=-1)


def record_peaks(problem: DesignProblem, maneuver: Maneuver) -> dict[str, float]:
    """Largest response from trim of each excursion output when ``maneuver`` is flown on the linear model."""
    y, _ = fly(problem, maneuver)
    return {name: float(np.max(np.abs(y[:, i]))) for name, i in zip(problem.excursion, problem.excursion_index())}


def fly(problem: DesignProblem, maneuver: Maneuver) -> tuple[np.ndarray, np.ndarray]:
    return problem.linear.simulate(_commands(problem, maneuver), problem.dt)
