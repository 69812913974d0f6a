"""The linear view of the aircraft at trim: state-space models, modes, the band to excite, sensitivities.

Step 1 of the loop (:mod:`planner.loop`): trim the truth aircraft, linearise it, read
off its modes and the frequencies an input should cover; then, for the input design of
:mod:`planner.optimal`, the frequency responses of the output sensitivities of the identification
model at its prior parameter values.

Conventions: states and inputs are deviations from trim in SI units and rad, as in
:func:`sid.flight.dynamics.linearise`; frequencies are in Hz where a name ends in ``_hz`` and in rad/s where
it ends in ``_rad_s`` (or is ``omega``).

The identification model usually declares only some coefficients (a lateral model: ``CY Cl Cn``).
The ones it leaves out are held at the values that balance the trim (:func:`held_coefficients`), the
way an output-error fit reads them from the record: a lateral model's linearisation then has the
lateral states only, with no spurious longitudinal acceleration feeding ``beta_dot``.

A truth without an aerodynamic model to differentiate (the JSBSim truth) is linearised through the
identification model at its prior values (:func:`linearise_truth` with ``model=``): ``fly_clean``
always starts from trim, so finite differences of short flights could perturb the inputs but not
the states, and would not give ``A``.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import control
import numpy as np
from scipy.linalg import expm

from sid.flight import dynamics
from sid.model.aero import BODY_COEFFICIENTS, MEASURED_PREFIX, AeroModel, PolynomialAero
from sid.flight.aircraft import G0, Aircraft
from sid.flight.condition import Condition, TrimPoint
from sid.errors import ConfigError
from sid.model.spec import ModelSpec
from sid.model.reference import decide_reference
from sid.truth.base import TruthSimulator

RIGID_BODY_STATES: tuple[str, ...] = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta")
"""States a linearisation keeps by default: heading and altitude do not feed back into the forces."""

LONGITUDINAL: tuple[str, ...] = ("V", "alpha", "q", "theta")
LATERAL: tuple[str, ...] = ("beta", "p", "r", "phi")

"""Outputs besides the states that a linearised identification model gives (specific force, m/s^2;
angular accelerations, rad/s^2)."""

CHANNEL_AXES: Mapping[str, str] = {"de": "longitudinal", "da": "lateral", "dr": "lateral"}

SLOW_MODES: tuple[str, ...] = ("phugoid", "spiral")
"""Modes that set no band edge: slower than a maneuver of tens of seconds resolves, and ruled by
gravity and speed more than by the derivatives being identified."""


# --- trim and linearisation ------------------------------------------------------------------


def trim(subject: TruthSimulator | AeroModel, condition: Condition, aircraft: Aircraft | None = None) -> TrimPoint:
    """Trim a truth simulator (``subject.trim``) or an aerodynamic model that declares all six coefficients.

    ``aircraft`` is needed only for an aerodynamic model.
    """
    if isinstance(subject, TruthSimulator):
        return subject.trim(condition)
    if aircraft is None:
        raise ConfigError("trimming an aerodynamic model needs the aircraft (mass, inertia, geometry)")
    return dynamics.trim(subject, aircraft, condition)


def held_coefficients(spec: ModelSpec, aircraft: Aircraft, trim: TrimPoint) -> dict[str, float]:
    """The coefficients ``spec`` does not declare, at the values that balance the trimmed level flight.

    With ``theta = alpha``, no rates, no bank and no sideslip the equilibrium of
    :func:`sid.flight.dynamics.derivatives` gives ``CX = (m g sin theta - T cos eps) / (qbar S)``,
    ``CZ = (T sin eps - m g cos theta) / (qbar S)``, ``Cm = -T cos eps z_T / (qbar S cbar)`` (thrust
    ``T`` at ``eps`` above body x, ``z_T`` below the CG) and zero lateral coefficients.
    """
    declared = set(spec.coefficients)
    declared |= {"CX"} if "CD" in declared else set()
    declared |= {"CZ"} if "CL" in declared else set()
    theta, V, thrust = trim.state["theta"], trim.state["V"], trim.controls["thrust"]
    qbar_s = 0.5 * trim.rho * V**2 * aircraft.S
    weight = aircraft.mass * G0
    ct, st = np.cos(aircraft.thrust_angle), np.sin(aircraft.thrust_angle)
    balance = {
        "CX": (weight * np.sin(theta) - thrust * ct) / qbar_s,
        "CY": 0.0,
        "CZ": (thrust * st - weight * np.cos(theta)) / qbar_s,
        "Cl": 0.0,
        "Cm": -thrust * ct * aircraft.thrust_z / (qbar_s * aircraft.cbar),
        "Cn": 0.0,
    }
    return {c: float(balance[c]) for c in BODY_COEFFICIENTS if c not in declared}


class HeldAero(AeroModel):
    """An aerodynamic model with the coefficients it does not declare held at given values.

    The values enter as the ``measured_<C>`` variables of :class:`~sid.model.aero.PolynomialAero`, so a
    batched model (``(batch, p)`` parameters) stays batched.
    """

    def __init__(self, aero: AeroModel, held: Mapping[str, float]) -> None:
        self.aero = aero
        self.held = {MEASURED_PREFIX + c: float(v) for c, v in held.items()}
        self.uses_alphadot = aero.uses_alphadot
        self.reference = aero.reference

    def __call__(self, variables: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        return self.aero({**self.held, **variables})


def identification_aero(spec: ModelSpec, theta: np.ndarray, aircraft: Aircraft, trim: TrimPoint) -> HeldAero:
    """The identification model at ``theta`` (``(p,)`` or ``(batch, p)``) with its undeclared coefficients held.

    The terms expand about the model's reference point and ``vhat`` divides by its speed; what the
    model file leaves out is the trim's (a record flown about the trim has it as its mean).
    """
    return HeldAero(_polynomial(spec, theta, trim), held_coefficients(spec, aircraft, trim))


def _polynomial(spec: ModelSpec, theta: np.ndarray, trim: TrimPoint) -> PolynomialAero:
    reference = decide_reference(spec.reference_alpha if spec.reference_alpha is not None else trim.state["alpha"],
                                 spec.reference_beta if spec.reference_beta is not None else trim.state["beta"],
                                 spec.reference_V if spec.reference_V is not None else trim.state["V"], [])
    return PolynomialAero(spec, theta, reference)


def model_states(spec: ModelSpec) -> tuple[str, ...]:
    """The states of ``spec`` that a linearisation keeps (heading and altitude left at trim)."""
    return tuple(s for s in spec.states if s in RIGID_BODY_STATES)


def linearise_model(
    spec: ModelSpec,
    theta: np.ndarray,
    aircraft: Aircraft,
    trim: TrimPoint,
    *,
    outputs: Sequence[str] | None = None,
    inputs: Sequence[str] = ("da", "dr"),
    step: float = 1e-6,
) -> control.StateSpace:
    """The identification model at ``theta``, linearised about ``trim``: a python-control ``StateSpace``.

    The states are the model's integrated ones (:func:`model_states`); every other state stays at
    trim, as the model reads it from the record. ``outputs`` (default ``spec.outputs``) may be any
    of those states and :data:`sid.flight.dynamics.LINEAR_MEASUREMENTS`. Central differences of step ``step`` (relative
    to ``max(|x|, 1)``), the scheme of :func:`sid.flight.dynamics.linearise`, all in one batched call of
    :func:`sid.flight.dynamics.derivatives`.
    """
    states = model_states(spec)
    outputs = tuple(spec.outputs if outputs is None else outputs)
    A, B, C, D = dynamics.linear_arrays(identification_aero(spec, theta, aircraft, trim), aircraft, trim, states, inputs, outputs, step)
    return control.ss(A, B, C, D, states=list(states), inputs=list(inputs), outputs=list(outputs))


def linearise_truth(
    truth: TruthSimulator,
    trim: TrimPoint,
    *,
    states: Sequence[str] = RIGID_BODY_STATES,
    inputs: Sequence[str] = ("de", "da", "dr"),
    model: tuple[ModelSpec, np.ndarray] | None = None,
) -> control.StateSpace:
    """The truth aircraft linearised about ``trim`` (outputs: the states).

    A truth flying our own dynamics (one with an ``aero`` attribute: the table and polynomial
    truths) is linearised exactly by :func:`sid.flight.dynamics.linearise`. Any other truth (JSBSim) falls
    back to the identification model ``model = (spec, theta)`` at its prior values through
    :func:`linearise_model`, whose states are the model's; without ``model`` that is refused.
    """
    aero = getattr(truth, "aero", None)
    if isinstance(aero, AeroModel):
        return dynamics.linearise(aero, truth.aircraft, trim, states=tuple(states), inputs=tuple(inputs))
    if model is None:
        raise ConfigError(
            f"the truth '{truth.name}' has no aerodynamic model of ours to linearise; give the identification "
            "model and its prior values (model=(spec, theta)) to linearise that instead"
        )
    spec, theta = model
    return linearise_model(spec, theta, truth.aircraft, trim, outputs=model_states(spec), inputs=inputs)


# --- frequency responses and sensitivities ---------------------------------------------------


def frequency_response(sys: control.StateSpace, freqs_hz: np.ndarray) -> np.ndarray:
    """``G(jw) = C (jwI - A)^-1 B + D`` at ``freqs_hz`` (Hz): shape ``(n_freq, n_outputs, n_inputs)``."""
    return _response(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D),
                     2.0 * np.pi * np.asarray(freqs_hz, dtype=float))


def _response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``C (jwI - A)^-1 B + D`` for (batches of) systems ``(..., n, n)``: ``(..., n_freq, n_y, n_u)``, one solve."""
    n = A.shape[-1]
    resolvent = 1j * omega[:, None, None] * np.eye(n) - A[..., None, :, :]
    X = np.linalg.solve(resolvent, np.broadcast_to(B[..., None, :, :], resolvent.shape[:-1] + B.shape[-1:]))
    return C[..., None, :, :] @ X + D[..., None, :, :]


@dataclasses.dataclass(frozen=True)
class PerturbedLinearisation:
    """The linearised identification model at ``theta`` and at ``theta +- h_i e_i``, stacked.

    Attributes
    ----------
    A, B, C, D : ``(1 + 2q, ...)`` arrays: index 0 the nominal model, ``1..q`` the parameters
        stepped up by ``h``, ``q+1..2q`` stepped down.
    steps : ``h`` (``(q,)``), in the parameters' units.
    states, inputs, outputs, parameters : names, in the arrays' order.
    feedback : ``(n_inputs, n_states)`` gains ``K`` of a control law flown with the input (the
        pitch hold: ``de = de_command + K x``), or None. The identification fits the deflections
        flown, so the sensitivities are the open loop's driven by them: ``dG/dtheta T`` with
        ``T = (I - K (jwI - A)^-1 B)^-1`` taking the commands to the deflections (nominal model).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    steps: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: tuple[str, ...]
    feedback: np.ndarray | None = None

    @property
    def nominal(self) -> control.StateSpace:
        return control.ss(self.A[0], self.B[0], self.C[0], self.D[0], states=list(self.states),
                          inputs=list(self.inputs), outputs=list(self.outputs))

    def response(self, freqs_hz: np.ndarray) -> np.ndarray:
        """Nominal ``G(jw)`` at ``freqs_hz`` (Hz) from the commands: ``(n_freq, n_outputs, n_inputs)``."""
        G = _response(self.A[0], self.B[0], self.C[0], self.D[0], 2.0 * np.pi * np.asarray(freqs_hz, dtype=float))
        return G if self.feedback is None else G @ self._commanded(freqs_hz)

    def _commanded(self, freqs_hz: np.ndarray) -> np.ndarray:
        """``T(jw)``, the deflections flown per unit command under :attr:`feedback`: ``(n_freq, n_inputs, n_inputs)``."""
        n_in = self.B.shape[-1]
        states = _response(self.A[0], self.B[0], np.eye(self.A.shape[-1]), np.zeros((self.A.shape[-1], n_in)),
                           2.0 * np.pi * np.asarray(freqs_hz, dtype=float))
        return np.linalg.inv(np.eye(n_in) - self.feedback @ states)

    def sensitivities(self, freqs_hz: np.ndarray) -> np.ndarray:
        """``dG(jw)/dtheta`` at ``freqs_hz`` (Hz): ``(n_freq, n_outputs, n_inputs, q)``.

        The ``2q`` perturbed responses at every frequency are one batched solve.
        """
        q = len(self.steps)
        G = _response(self.A[1:], self.B[1:], self.C[1:], self.D[1:], 2.0 * np.pi * np.asarray(freqs_hz, dtype=float))
        dG = (G[:q] - G[q:]) / (2.0 * self.steps)[:, None, None, None]
        if self.feedback is not None:
            dG = dG @ self._commanded(freqs_hz)
        return np.moveaxis(dG, 0, -1)

    def simulate(self, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Outputs and output sensitivities for inputs ``u`` (``(..., n_t, n_inputs)``, rad) from trim.

        Zero-order hold at ``dt`` (s): ``x[n+1] = Ad x[n] + Bd u[n]``, ``y[n] = C x[n] + D u[n]``,
        batched over the leading axes of ``u`` and the ``1 + 2q`` models, one step a time. Returns
        the nominal outputs ``(..., n_t, n_outputs)`` and the sensitivities
        ``(..., n_t, n_outputs, q)``, exact for the linear models over the finite record (no
        assumption that the response has died out).
        """
        y, dy, _ = self.flight(u, dt)
        return y, dy

    def flight(self, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, Flight]:
        """:meth:`simulate`'s outputs and sensitivities, and the nominal :class:`Flight` they were flown on."""
        nx, nu = self.B.shape[-2:]
        AdT, BdT = self._hold(dt)
        u = np.asarray(u, dtype=float)
        lead, (n_t, _) = u.shape[:-2], u.shape[-2:]
        flat = np.moveaxis(u.reshape((-1, n_t, nu)), 1, 0)[:, None]  # (n_t, 1, m, nu): m signals
        if self.feedback is not None:
            flat = self._flown(flat, AdT[0], BdT[0])
        x = _propagate(AdT, flat @ BdT)  # (n_t, 1 + 2q, m, nx), every drive at once
        y = x @ np.swapaxes(self.C, -1, -2) + flat @ np.swapaxes(self.D, -1, -2)  # (n_t, 1 + 2q, m, ny)
        y = np.moveaxis(y, 0, 2)  # (1 + 2q, m, n_t, ny)
        q = len(self.steps)
        dy = (y[1:q + 1] - y[q + 1:]) / (2.0 * self.steps)[:, None, None, None]
        ny = y.shape[-1]
        back = lambda a: np.moveaxis(a[:, 0], 0, 1).reshape(lead + (n_t, a.shape[-1]))  # noqa: E731
        return (y[0].reshape(lead + (n_t, ny)), np.moveaxis(dy, 0, -1).reshape(lead + (n_t, ny, q)),
                Flight(back(x), back(flat)))

    def forced(self, forcing: np.ndarray, feedthrough: np.ndarray, initial: np.ndarray, dt: float) -> np.ndarray:
        """The nominal open loop's outputs ``(..., n_t, n_outputs, r)`` for ``r`` responses at once:
        driven by ``forcing`` (``(..., n_t, n_states, r)``, the state equations' extra rates, held
        over each sample), plus ``feedthrough`` (``(..., n_t, n_outputs, r)``) added to the outputs,
        from the initial states ``initial`` (``(n_states, r)``). The deflections are held as flown:
        an estimator reads them from the record, whatever law flew them."""
        nx = self.A.shape[-1]
        block = np.zeros((2 * nx, 2 * nx))
        block[:nx, :nx], block[:nx, nx:] = self.A[0], np.eye(nx)
        hold = expm(block * dt)
        AdT, GT = hold[:nx, :nx].T, hold[:nx, nx:].T
        drive = np.moveaxis(np.swapaxes(forcing, -1, -2), -3, 0) @ GT  # (n_t, ..., r, nx)
        x = _propagate(AdT, drive, np.swapaxes(initial, 0, 1))
        return np.swapaxes(np.moveaxis(x @ self.C[0].T, 0, -3), -1, -2) + feedthrough

    def _hold(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``Ad^T, Bd^T`` of every model, zero-order hold at ``dt`` (s)."""
        nx, nu = self.B.shape[-2:]
        block = np.zeros(self.A.shape[:1] + (nx + nu, nx + nu))
        block[:, :nx, :nx], block[:, :nx, nx:] = self.A, self.B
        hold = expm(block * dt)
        return np.swapaxes(hold[:, :nx, :nx], -1, -2), np.swapaxes(hold[:, :nx, nx:], -1, -2)

    def _flown(self, commands: np.ndarray, AdT: np.ndarray, BdT: np.ndarray) -> np.ndarray:
        """The deflections ``u + K x`` the nominal closed loop flies for ``commands`` (``(n_t, 1, m, nu)``)."""
        KT = self.feedback.T
        flown = np.empty_like(commands)
        x = np.zeros(commands.shape[1:3] + AdT.shape[:1])
        for n in range(commands.shape[0]):
            flown[n] = commands[n] + x @ KT
            x = x @ AdT + flown[n] @ BdT
        return flown


def _propagate(AdT: np.ndarray, drive: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """States ``x[n+1] = x[n] Ad^T + drive[n]`` from ``start`` (zero if None), time on the first axis
    of ``drive``: time-major, so each step works on one contiguous block."""
    x = np.zeros(drive.shape)
    if start is not None:
        x[0] = start
    for n in range(len(drive) - 1):
        x[n + 1] = x[n] @ AdT + drive[n]
    return x


@dataclasses.dataclass(frozen=True)
class Flight:
    """A nominal flight on a linear model, deviations from trim: ``states`` ``(..., n_t, n_states)``
    and the deflections ``flown`` ``(..., n_t, n_inputs)`` (the commands plus any control law's)."""

    states: np.ndarray
    flown: np.ndarray


def linearise_perturbed(
    spec: ModelSpec,
    theta: np.ndarray,
    aircraft: Aircraft,
    trim: TrimPoint,
    outputs: Sequence[str],
    inputs: Sequence[str],
    *,
    parameters: Sequence[str] | None = None,
    step: float = 1e-3,
    feedback: Mapping[str, Mapping[str, float]] | None = None,
) -> PerturbedLinearisation:
    """The identification model linearised at ``theta`` and with each parameter stepped by ``+-h_i``.

    ``feedback`` is input -> state -> gain of a control law flown with the inputs (the pitch hold's
    ``{"de": {"alpha": k_alpha, "q": k_q}}``, deviations; states the model does not integrate are
    left out): :attr:`PerturbedLinearisation.feedback`.

    Parameters (``parameters``, default all, in ``spec``'s order) are stepped by
    ``h_i = step * max(|theta_i|, 0.01)``; the ``1 + 2 n_params`` linearisations
    (:func:`linearise_model`'s scheme) are one batched call of :func:`sid.flight.dynamics.derivatives`.
    ``A`` and ``B`` are affine in ``theta`` (the equations are linear in the coefficients), so
    differences of anything linear in them are exact; the responses' curvature leaves ``O(h^2)``.
    """
    theta = np.asarray(theta, dtype=float)
    names = spec.parameter_names
    chosen = tuple(names if parameters is None else parameters)
    unknown = [n for n in chosen if n not in names]
    if unknown:
        raise ConfigError(f"parameter(s) {', '.join(unknown)} are not in the model {spec.name} ({', '.join(names)})")
    which = np.array([names.index(n) for n in chosen], dtype=int)
    h = step * np.maximum(np.abs(theta[which]), 0.01)
    q = len(which)
    stacked = np.tile(theta, (1 + 2 * q, 1))
    stacked[1 + np.arange(q), which] += h
    stacked[1 + q + np.arange(q), which] -= h
    states = model_states(spec)
    arrays = dynamics.linear_arrays(identification_aero(spec, stacked, aircraft, trim), aircraft, trim, states,
                            tuple(inputs), tuple(outputs), 1e-6, (1 + 2 * q,))
    gains = None
    if feedback:
        gains = np.array([[float(feedback.get(u, {}).get(x, 0.0)) for x in states] for u in inputs])
    return PerturbedLinearisation(*arrays, h, states, tuple(inputs), tuple(outputs), chosen, gains)


def parameter_sensitivities(
    spec: ModelSpec,
    theta: np.ndarray,
    aircraft: Aircraft,
    trim: TrimPoint,
    outputs: Sequence[str],
    inputs: Sequence[str],
    freqs_hz: np.ndarray,
    *,
    parameters: Sequence[str] | None = None,
    step: float = 1e-3,
) -> np.ndarray:
    """``dG(jw)/d theta`` of the linearised identification model: shape ``(n_freq, n_outputs, n_inputs, n_params)``.

    ``G`` is the frequency response of :func:`linearise_model` at the prior ``theta`` for
    ``outputs`` (states and :data:`sid.flight.dynamics.LINEAR_MEASUREMENTS`, e.g. ``ay``) and ``inputs``, at
    ``freqs_hz`` (Hz). For an input ``U(jw)`` (rad s) the output sensitivity is
    ``dY/dtheta_i = dG/dtheta_i U``, in the output's unit per unit parameter per rad of input.
    Central differences over the parameters, batched (:func:`linearise_perturbed`). A constant
    term leaves the linearisation unchanged: its sensitivity is zero.
    """
    return linearise_perturbed(spec, theta, aircraft, trim, outputs, inputs, parameters=parameters,
                               step=step).sensitivities(freqs_hz)


# --- modes ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Mode:
    """One mode of a linear model: a real pole or a complex pair (the member with ``Im >= 0``).

    Attributes
    ----------
    name : ``short period``, ``phugoid``, ``dutch roll``, ``roll``, ``spiral``, ``roll-spiral``
        (a coupled lateral oscillation with little sideslip), or ``mode`` when the states do not tell.
    eigenvalue : the pole, 1/s.
    omega_rad_s : natural frequency ``|lambda|``, rad/s (the inverse time constant of a real pole).
    frequency_hz : ``omega_rad_s / 2 pi``.
    damping : ``-Re(lambda) / |lambda|``; 1 for a stable real pole, -1 for an unstable one.
    time_constant_s : ``1 / |lambda|`` for a real pole (the time to double if unstable), else None.
    axis : ``longitudinal``, ``lateral`` or ``""``: where most of the eigenvector lies.
    shape : state -> eigenvector component, scaled so the largest (speed counted as ``V/V_trim``) is 1.
    """

    name: str
    eigenvalue: complex
    omega_rad_s: float
    frequency_hz: float
    damping: float
    time_constant_s: float | None
    axis: str
    shape: Mapping[str, complex]

    @property
    def stable(self) -> bool:
        return self.eigenvalue.real < 0.0


def modes(sys: control.StateSpace, V_trim: float | None = None) -> list[Mode]:
    """The modes of ``sys``, slowest first, each named from its eigenvector.

    The speed component is compared as ``V/V_trim`` (``V_trim`` defaults to 100 m/s when the
    linearisation does not carry it). Naming, for states of :data:`LONGITUDINAL` and
    :data:`LATERAL` (deviation units rad, rad/s):

    - longitudinal: ``short period`` where angle of attack outweighs relative speed, else ``phugoid``;
    - lateral oscillation: ``dutch roll`` where ``|beta| >= 0.1 |phi|``, else ``roll-spiral``;
    - lateral real pole: ``roll`` where ``|p| >= |r|``, else ``spiral`` (in the spiral the aircraft
      turns nearly coordinated, ``r ~ g phi / V``, while ``p = lambda phi`` is slower still).
    """
    names = list(sys.state_labels)
    values, vectors = np.linalg.eig(np.asarray(sys.A))
    weight = np.ones(len(names))
    if "V" in names:
        weight[names.index("V")] = 1.0 / (100.0 if V_trim is None else V_trim)
    found = []
    for value, vector in zip(values, vectors.T):
        if value.imag < 0.0:
            continue
        scaled = vector * weight
        scaled = scaled / scaled[np.argmax(np.abs(scaled))]
        shape = {n: complex(c) for n, c in zip(names, scaled)}
        omega = float(abs(value))
        real = value.imag == 0.0
        found.append(Mode(
            name=_name(shape, real),
            eigenvalue=complex(value),
            omega_rad_s=omega,
            frequency_hz=omega / (2.0 * np.pi),
            damping=float(-value.real / omega) if omega > 0.0 else 0.0,
            time_constant_s=1.0 / omega if real and omega > 0.0 else None,
            axis=_axis(shape),
            shape=shape,
        ))
    return sorted(found, key=lambda m: m.omega_rad_s)


def _axis(shape: Mapping[str, complex]) -> str:
    energy = {axis: sum(abs(shape.get(s, 0.0)) ** 2 for s in states)
              for axis, states in (("longitudinal", LONGITUDINAL), ("lateral", LATERAL))}
    if not any(energy.values()):
        return ""
    return max(energy, key=energy.get)


def _name(shape: Mapping[str, complex], real: bool) -> str:
    size = {s: abs(shape.get(s, 0.0)) for s in LONGITUDINAL + LATERAL}
    axis = _axis(shape)
    if axis == "longitudinal" and ("alpha" in shape or "V" in shape):
        return "short period" if size["alpha"] >= size["V"] else "phugoid"
    if axis == "lateral" and real and ("p" in shape or "r" in shape):
        return "roll" if size["p"] >= size["r"] else "spiral"
    if axis == "lateral" and not real and "beta" in shape:
        return "dutch roll" if size["beta"] >= 0.1 * size["phi"] else "roll-spiral"
    return "mode"


def excitation_band(
    modes: Sequence[Mode],
    channels: Sequence[str] = ("da", "dr"),
    *,
    below: float = 0.5,
    above: float = 2.0,
) -> tuple[float, float]:
    """The band (Hz) an input on ``channels`` should cover: ``[below * slowest, above * fastest]``.

    The relevant modes are those on the channels' axis (``de``: longitudinal; ``da``, ``dr``:
    lateral) except :data:`SLOW_MODES`; a mode's frequency is its natural frequency ``|lambda|``
    (a real pole's inverse time constant). Raises :class:`ConfigError` when no mode is relevant.
    """
    unknown = [c for c in channels if c not in CHANNEL_AXES]
    if unknown:
        raise ConfigError(f"unknown channel(s) {', '.join(unknown)}; the channels are {', '.join(CHANNEL_AXES)}")
    axes = {CHANNEL_AXES[c] for c in channels}
    relevant = [m.frequency_hz for m in modes if m.axis in axes and m.name not in SLOW_MODES and m.omega_rad_s > 0.0]
    if not relevant:
        raise ConfigError(
            f"no {' or '.join(sorted(axes))} mode (other than {', '.join(SLOW_MODES)}) for the channels "
            f"{', '.join(channels)} to excite; linearise states of that axis"
        )
    return below * min(relevant), above * max(relevant)
