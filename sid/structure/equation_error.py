"""Equation-error quantities: measured force and moment coefficients, and the regressors' variables.

From a record and the aircraft's mass, inertia and geometry:

- ``CX = (m ax - T cos(eps)) / (qbar S)``, ``CY = m ay / (qbar S)``, ``CZ = (m az + T sin(eps)) / (qbar S)``
  (``ax ay az`` specific force at the CG, ``T`` thrust inclined ``eps`` above body x);
- ``CD = -CX cos(alpha) - CZ sin(alpha)`` and ``CL = CX sin(alpha) - CZ cos(alpha)``;
- ``Cl = (Ixx pdot - Ixz (rdot + p q) + (Izz - Iyy) q r) / (qbar S b)``,
  ``Cm = (Iyy qdot + (Ixx - Izz) p r + Ixz (p^2 - r^2) - T cos(eps) z_T) / (qbar S cbar)``,
  ``Cn = (Izz rdot - Ixz (pdot - q r) + (Iyy - Ixx) p q) / (qbar S b)``,

with the angular accelerations measured (``pdot qdot rdot``) or, where the record lacks them,
differentiated from the smoothed rates.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from sid.data.differentiate import fourier_smooth, savgol
from sid.errors import RecordError
from sid.data.record import FlightRecord
from sid.flight.aircraft import G0, Aircraft
from sid.flight.condition import TrimPoint
from sid.model.reference import Reference, decide_reference
from sid.model.terms import ABSOLUTE, aero_variables

_FORCE_CHANNELS = {"CX": ("ax",), "CY": ("ay",), "CZ": ("az",), "CD": ("ax", "az", "alpha"), "CL": ("ax", "az", "alpha")}


def dynamic_pressure(record: FlightRecord) -> np.ndarray:
    """``qbar = rho V^2 / 2`` per sample, Pa."""
    record.require(["V"], "the dynamic pressure")
    return 0.5 * record.density() * record["V"] ** 2


def angular_acceleration(record: FlightRecord, rate: str) -> np.ndarray:
    """``pdot``, ``qdot`` or ``rdot`` (rad/s^2) for ``rate`` in ``p q r``: measured where recorded,
    else differentiated from the rate (Savitzky-Golay)."""
    name = f"{rate}dot"
    if name in record:
        return record[name]
    record.require([rate], f"the angular acceleration {name}")
    return savgol(record[rate], record.dt).derivative


def measured_coefficients(record: FlightRecord, coefficients: Iterable[str]) -> dict[str, np.ndarray]:
    """The coefficients the record implies, by the formulas of the module docstring."""
    coefficients = list(coefficients)
    ac = record.aircraft
    qbar_s = dynamic_pressure(record) * ac.S
    thrust = record["thrust"] if "thrust" in record else np.zeros(record.n)
    ct, st = np.cos(ac.thrust_angle), np.sin(ac.thrust_angle)
    out: dict[str, np.ndarray] = {}
    for coef in coefficients:
        if coef in _FORCE_CHANNELS:
            record.require(_FORCE_CHANNELS[coef], f"the equation-error {coef}")
    forces = {}
    if any(c in coefficients for c in ("CX", "CD", "CL")):
        forces["CX"] = (ac.mass * record["ax"] - thrust * ct) / qbar_s
    if "CY" in coefficients:
        forces["CY"] = ac.mass * record["ay"] / qbar_s
    if any(c in coefficients for c in ("CZ", "CD", "CL")):
        forces["CZ"] = (ac.mass * record["az"] + thrust * st) / qbar_s
    if "CD" in coefficients or "CL" in coefficients:
        ca, sa = np.cos(record["alpha"]), np.sin(record["alpha"])
        forces["CD"] = -forces["CX"] * ca - forces["CZ"] * sa
        forces["CL"] = forces["CX"] * sa - forces["CZ"] * ca
    out.update({c: forces[c] for c in coefficients if c in forces})
    zero = np.zeros(record.n)
    p, q, r = (record[ch] if ch in record else zero for ch in ("p", "q", "r"))
    Ixx, Iyy, Izz, Ixz = ac.Ixx, ac.Iyy, ac.Izz, ac.Ixz
    if "Cl" in coefficients or "Cn" in coefficients:
        pdot, rdot = angular_acceleration(record, "p"), angular_acceleration(record, "r")
        if "Cl" in coefficients:
            out["Cl"] = (Ixx * pdot - Ixz * (rdot + p * q) + (Izz - Iyy) * q * r) / (qbar_s * ac.b)
        if "Cn" in coefficients:
            out["Cn"] = (Izz * rdot - Ixz * (pdot - q * r) + (Iyy - Ixx) * p * q) / (qbar_s * ac.b)
    if "Cm" in coefficients:
        qdot = angular_acceleration(record, "q")
        out["Cm"] = (Iyy * qdot + (Ixx - Izz) * p * r + Ixz * (p**2 - r**2) - thrust * ct * ac.thrust_z) / (qbar_s * ac.cbar)
    return out


def trim_coefficients(trim: TrimPoint, aircraft: Aircraft, coefficients: Iterable[str]) -> dict[str, float]:
    """The coefficients a steady ``trim`` implies, by the formulas of the module docstring: what the
    accelerometers read while it is held, every acceleration zero, is gravity and the steady rates'
    part alone (``ax = q w - r v + g sin(theta)`` ...), and the angular accelerations are zero."""
    s = trim.state
    u, v, w = (s["V"] * np.cos(s["alpha"]) * np.cos(s["beta"]), s["V"] * np.sin(s["beta"]),
               s["V"] * np.sin(s["alpha"]) * np.cos(s["beta"]))
    p, q, r, phi, theta = (s[k] for k in ("p", "q", "r", "phi", "theta"))
    held = {"V": s["V"], "alpha": s["alpha"], "p": p, "q": q, "r": r, "pdot": 0.0, "qdot": 0.0, "rdot": 0.0,
            "ax": q * w - r * v + G0 * np.sin(theta), "ay": r * u - p * w - G0 * np.cos(theta) * np.sin(phi),
            "az": p * v - q * u - G0 * np.cos(theta) * np.cos(phi), "thrust": trim.controls["thrust"]}
    record = FlightRecord({"t": np.array([0.0, 1.0]), **{k: np.full(2, float(x)) for k, x in held.items()}},
                          aircraft_data=aircraft, rho=trim.rho, source="the trim")
    return {c: float(values[0]) for c, values in measured_coefficients(record, coefficients).items()}


SMOOTHED = ("V", "alpha", "beta", "p", "q", "r")
"""The measured channels :func:`record_variables` smooths when asked: the surfaces are recorded
without noise worth the name, the states with the instruments' noise."""


def smoothed_channels(record: FlightRecord) -> dict[str, np.ndarray]:
    """Each of :data:`SMOOTHED` the record has, smoothed by global Fourier smoothing with the
    cut-off chosen from its own noise floor (:func:`sid.data.differentiate.fourier_smooth`)."""
    present = [ch for ch in SMOOTHED if ch in record]
    if not present:
        return {}
    raw = np.column_stack([record[ch] for ch in present])
    cutoff = fourier_smooth(raw, record.dt).cutoff_hz
    # A channel in which nothing stands out of the noise keeps its samples (cut-off 0 would flatten it).
    cutoff = np.where(cutoff > 0.0, cutoff, 0.5 / record.dt)
    value = fourier_smooth(raw, record.dt, cutoff_hz=cutoff).value
    return {ch: value[:, k] for k, ch in enumerate(present)}


EXCITATION_CHANNELS: Mapping[str, str] = {
    "alpha": "alpha", "beta": "beta", "phat": "p", "qhat": "q", "rhat": "r", "de": "de", "da": "da", "dr": "dr",
    "alphadot_hat": "alpha", "vhat": "V", **ABSOLUTE,
}
"""Base variable -> the channel whose motion it carries."""


def excitation(records: Sequence[FlightRecord]) -> dict[str, float]:
    """Per base variable of :data:`EXCITATION_CHANNELS`, how far its channel moves beyond its noise
    over ``records``: the standard deviation of the channel smoothed by
    :func:`sid.data.differentiate.fourier_smooth` (about the records' common mean) over the RMS of
    what the smoothing took away. About 0 for a channel held constant under noise; infinite for one
    recorded without noise that moves; 0 for one that does not move at all (or is missing)."""
    channels = sorted(set(EXCITATION_CHANNELS.values()))
    smooth, removed = {ch: [] for ch in channels}, {ch: [] for ch in channels}
    for record in records:
        present = [ch for ch in channels if ch in record]
        if not present:
            continue
        raw = np.column_stack([record[ch] for ch in present])
        value = fourier_smooth(raw, record.dt).value
        for k, ch in enumerate(present):
            smooth[ch].append(value[:, k])
            removed[ch].append(raw[:, k] - value[:, k])
    ratio = {}
    for ch in channels:
        if not smooth[ch]:
            ratio[ch] = 0.0
            continue
        signal, noise = np.std(np.concatenate(smooth[ch])), np.sqrt(np.mean(np.concatenate(removed[ch]) ** 2))
        ratio[ch] = float(signal / noise) if noise > 0.0 else (np.inf if signal > 0.0 else 0.0)
    return {variable: ratio[ch] for variable, ch in EXCITATION_CHANNELS.items()}


def record_variables(record: FlightRecord, reference: Reference | None = None, *, rate_speed: float | None = None,
                     smooth: bool = False) -> dict[str, np.ndarray]:
    """The grammar's base variables from a record (alpha-dot differentiated from alpha).

    Channels the record lacks are zero, except ``V``, which every nondimensional rate needs.
    ``reference`` (:mod:`sid.model.reference`) defaults to the record's means; the nondimensional
    rates divide by ``rate_speed`` (m/s, :meth:`sid.model.spec.ModelSpec.rate_speed_for`) when given,
    else by the airspeed. With ``smooth`` the states are :func:`smoothed_channels`: a regressor's
    noise biases every least-squares slope on it towards zero (errors in the variables, by the
    factor ``1 / (1 + 1/SNR^2)``) and spreads that bias onto the regressors correlated with it.
    """
    record.require(["V"], "the nondimensional rates")
    zero = np.zeros(record.n)
    channels = smoothed_channels(record) if smooth else {}
    get = lambda ch: channels[ch] if ch in channels else record[ch] if ch in record else zero  # noqa: E731
    V = get("V")
    if np.any(record["V"] <= 0.0):
        raise RecordError(f"{record.source}: airspeed 'V' must be positive (row {int(np.argmax(record['V'] <= 0.0)) + 2})")
    alphadot = savgol(get("alpha"), record.dt).derivative if "alpha" in record else zero
    reference = decide_reference(None, None, None, [record]) if reference is None else reference
    return aero_variables(
        alpha=get("alpha"), beta=get("beta"), p=get("p"), q=get("q"), r=get("r"), V=V,
        de=get("de"), da=get("da"), dr=get("dr"), b=record.aircraft.b, cbar=record.aircraft.cbar,
        reference=reference, alphadot=alphadot, rate_speed=rate_speed,
    )
