"""The default truth aircraft: a JSBSim aircraft flown as a bare airframe.

JSBSim's aircraft come with their flight-control systems, which close loops (the F-16's roll-rate
and yaw-load loops stay closed even with ``fcs/fbw-override``) and schedule surfaces with alpha (the
F-16's leading-edge flap steps at 5 and 15 deg). Both spoil identification, whose subject is the
airframe. So at run time the installed aircraft is copied into a temporary directory with its
``<flight_control>`` replaced by bare declarations, and the bridge writes the surface positions the
aerodynamic tables read (``fcs/elevator-pos-rad`` ...) itself at every step: the surfaces follow the
commanded deflections directly, every other control property the tables read is held fixed
(``hold``), and the engine stays JSBSim's. Which properties those are, and which mechanical
linkages stay, is read from each aircraft's own files (:mod:`sid.truth.jsbsim.airframe`); an
aircraft that cannot be flown so is refused with the reason. No JSBSim XML is stored in the project.

The planet is made non-rotating (``rotation_rate`` 0) and flights start at latitude and longitude
0 heading north, so a trim is an equilibrium of the equations JSBSim integrates (no Coriolis
residual). The Earth stays round: a trimmed flight goes straight while the horizon turns under it,
so pitch attitude and altitude grow by ``V t / R`` and ``(V t)^2 / 2R`` (3e-4 rad and 0.3 m after
10 s at 190 m/s). All four integrators are Adams-Bashforth 3 by default: JSBSim's default
rectangular Euler for the rotational rates is about 7 % RMS off in roll rate at 100 Hz against a
1000 Hz reference, AB3 about 1e-4 (``benchmarks/jsbsim_truth.py``, smooth inputs).

The record's signs (``docs/records.md``) are found once per simulator by probing the
aerodynamic moments of each surface, so any aircraft whose tables read the usual surface
properties maps onto them; for the F-16 all three are JSBSim's own signs.
"""
from __future__ import annotations

import difflib
import math
import os
import tempfile
from collections.abc import Mapping
from typing import Any

import jsbsim
import numpy as np

from sid.flight.aircraft import Aircraft, isa
from sid.flight.condition import TrimPoint
from sid.errors import ConfigError, SimulationError
from sid.truth.base import TruthSimulator, deviation_inputs
from sid.truth.jsbsim.airframe import (
    CHANNELS, FT, LBF, SLUG, SLUG_FT2, SLUG_FT3, installed_aircraft, read_airframe, write_bare_airframe,
)
from sid.truth.jsbsim.conditions import DefaultCondition, default_condition
from sid.truth.jsbsim.trim import Trimming

INTEGRATORS: Mapping[str, int] = {
    "rectangular-euler": 1, "trapezoidal": 2, "adams-bashforth-2": 3, "adams-bashforth-3": 4, "adams-bashforth-4": 5,
}
"""Integrator names and their values in JSBSim's ``FGPropagate::eIntegrateType``."""

_INTEGRATOR_PROPERTIES = tuple(
    f"simulation/integrator/{kind}/{axis}" for kind in ("rate", "position") for axis in ("rotational", "translational")
)

_IC_REPEATS = 8
"""Most extra IC runs :meth:`JSBSimTruth._run_ic` makes for the models to settle."""
_MOMENT = {"de": "moments/m-aero-lbsft", "da": "moments/l-aero-lbsft", "dr": "moments/n-aero-lbsft"}
# The record's signs: +de gives a nose-down (negative) pitching moment, +da a positive rolling moment, +dr a
# negative yawing moment.
_MOMENT_SIGN = {"de": -1.0, "da": 1.0, "dr": -1.0}

_PLANET_XML = """<?xml version="1.0"?>
<planet name="Earth, not rotating">
  <rotation_rate unit="RAD/SEC"> 0.0 </rotation_rate>
</planet>
"""

# JSBSim's initial-condition setters start from the previous initial condition, so roundoff would
# carry from one flight into the next. Every initial condition starts from this complete one
# instead (its format 2 sets position, attitude, velocity and rates outright): flights are then
# bit-identical whatever ran before.
_CANONICAL_IC_XML = """<?xml version="1.0"?>
<initialize name="sidplan canonical state" version="2.0">
  <elevation unit="FT"> 0.0 </elevation>
  <position frame="ECEF">
    <longitude unit="DEG"> 0.0 </longitude>
    <latitude unit="DEG"> 0.0 </latitude>
    <altitudeMSL unit="FT"> 10000.0 </altitudeMSL>
  </position>
  <orientation unit="RAD" frame="LOCAL">
    <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw>
  </orientation>
  <velocity unit="FT/SEC" frame="BODY">
    <x> 500.0 </x> <y> 0.0 </y> <z> 0.0 </z>
  </velocity>
  <attitude_rate unit="RAD/SEC" frame="BODY">
    <roll> 0.0 </roll> <pitch> 0.0 </pitch> <yaw> 0.0 </yaw>
  </attitude_rate>
</initialize>
"""

# What a flight records from JSBSim (converted in _channels).
_RECORDED = (
    "velocities/u-fps", "velocities/w-fps", "velocities/vt-fps", "aero/alpha-rad", "aero/beta-rad",
    "velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
    "attitude/phi-rad", "attitude/theta-rad", "attitude/psi-rad", "position/h-sl-ft", "position/h-agl-ft",
    "forces/fbx-total-lbs", "forces/fby-total-lbs", "forces/fbz-total-lbs", "forces/fbx-prop-lbs",
    "accelerations/pdot-rad_sec2", "accelerations/qdot-rad_sec2", "accelerations/rdot-rad_sec2",
    "atmosphere/rho-slugs_ft3",
)


def _check_arguments(aircraft: str, rate_hz: float, integrator: str, pitch_hold_wn: float, pitch_hold_zeta: float) -> None:
    """Refuse :class:`JSBSimTruth`'s arguments before any file is written: an aircraft not installed
    (with the close names), a rate, integrator or pitch-hold tuning that cannot be flown."""
    known = installed_aircraft()
    if aircraft not in known:
        close = difflib.get_close_matches(aircraft, known, n=5, cutoff=0.3)
        raise ConfigError(
            f"JSBSim aircraft '{aircraft}' is not installed"
            + (f"; close names: {', '.join(close)}" if close else "")
            + f" (installed: {len(known)} aircraft in {jsbsim.get_default_root_dir()}/aircraft)"
        )
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ConfigError(f"rate_hz must be a positive number of Hz, got {rate_hz!r}")
    if integrator != "jsbsim-default" and integrator not in INTEGRATORS:
        raise ConfigError(
            f"integrator '{integrator}' is unknown (known: {', '.join(INTEGRATORS)}, jsbsim-default)"
        )
    if not (pitch_hold_wn > 0.0 and pitch_hold_zeta > 0.0):
        raise ConfigError(
            f"pitch_hold_wn ({pitch_hold_wn!r} rad/s) and pitch_hold_zeta ({pitch_hold_zeta!r}) must be positive"
        )


def _held(aircraft: str, held: Mapping[str, float], hold: Mapping[str, float]) -> dict[str, float]:
    """The fixed control properties of ``aircraft`` (``held``, property -> value) with the values
    ``hold`` gives; a property in ``hold`` its tables do not read is refused."""
    unknown = sorted(set(hold) - set(held))
    if unknown:
        raise ConfigError(
            f"hold: {', '.join(unknown)} is not a fixed control property of '{aircraft}' "
            f"(its tables read these besides elevator, aileron and rudder: {', '.join(held) or 'none'})"
        )
    return {**held, **{prop: float(value) for prop, value in hold.items()}}


class JSBSimTruth(Trimming, TruthSimulator):
    """A JSBSim aircraft as a bare airframe: surfaces follow the commands, the engine is JSBSim's.

    Parameters
    ----------
    aircraft : name of an installed JSBSim aircraft (:func:`installed_aircraft`).
    pitch_hold : add an alpha-tracking elevator loop to the commanded elevator (needed where the
        bare airframe is statically unstable in pitch, e.g. the F-16 between about 10 and 15 deg
        alpha); the surface deflection actually flown is recorded as ``de``. The loop is digital:
        it sets each step's elevator from the state one integration step earlier.
    rate_hz : least integration rate, Hz. JSBSim steps at the smallest integer multiple of the
        maneuver's sample rate that reaches it, so every recorded sample is an integration step.
    integrator : JSBSim integrator for all four integrations (:data:`INTEGRATORS`), or
        ``"jsbsim-default"`` to keep JSBSim's own choice (Euler for the rotational equations).
    hold : property -> value for control properties the tables read that are not elevator,
        aileron or rudder (flaps, speed brake, the F-16's leading-edge flap ``fcs/lef-pos-rad`` in
        rad ...); they are held fixed, at 0 unless given here.
    pitch_hold_wn, pitch_hold_zeta : natural frequency (rad/s) and damping ratio the pitch hold
        places the short-period poles at, for the linearised airframe at the trim condition.

    Attributes
    ----------
    name : ``"jsbsim:<aircraft>"``.
    aircraft : mass, inertia (usual sign of ``Ixz``) and geometry in SI, read from JSBSim.
    alpha_range, beta_range : (min, max) rad in which the aerodynamic tables hold data
        (:func:`sid.truth.jsbsim.airframe.table_range`); leaving them is a departure.
    airframe : what the bare airframe is made of (:class:`sid.truth.jsbsim.airframe.Airframe`).
    default_condition : where the aircraft trims unless told (:mod:`sid.truth.jsbsim.conditions`).
    control_limits : control -> (min, max) deflection, rad, the record's signs (from the aircraft's own
        flight-control ranges; infinite where it gives none).
    """

    def __init__(
        self,
        aircraft: str = "f16",
        *,
        pitch_hold: bool = False,
        rate_hz: float = 120.0,
        integrator: str = "adams-bashforth-3",
        hold: Mapping[str, float] | None = None,
        pitch_hold_wn: float = 2.5,
        pitch_hold_zeta: float = 0.7,
    ) -> None:
        self._init_args = dict(
            aircraft=aircraft, pitch_hold=pitch_hold, rate_hz=rate_hz, integrator=integrator,
            hold=dict(hold or {}), pitch_hold_wn=pitch_hold_wn, pitch_hold_zeta=pitch_hold_zeta,
        )
        _check_arguments(aircraft, rate_hz, integrator, pitch_hold_wn, pitch_hold_zeta)
        self.name = f"jsbsim:{aircraft}"
        self.pitch_hold = bool(pitch_hold)
        self.rate_hz = float(rate_hz)
        self.integrator = integrator
        self.pitch_hold_wn = float(pitch_hold_wn)
        self.pitch_hold_zeta = float(pitch_hold_zeta)

        self.airframe = read_airframe(aircraft)
        self._writes = self.airframe.writes
        self._throttle_max = self.airframe.throttle_max
        self.alpha_range = self.airframe.alpha_range
        self.beta_range = self.airframe.beta_range
        self._fdm = self._load(aircraft)
        self._nodes: dict[str, Any] = {}
        self.hold = _held(aircraft, self.airframe.held, hold or {})
        self._n_engines = self._fdm.get_propulsion().get_num_engines()
        self._deflections = {ch: 0.0 for ch in CHANNELS}
        self._first_runs()
        self.aircraft = self._read_aircraft(self._fdm.get_model_name() or aircraft)
        self.default_condition: DefaultCondition = default_condition(aircraft, self.aircraft.mass, self.aircraft.S)

    def _load(self, aircraft: str) -> jsbsim.FGFDMExec:
        """JSBSim with the bare-airframe copy of ``aircraft`` on the non-rotating planet, in a folder
        of its own (:attr:`_workdir`, with the canonical initial condition)."""
        jsbsim.FGJSBBase().debug_lvl = 0  # JSBSim's banner and load messages would litter the CLI's output
        # The folder lives as long as the simulator: JSBSim reads the canonical initial condition
        # from it before every trim evaluation and flight.
        self._workdir = tempfile.TemporaryDirectory(prefix="sidplan-jsbsim-")
        tmp = self._workdir.name
        write_bare_airframe(self.airframe, tmp)
        self._canonical_ic = os.path.join(tmp, "canonical-ic.xml")
        planet = os.path.join(tmp, "planet.xml")
        for path, text in ((self._canonical_ic, _CANONICAL_IC_XML), (planet, _PLANET_XML)):
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
        root = jsbsim.get_default_root_dir()
        fdm = jsbsim.FGFDMExec(tmp)
        fdm.set_debug_level(0)
        fdm.set_engine_path(os.path.join(root, "engine"))
        fdm.set_systems_path(os.path.join(root, "systems"))
        if not fdm.load_model(aircraft):
            raise SimulationError(f"JSBSim could not load the bare-airframe copy of aircraft '{aircraft}'")
        if not fdm.load_planet(planet, False):
            raise SimulationError("JSBSim refused the non-rotating planet definition")
        fdm.disable_output()
        return fdm

    def _first_runs(self) -> None:
        """The runs before any flight: the first loads the tanks into the mass properties, which the
        very first IC lacks, and probes the record's signs (and so the control limits in them); a
        second starts an engine that gives no thrust yet."""
        self._reset()
        self._set_ic(3000.0 / FT, 100.0 / FT, math.radians(2.0), 0.0)
        self._run_ic()
        self._signs = self._probe_signs()
        self.control_limits = {
            ch: tuple(sorted(self._signs[ch] * lim for lim in self.airframe.channel_limits[ch])) for ch in CHANNELS
        }
        if self._fdm["forces/fbx-prop-lbs"] <= 0.0:
            # A piston engine starts only once the first IC run has filled its tanks, and a propeller
            # may windmill at 100 m/s: the thrust line is read where the engine pulls.
            self._reset()
            self._set_ic(3000.0 / FT, 30.0 / FT, math.radians(2.0), 0.0)
            self._set_controls({}, self._throttle_max)
            self._run_ic()

    def record_meta(self) -> dict[str, Any]:
        """The aircraft's default condition, for the record's sidecar."""
        return {"truth_default_condition": self.default_condition.to_dict()}

    # ------------------------------------------------------------------ pickling (parallel runs)

    def __getstate__(self) -> dict[str, Any]:
        # An FGFDMExec cannot be pickled; a copy rebuilds its own from the same arguments.
        return dict(self._init_args)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state.pop("aircraft"), **state)

    def __repr__(self) -> str:
        return f"JSBSimTruth({self._init_args['aircraft']!r}, pitch_hold={self.pitch_hold}, rate_hz={self.rate_hz})"

    # ------------------------------------------------------------------ public interface

    def aero_coefficients(self, trim: TrimPoint, states: Mapping[str, np.ndarray], controls: Mapping[str, np.ndarray]
                          ) -> dict[str, np.ndarray]:
        """JSBSim's own body-axis aerodynamic coefficients ``CX CY CZ Cl Cm Cn`` about the CG, at the
        trim's altitude, for each of the points ``states`` (``V alpha beta p q r``, m/s, rad, rad/s)
        and ``controls`` (``de da dr``, rad, the record's signs) give; arrays of one length, no integration."""
        fdm = self._fdm
        h_ft = trim.state["h"] / FT
        out = []
        for k in range(len(states["V"])):
            self._set_ic(h_ft, states["V"][k] / FT, states["alpha"][k], states["beta"][k],
                         pqr=(states["p"][k], states["q"][k], states["r"][k]))
            self._set_controls({ch: self._signs[ch] * controls[ch][k] for ch in ("de", "da", "dr")}, 0.5 * self._throttle_max)
            fdm.run_ic()
            qbar_s = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
            b, cbar = fdm["metrics/bw-ft"], fdm["metrics/cbarw-ft"]
            out.append([fdm["forces/fbx-aero-lbs"] / qbar_s, fdm["forces/fby-aero-lbs"] / qbar_s, fdm["forces/fbz-aero-lbs"] / qbar_s,
                        fdm["moments/l-aero-lbsft"] / (qbar_s * b), fdm["moments/m-aero-lbsft"] / (qbar_s * cbar),
                        fdm["moments/n-aero-lbsft"] / (qbar_s * b)])
        values = np.array(out)
        return {c: values[:, i] for i, c in enumerate(("CX", "CY", "CZ", "Cl", "Cm", "Cn"))}

    def fly_clean(
        self,
        inputs: Mapping[str, np.ndarray],
        trim: TrimPoint,
        *,
        turbulence: Any = None,
        rng: np.random.Generator | None = None,
    ) -> dict[str, np.ndarray]:
        """Fly ``inputs`` (deviations from the trim deflections, rad) from ``trim``; see :class:`TruthSimulator`.

        Inputs are interpolated linearly to JSBSim's steps. The returned ``de``, ``da``, ``dr`` are
        the absolute deflections flown (pitch-hold feedback and surface limits included).
        Turbulence gusts are the air mass's body-axis velocity (the aerodynamics see ``v - gust``),
        handed to JSBSim as a north-east-down gust with the attitude of one step earlier.
        """
        t, deviations = deviation_inputs(inputs)
        n = len(t)
        dt_in = (t[-1] - t[0]) / (n - 1)
        if np.max(np.abs(np.diff(t) - dt_in)) > 1e-6 * dt_in:
            raise ConfigError("the maneuver's time column must be uniform for the JSBSim truth")
        substeps = max(1, math.ceil(dt_in * self.rate_hz - 1e-9))
        dt = dt_in / substeps
        steps = (n - 1) * substeps
        tau = t[0] + dt * np.arange(steps + 1)
        commanded = {ch: trim.controls[ch] + np.interp(tau, t, deviations[ch]) for ch in deviations}
        gusts_fps = np.zeros((steps + 1, 3))
        if turbulence is not None:
            gusts = np.asarray(turbulence.body_gusts(t, trim.state["V"], np.random.default_rng(rng)), dtype=float)
            if gusts.shape != (n, 3) or not np.all(np.isfinite(gusts)):
                raise ConfigError(f"the turbulence model gave gusts of shape {gusts.shape}; (len(t), 3) finite m/s are needed")
            gusts_fps = np.column_stack([np.interp(tau, t, gusts[:, i]) for i in range(3)]) / FT

        throttle = self._start(trim, dt=dt)
        k_alpha, k_q = self._gains(trim, throttle) if self.pitch_hold else (0.0, 0.0)
        fdm = self._fdm
        nodes = [self._node(p) for p in _RECORDED]
        gust_nodes = [self._node(f"atmosphere/gust-{d}-fps") for d in ("north", "east", "down")]
        iu, iw, iq, iphi, itheta, ipsi = (_RECORDED.index(p) for p in (
            "velocities/u-fps", "velocities/w-fps", "velocities/q-rad_sec",
            "attitude/phi-rad", "attitude/theta-rad", "attitude/psi-rad",
        ))
        out = np.empty((n, len(_RECORDED) + 3))  # the recorded properties, then de, da, dr flown

        def apply(k: int, latest: list[float]) -> list[float]:
            """Set the surfaces and gusts of time tau[k]; the pitch hold sees the latest state known."""
            flown = []
            for ch in ("de", "da", "dr"):
                value = commanded[ch][k]
                if ch == "de" and self.pitch_hold:
                    alpha = math.atan2(latest[iw] - gusts_fps[k, 2], latest[iu] - gusts_fps[k, 0])
                    value += k_alpha * (alpha - trim.state["alpha"]) + k_q * latest[iq]
                lo, hi = self.control_limits[ch]
                flown.append(min(max(value, lo), hi))
            self._set_surfaces({ch: self._signs[ch] * f for ch, f in zip(CHANNELS, flown)})
            if turbulence is not None:
                euler = (latest[iphi], latest[itheta], latest[ipsi])
                for node, value in zip(gust_nodes, _body_to_ned(euler, gusts_fps[k])):
                    node.set_double_value(value)
            return flown

        # JSBSim integrates first in each step and then evaluates the models at the new state, so the
        # controls of tau[k] are set before the step that ends at tau[k]: everything read after it
        # (state, forces, accelerations) belongs to tau[k].
        values = [node.get_double_value() for node in nodes]
        flown = apply(0, values)
        fdm.run_ic()
        if self.airframe.turboprop:
            # A turboprop leaves its trim phase on the first step at idle N1; found at its steady
            # state again (with a time step), it stays there.
            fdm.get_propulsion().get_steady_state()
        for k in range(steps + 1):
            if k > 0:
                flown = apply(k, values)
                try:
                    fdm.run()
                except Exception as exc:  # JSBSim reports its own failures as assorted C++ exceptions
                    raise SimulationError(f"JSBSim failed at t = {tau[k]:.3f} s: {exc}") from None
            values = [node.get_double_value() for node in nodes]
            self._check_departure(tau[k], values)
            if k % substeps == 0:
                out[k // substeps] = values + flown

        return self._channels(t, out)

    # ------------------------------------------------------------------ JSBSim plumbing

    def _node(self, prop: str) -> Any:
        node = self._nodes.get(prop)
        if node is None:
            node = self._fdm.get_property_manager().get_node(prop)
            if node is None:
                raise SimulationError(f"JSBSim aircraft '{self.name}' has no property '{prop}'")
            self._nodes[prop] = node
        return node

    def _reset(self, dt: float | None = None) -> None:
        """Reset every JSBSim model, then re-apply what a reset undoes (integrators, fuel, gear, holds)."""
        fdm = self._fdm
        fdm.reset_to_initial_conditions(0)
        if dt is not None:
            fdm.set_dt(dt)
        if self.integrator != "jsbsim-default":
            for prop in _INTEGRATOR_PROPERTIES:
                fdm[prop] = INTEGRATORS[self.integrator]
        fdm["propulsion/fuel_freeze"] = 1  # mass and inertia stay those of self.aircraft
        fdm["gear/gear-cmd-norm"] = 0.0
        fdm["gear/gear-pos-norm"] = 0.0
        for prop, value in self.hold.items():
            fdm[prop] = value
        fdm["atmosphere/wind-north-fps"] = fdm["atmosphere/wind-east-fps"] = fdm["atmosphere/wind-down-fps"] = 0.0
        for d in ("north", "east", "down"):
            fdm[f"atmosphere/gust-{d}-fps"] = 0.0
        fdm["atmosphere/turb-type"] = 0
        for i in range(self._n_engines):
            fdm[f"fcs/mixture-cmd-norm[{i}]"] = 1.0  # piston engines starve at the reset's lean mixture
        for i, blade in enumerate(self.airframe.blade_angles):
            # JSBSim's steady state steps a propeller governor by 0.5 s, which it does not survive
            # (the PC-7's blade swung between its stops); the bare airframe holds the blade instead.
            if blade is not None:
                fdm[f"propulsion/engine[{i}]/constant-speed-mode"] = 0
                fdm[f"propulsion/engine[{i}]/blade-angle"] = blade
        fdm["propulsion/set-running"] = -1

    def _set_ic(self, h_ft: float, v_fps: float, alpha: float, beta: float, *, phi: float = 0.0,
                psi: float = 0.0, pqr: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Level flight initial condition. Altitude first and speed last: JSBSim keeps the speed
        kind it was last given, so an altitude set after a Mach would change the true airspeed."""
        fdm = self._fdm
        if not fdm.get_ic().load(self._canonical_ic, False):
            raise SimulationError("JSBSim could not read the canonical initial condition")
        fdm["ic/h-sl-ft"] = h_ft
        fdm["ic/psi-true-rad"] = psi
        fdm["ic/phi-rad"] = phi
        fdm["ic/gamma-rad"] = 0.0
        fdm["ic/alpha-rad"] = alpha
        fdm["ic/beta-rad"] = beta
        fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = pqr
        fdm["ic/vt-fps"] = v_fps
        if self.airframe.piston:
            # Leaned as a pilot leans it: full rich (1) at sea level floods the engine higher up.
            for i in range(self._n_engines):
                fdm[f"fcs/mixture-cmd-norm[{i}]"] = isa(h_ft * FT).density / isa(0.0).density

    def _run_ic(self) -> None:
        """Evaluate JSBSim's models at the initial condition with the engine at its steady state.

        The second IC run sees the engine at the steady state the first one's throttle reaches.
        Some aircraft feed a model's output of the previous evaluation into another (the C172's
        tail sees the propeller's induced velocity): the runs repeat until the accelerations stop
        changing, so that a trim evaluation does not depend on the one before it.
        """
        fdm = self._fdm
        fdm.run_ic()
        fdm.get_propulsion().get_steady_state()
        fdm.run_ic()
        last = self._accelerations_now()
        for _ in range(_IC_REPEATS):
            fdm.run_ic()
            now = self._accelerations_now()
            if np.array_equal(now, last):
                return
            last = now

    def _set_controls(self, jsb: Mapping[str, float], throttle: float) -> None:
        """Set the deflections ``jsb`` (rad, JSBSim signs; a control not given keeps its last) and every engine's throttle."""
        self._set_surfaces(jsb)
        for i in range(self._n_engines):
            self._fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle

    def _set_surfaces(self, jsb: Mapping[str, float]) -> None:
        """Write the deflections (rad, JSBSim signs) into every surface property the tables read."""
        self._deflections.update(jsb)
        for write in self._writes:
            self._node(write.prop).set_double_value(write.value(self._deflections))

    def _accelerations(self, h_ft: float, v_fps: float, alpha: float, beta: float,
                       jsb: Mapping[str, float], throttle: float) -> np.ndarray:
        self._set_ic(h_ft, v_fps, alpha, beta)
        self._set_controls(jsb, throttle)
        self._run_ic()
        return self._accelerations_now()

    def _accelerations_now(self) -> np.ndarray:
        fdm = self._fdm
        return np.array([
            fdm["accelerations/udot-ft_sec2"] * FT,
            fdm["accelerations/vdot-ft_sec2"] * FT,
            fdm["accelerations/wdot-ft_sec2"] * FT,
            fdm["accelerations/pdot-rad_sec2"], fdm["accelerations/qdot-rad_sec2"], fdm["accelerations/rdot-rad_sec2"],
        ])

    def _probe_signs(self) -> dict[str, float]:
        """The record's sign of each control: +1 where JSBSim's positive deflection already gives the record's moment."""
        fdm = self._fdm
        signs = {}
        for ch in ("de", "da", "dr"):
            moments = []
            for value in (-0.02, 0.02):
                self._set_controls({"de": 0.0, "da": 0.0, "dr": 0.0, ch: value}, 0.5 * self._throttle_max)
                fdm.run_ic()
                moments.append(fdm[_MOMENT[ch]])
            slope = moments[1] - moments[0]
            if slope == 0.0:
                raise ConfigError(
                    f"JSBSim aircraft '{self.name}': the {ch} surface properties "
                    f"({', '.join(self.airframe.surface_props(ch))}) move no aerodynamic moment; "
                    "its tables read the control through properties the bare airframe does not drive"
                )
            signs[ch] = 1.0 if slope * _MOMENT_SIGN[ch] > 0.0 else -1.0
        self._set_controls({"de": 0.0, "da": 0.0, "dr": 0.0}, 0.5 * self._throttle_max)
        return signs

    def _read_aircraft(self, model_name: str) -> Aircraft:
        """Mass, inertia and geometry in SI; the thrust line from the propulsion force and moment now."""
        fdm = self._fdm
        fx, fz = fdm["forces/fbx-prop-lbs"], fdm["forces/fbz-prop-lbs"]
        thrust_angle = math.atan2(-fz, fx) + 0.0 if fx > 0.0 else 0.0  # + 0.0: no "-0.0" in sidecars
        # A thrust Fx acting at body z gives the pitching moment z * Fx about the CG (Fz, if any, is small).
        thrust_z = fdm["moments/m-prop-lbsft"] / fx * FT if fx > 0.0 else 0.0
        return Aircraft(
            name=model_name,
            mass=fdm["inertia/mass-slugs"] * SLUG,
            Ixx=fdm["inertia/ixx-slugs_ft2"] * SLUG_FT2,
            Iyy=fdm["inertia/iyy-slugs_ft2"] * SLUG_FT2,
            Izz=fdm["inertia/izz-slugs_ft2"] * SLUG_FT2,
            # JSBSim 1.3.3 reports the product of inertia with the opposite sign to the usual one.
            Ixz=-fdm["inertia/ixz-slugs_ft2"] * SLUG_FT2,
            S=fdm["metrics/Sw-sqft"] * FT**2,
            b=fdm["metrics/bw-ft"] * FT,
            cbar=fdm["metrics/cbarw-ft"] * FT,
            thrust_angle=thrust_angle,
            thrust_z=thrust_z,
        )

    def _check_departure(self, t: float, values: list[float]) -> None:
        if not all(math.isfinite(v) for v in values):
            bad = next(p for p, v in zip(_RECORDED, values) if not math.isfinite(v))
            raise SimulationError(f"the aircraft departed at t = {t:.3f} s: JSBSim's {bad} is not finite")
        for channel, (lo, hi) in (("alpha", self.alpha_range), ("beta", self.beta_range)):
            value = values[_RECORDED.index(f"aero/{channel}-rad")]
            if not lo <= value <= hi:
                raise SimulationError(
                    f"the aircraft departed at t = {t:.3f} s: {channel} = {math.degrees(value):.1f} deg left the "
                    f"aerodynamic tables' range {math.degrees(lo):.1f}..{math.degrees(hi):.1f} deg; "
                    "reduce the maneuver's amplitude, use pitch_hold, or change the condition"
                )
        if values[_RECORDED.index("position/h-agl-ft")] < 0.0:
            raise SimulationError(f"the aircraft hit the ground at t = {t:.3f} s")

    def _channels(self, t: np.ndarray, out: np.ndarray) -> dict[str, np.ndarray]:
        """The record's channels (SI, rad) from the recorded JSBSim columns."""
        col = {p: out[:, i] for i, p in enumerate(_RECORDED)}
        mass_slugs = self.aircraft.mass / SLUG
        psi = np.unwrap(col["attitude/psi-rad"])
        psi -= 2.0 * np.pi * np.round(psi[0] / (2.0 * np.pi))
        channels = {
            "t": t.copy(),
            "V": col["velocities/vt-fps"] * FT,
            "alpha": col["aero/alpha-rad"],
            "beta": col["aero/beta-rad"],
            "p": col["velocities/p-rad_sec"],
            "q": col["velocities/q-rad_sec"],
            "r": col["velocities/r-rad_sec"],
            "phi": col["attitude/phi-rad"],
            "theta": col["attitude/theta-rad"],
            "psi": psi,
            "h": col["position/h-sl-ft"] * FT,
            # specific force: every force but gravity, over the mass
            "ax": col["forces/fbx-total-lbs"] / mass_slugs * FT,
            "ay": col["forces/fby-total-lbs"] / mass_slugs * FT,
            "az": col["forces/fbz-total-lbs"] / mass_slugs * FT,
            "de": out[:, len(_RECORDED)],
            "da": out[:, len(_RECORDED) + 1],
            "dr": out[:, len(_RECORDED) + 2],
            "thrust": col["forces/fbx-prop-lbs"] * LBF,
            "pdot": col["accelerations/pdot-rad_sec2"],
            "qdot": col["accelerations/qdot-rad_sec2"],
            "rdot": col["accelerations/rdot-rad_sec2"],
            "rho": col["atmosphere/rho-slugs_ft3"] * SLUG_FT3,
        }
        return {name: np.ascontiguousarray(values) for name, values in channels.items()}




def _body_to_ned(euler: tuple[float, float, float], vector: np.ndarray) -> tuple[float, float, float]:
    """A body-axis vector in north-east-down axes, for Euler angles (phi, theta, psi) in rad."""
    phi, theta, psi = euler
    cf, sf, ct, st, cp, sp = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    x, y, z = float(vector[0]), float(vector[1]), float(vector[2])
    return (
        ct * cp * x + (sf * st * cp - cf * sp) * y + (cf * st * cp + sf * sp) * z,
        ct * sp * x + (sf * st * sp + cf * cp) * y + (cf * st * sp - sf * cp) * z,
        -st * x + sf * ct * y + cf * ct * z,
    )
