"""The default truth aircraft: a JSBSim aircraft flown as a bare airframe.

JSBSim's aircraft come with their flight-control systems, which close loops (the F-16's roll-rate
and yaw-load loops stay closed even with ``fcs/fbw-override``) and schedule surfaces with alpha (the
F-16's leading-edge flap steps at 5 and 15 deg). Both spoil identification, whose subject is the
airframe. So at run time the installed aircraft is copied into a temporary directory with its
``<flight_control>`` replaced by bare declarations, and the bridge writes the surface positions the
aerodynamic tables read (``fcs/elevator-pos-rad`` ...) itself at every step: the surfaces follow the
commanded deflections directly, every other control property the tables read is held fixed
(``hold``), and the engine stays JSBSim's. No JSBSim XML is stored in the project.

The planet is made non-rotating (``rotation_rate`` 0) and flights start at latitude and longitude
0 heading north, so a trim is an equilibrium of the equations JSBSim integrates (no Coriolis
residual). The Earth stays round: a trimmed flight goes straight while the horizon turns under it,
so pitch attitude and altitude grow by ``V t / R`` and ``(V t)^2 / 2R`` (3e-4 rad and 0.3 m after
10 s at 190 m/s). All four integrators are Adams-Bashforth 3 by default: JSBSim's default
rectangular Euler for the rotational rates is about 7 % RMS off in roll rate at 100 Hz against a
1000 Hz reference, AB3 about 1e-4 (``benchmarks/jsbsim_truth.py``, smooth inputs).

Contract signs (``shared/spec/interface.md`` section 1) are found once per simulator by probing the
aerodynamic moments of each surface, so any aircraft whose tables read the usual surface
properties maps onto them; for the F-16 all three are JSBSim's own signs.
"""
from __future__ import annotations

import difflib
import math
import os
import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from typing import Any

import jsbsim
import numpy as np
from scipy import optimize

from sid.aircraft import Aircraft
from sid.condition import Condition, TrimPoint
from sid.errors import ConfigError, SimulationError
from sid.truth.base import TruthSimulator, deviation_inputs

FT = 0.3048
"""m per ft."""
SLUG = 14.59390294
"""kg per slug."""
SLUG_FT2 = SLUG * FT**2
"""kg m^2 per slug ft^2."""
LBF = 4.4482216152605
"""N per lbf."""
SLUG_FT3 = SLUG / FT**3
"""kg/m^3 per slug/ft^3."""

INTEGRATORS: Mapping[str, int] = {
    "rectangular-euler": 1, "trapezoidal": 2, "adams-bashforth-2": 3, "adams-bashforth-3": 4, "adams-bashforth-4": 5,
}
"""Integrator names and their values in JSBSim's ``FGPropagate::eIntegrateType``."""

_INTEGRATOR_PROPERTIES = tuple(
    f"simulation/integrator/{kind}/{axis}" for kind in ("rate", "position") for axis in ("rotational", "translational")
)

# The surface properties a JSBSim aerodynamic table may read for each contract control, with the
# factor from the surface's own deflection (rad): JSBSim's convention moves the right aileron
# opposite to the left one. The -deg and -norm variants follow from the -rad one.
_SURFACE_BASES: Mapping[str, tuple[tuple[str, float], ...]] = {
    "de": (("fcs/elevator-pos", 1.0),),
    "da": (("fcs/left-aileron-pos", 1.0), ("fcs/right-aileron-pos", -1.0), ("fcs/aileron-pos", 1.0)),
    "dr": (("fcs/rudder-pos", 1.0),),
}
_MOMENT = {"de": "moments/m-aero-lbsft", "da": "moments/l-aero-lbsft", "dr": "moments/n-aero-lbsft"}
# Contract: +de gives a nose-down (negative) pitching moment, +da a positive rolling moment, +dr a
# negative yawing moment.
_CONTRACT_MOMENT_SIGN = {"de": -1.0, "da": 1.0, "dr": -1.0}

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
_TRIM_TOLERANCE = {"linear": 1e-6, "angular": 1e-7}
"""Largest residual of a trim: m/s^2 for udot, vdot, wdot; rad/s^2 for pdot, qdot, rdot."""


def installed_aircraft() -> list[str]:
    """Names of the aircraft shipped with the installed JSBSim package (``f16``, ``c172p`` ...)."""
    folder = os.path.join(jsbsim.get_default_root_dir(), "aircraft")
    return sorted(
        name for name in os.listdir(folder) if os.path.isfile(os.path.join(folder, name, f"{name}.xml"))
    )


class JSBSimTruth(TruthSimulator):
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
    alpha_range, beta_range : (min, max) rad covered by every aerodynamic table in alpha and beta;
        leaving them is a departure.
    control_limits : control -> (min, max) deflection, rad, contract signs (from the aircraft's own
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
        self.name = f"jsbsim:{aircraft}"
        self.pitch_hold = bool(pitch_hold)
        self.rate_hz = float(rate_hz)
        self.integrator = integrator
        self.pitch_hold_wn = float(pitch_hold_wn)
        self.pitch_hold_zeta = float(pitch_hold_zeta)

        root = jsbsim.get_default_root_dir()
        source = os.path.join(root, "aircraft", aircraft)
        config = ET.parse(os.path.join(source, f"{aircraft}.xml")).getroot()
        aero = _section(config, "aerodynamics", source)
        read = _fcs_properties_read(aero)
        systems = _systems(config, source, os.path.join(root, "systems"))
        controls = [_section(config, "flight_control", source), _section(config, "autopilot", source), *systems.values()]
        limits: dict[str, tuple[float, float]] = {}
        for section in controls:
            for prop, (lo, hi) in _surface_limits(section).items():
                old = limits.get(prop, (-math.inf, math.inf))
                limits[prop] = (max(old[0], lo), min(old[1], hi))
        self._surfaces = _surface_writes(aircraft, read, limits)
        written = {prop for writes in self._surfaces.values() for prop, _, _ in writes["props"]}
        # JSBSim derives |deflection| itself from the standard surfaces.
        derived = {f"fcs/mag-{base[4:]}-rad" for bases in _SURFACE_BASES.values() for base, _ in bases}
        held = {prop: 0.0 for prop in sorted(read - written - derived)}
        # Systems that drive a surface or a held property are flight controls by another name.
        dropped = {index for index, section in systems.items() if _outputs(section) & (written | set(held))}
        self._throttle_max = _throttle_max(config, os.path.join(root, "engine"))
        self.alpha_range = _table_range(aero, "alpha", (-math.pi / 2, math.pi / 2))
        self.beta_range = _table_range(aero, "beta", (-math.pi / 2, math.pi / 2))

        jsbsim.FGJSBBase().debug_lvl = 0  # JSBSim's banner and load messages would litter the CLI's output
        # The folder lives as long as the simulator: JSBSim reads the canonical initial condition
        # from it before every trim evaluation and flight.
        self._workdir = tempfile.TemporaryDirectory(prefix="sidplan-jsbsim-")
        tmp = self._workdir.name
        _write_bare_airframe(source, aircraft, tmp, declared=set(read) | written, drop_systems=dropped)
        self._canonical_ic = os.path.join(tmp, "canonical-ic.xml")
        planet = os.path.join(tmp, "planet.xml")
        for path, text in ((self._canonical_ic, _CANONICAL_IC_XML), (planet, _PLANET_XML)):
            with open(path, "w", encoding="utf-8") as fh:
                fh.write(text)
        fdm = jsbsim.FGFDMExec(tmp)
        fdm.set_debug_level(0)
        fdm.set_engine_path(os.path.join(root, "engine"))
        fdm.set_systems_path(os.path.join(root, "systems"))
        if not fdm.load_model(aircraft):
            raise SimulationError(f"JSBSim could not load the bare-airframe copy of aircraft '{aircraft}'")
        if not fdm.load_planet(planet, False):
            raise SimulationError("JSBSim refused the non-rotating planet definition")
        fdm.disable_output()
        self._fdm = fdm
        self._nodes: dict[str, Any] = {}

        unknown = sorted(set(hold or {}) - set(held))
        if unknown:
            raise ConfigError(
                f"hold: {', '.join(unknown)} is not a fixed control property of '{aircraft}' "
                f"(its tables read these besides elevator, aileron and rudder: {', '.join(held) or 'none'})"
            )
        held.update({prop: float(value) for prop, value in (hold or {}).items()})
        self.hold = held
        self._n_engines = fdm.get_propulsion().get_num_engines()

        # A first IC run loads the tanks into the mass properties, which the very first one lacks.
        self._reset()
        self._set_ic(3000.0 / FT, 100.0 / FT, math.radians(2.0), 0.0)
        self._run_ic()
        self._signs = self._probe_signs()
        self.control_limits = {
            ch: tuple(sorted(self._signs[ch] * lim for lim in self._surfaces[ch]["limits"]))
            for ch in self._surfaces
        }
        self.aircraft = self._read_aircraft(fdm.get_model_name() or aircraft)

    # ------------------------------------------------------------------ pickling (parallel runs)

    def __getstate__(self) -> dict[str, Any]:
        # An FGFDMExec cannot be pickled; a copy rebuilds its own from the same arguments.
        return dict(self._init_args)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state.pop("aircraft"), **state)

    def __repr__(self) -> str:
        return f"JSBSimTruth({self._init_args['aircraft']!r}, pitch_hold={self.pitch_hold}, rate_hz={self.rate_hz})"

    # ------------------------------------------------------------------ public interface

    def trim(self, condition: Condition) -> TrimPoint:
        """Trim for steady wings-level flight at ``condition``.

        Solves throttle, elevator and alpha (or airspeed, at a given alpha) for zero ``udot``,
        ``wdot``, ``qdot`` and sideslip, aileron and rudder for zero ``vdot``, ``pdot``, ``rdot``,
        all from JSBSim's own accelerations at the initial condition (engine at its steady state).
        """
        fdm = self._fdm
        self._reset()
        h_ft = condition.altitude_m / FT
        self._set_ic(h_ft, 500.0, 0.0, 0.0)
        lo_a, hi_a = self.alpha_range
        if condition.alpha_rad is not None:
            alpha = float(condition.alpha_rad)
            if not lo_a < alpha < hi_a:
                raise ConfigError(
                    f"condition alpha {math.degrees(alpha):.2f} deg is outside the tables of '{self.name}' "
                    f"({math.degrees(lo_a):.1f}..{math.degrees(hi_a):.1f} deg)"
                )
            speed = self._speed_for_lift(h_ft, alpha)
        else:
            if condition.mach is not None:
                fdm["ic/mach"] = float(condition.mach)
                speed = fdm["ic/vt-fps"]
            else:
                speed = float(condition.airspeed_mps) / FT
            if not speed > 0.0:
                raise ConfigError(f"condition speed must be positive ({condition.describe()})")
            alpha = math.radians(3.0)

        de_lo, de_hi = self._surfaces["de"]["limits"]
        da_lo, da_hi = self._surfaces["da"]["limits"]
        dr_lo, dr_hi = self._surfaces["dr"]["limits"]
        b_lo, b_hi = self.beta_range
        free = alpha if condition.alpha_rad is None else speed
        free_bounds = (lo_a, hi_a) if condition.alpha_rad is None else (1.0, 5000.0)
        x0 = np.array([free, 0.0, 0.5 * self._throttle_max, 0.0, 0.0, 0.0])
        lower = np.array([free_bounds[0], de_lo, 0.0, b_lo, da_lo, dr_lo])
        upper = np.array([free_bounds[1], de_hi, self._throttle_max, b_hi, da_hi, dr_hi])
        # Surfaces without a range in the aircraft's own controls are still kept within +-1 rad.
        lower[[1, 4, 5]], upper[[1, 4, 5]] = np.maximum(lower[[1, 4, 5]], -1.0), np.minimum(upper[[1, 4, 5]], 1.0)
        x0 = np.clip(x0, lower + 1e-9, upper - 1e-9)

        def unpack(x: np.ndarray) -> tuple[float, float]:
            return (x[0], alpha) if condition.alpha_rad is not None else (speed, x[0])

        def residual(x: np.ndarray) -> np.ndarray:
            v_fps, a = unpack(x)
            acc = self._accelerations(h_ft, v_fps, a, x[3], {"de": x[1], "da": x[4], "dr": x[5]}, x[2])
            return _scaled(acc)

        scale = np.array([0.05 if condition.alpha_rad is None else 50.0, 0.05, 0.2, 0.02, 0.02, 0.02])
        sol = optimize.least_squares(
            residual, x0, bounds=(lower, upper), x_scale=scale, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=400
        )
        v_fps, a = unpack(sol.x)
        jsb = {"de": sol.x[1], "da": sol.x[4], "dr": sol.x[5]}
        acc = self._accelerations(h_ft, v_fps, a, sol.x[3], jsb, sol.x[2])
        self._check_trim(acc, condition, sol.x, lower, upper)
        thrust = fdm["forces/fbx-prop-lbs"] * LBF
        state = self._read_state_now()
        if condition.mach is not None and abs(fdm["velocities/mach"] - condition.mach) > 1e-9:
            raise SimulationError(
                f"the JSBSim trim drifted off the asked Mach {condition.mach} (got {fdm['velocities/mach']:.6f})"
            )
        return TrimPoint(
            condition=condition,
            state=state,
            controls={**{ch: self._signs[ch] * float(jsb[ch]) for ch in jsb}, "thrust": float(thrust)},
            rho=float(fdm["atmosphere/rho-slugs_ft3"] * SLUG_FT3),
            mach=float(fdm["velocities/mach"]),
        )

    def aero_coefficients(self, trim: TrimPoint, states: Mapping[str, np.ndarray], controls: Mapping[str, np.ndarray]
                          ) -> dict[str, np.ndarray]:
        """JSBSim's own body-axis aerodynamic coefficients ``CX CY CZ Cl Cm Cn`` about the CG, at the
        trim's altitude, for each of the points ``states`` (``V alpha beta p q r``, m/s, rad, rad/s)
        and ``controls`` (``de da dr``, rad, contract signs) give; arrays of one length, no integration."""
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

    def trim_residuals(self, trim: TrimPoint) -> dict[str, float]:
        """JSBSim's accelerations at ``trim``: ``udot vdot wdot`` (m/s^2) and ``pdot qdot rdot`` (rad/s^2)."""
        self._start(trim)
        acc = self._accelerations_now()
        return dict(zip(("udot", "vdot", "wdot", "pdot", "qdot", "rdot"), (float(v) for v in acc)))

    def pitch_hold_gains(self, trim: TrimPoint) -> tuple[float, float]:
        """Gains ``(k_alpha, k_q)`` of the pitch hold at ``trim``: ``de = k_alpha (alpha - alpha_trim) + k_q q``.

        rad/rad and rad/(rad/s), contract signs (positive: more alpha or pitch rate gives more
        nose-down elevator). Placed by Ackermann's formula on JSBSim's alpha-q short-period
        linearisation at ``trim`` for the poles ``s^2 + 2 zeta wn s + wn^2``.
        """
        return self._gains(trim, self._start(trim))

    def _gains(self, trim: TrimPoint, throttle: float) -> tuple[float, float]:
        """:meth:`pitch_hold_gains` once JSBSim is at ``trim`` with ``throttle``; leaves it there."""
        h_ft, v_fps = trim.state["h"] / FT, trim.state["V"] / FT
        alpha, beta = trim.state["alpha"], trim.state["beta"]
        jsb = {ch: self._signs[ch] * trim.controls[ch] for ch in ("de", "da", "dr")}
        step = 1e-4  # rad, rad/s and rad: small against the tables' breakpoint spacing

        def rates(d_alpha: float, q: float, d_de: float) -> np.ndarray:
            """(alphadot, qdot) at the trim with alpha, q and the elevator perturbed, rad/s and rad/s^2."""
            self._set_ic(h_ft, v_fps, alpha + d_alpha, beta, pqr=(0.0, q, 0.0))
            self._set_controls(dict(jsb, de=jsb["de"] + self._signs["de"] * d_de), throttle)
            self._run_ic()
            fdm = self._fdm
            u, w = fdm["velocities/u-fps"], fdm["velocities/w-fps"]
            udot, wdot = fdm["accelerations/udot-ft_sec2"], fdm["accelerations/wdot-ft_sec2"]
            return np.array([(u * wdot - w * udot) / (u * u + w * w), fdm["accelerations/qdot-rad_sec2"]])

        base = rates(0.0, 0.0, 0.0)
        a = np.column_stack([(rates(step, 0.0, 0.0) - base) / step, (rates(0.0, step, 0.0) - base) / step])
        b = (rates(0.0, 0.0, step) - base) / step
        self._set_ic(h_ft, v_fps, alpha, beta, phi=trim.state["phi"], psi=trim.state["psi"],
                     pqr=(trim.state["p"], trim.state["q"], trim.state["r"]))
        self._set_controls(jsb, throttle)
        self._run_ic()
        controllability = np.column_stack([b, a @ b])
        if abs(np.linalg.det(controllability)) < 1e-12:
            raise SimulationError(
                f"the pitch hold cannot be placed: the elevator of '{self.name}' has no pitch authority at this trim"
            )
        wn, zeta = self.pitch_hold_wn, self.pitch_hold_zeta
        k = np.linalg.solve(controllability.T, np.array([0.0, 1.0])) @ (a @ a + 2.0 * zeta * wn * a + wn**2 * np.eye(2))
        # Ackermann's formula gives de = -k x for the deviation x = (alpha - alpha_trim, q).
        return float(-k[0]), float(-k[1])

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
        writes = {ch: [(self._node(p), gain, norm) for p, gain, norm in self._surfaces[ch]["props"]] for ch in self._surfaces}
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
                self._write_surface(writes[ch], self._signs[ch] * flown[-1], self._surfaces[ch]["limits"])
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

    def _run_ic(self) -> None:
        # The second IC run sees the engine at the steady state the first one's throttle reaches.
        fdm = self._fdm
        fdm.run_ic()
        fdm.get_propulsion().get_steady_state()
        fdm.run_ic()

    def _set_controls(self, jsb: Mapping[str, float], throttle: float) -> None:
        for ch, value in jsb.items():
            self._write_surface(
                [(self._node(p), g, norm) for p, g, norm in self._surfaces[ch]["props"]], value, self._surfaces[ch]["limits"]
            )
        for i in range(self._n_engines):
            self._fdm[f"fcs/throttle-cmd-norm[{i}]"] = throttle

    @staticmethod
    def _write_surface(writes: list[tuple[Any, float, bool]], value: float, limits: tuple[float, float]) -> None:
        """Write a surface's own deflection (rad, JSBSim sign) into every property the tables read."""
        for node, gain, norm in writes:
            if norm:
                node.set_double_value(gain * value / (limits[1] if value >= 0.0 else -limits[0]))
            else:
                node.set_double_value(gain * value)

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

    def _speed_for_lift(self, h_ft: float, alpha: float) -> float:
        """A first guess of the level-flight speed at ``alpha`` (ft/s) from the lift JSBSim gives there."""
        fdm = self._fdm
        v_fps = 500.0
        for _ in range(4):
            self._set_ic(h_ft, v_fps, alpha, 0.0)
            self._set_controls({"de": 0.0, "da": 0.0, "dr": 0.0}, 0.5 * self._throttle_max)
            fdm.run_ic()
            weight = fdm["inertia/weight-lbs"]
            lift = -fdm["forces/fbz-aero-lbs"] * math.cos(alpha) + fdm["forces/fbx-aero-lbs"] * math.sin(alpha)
            if not lift > 0.0:
                raise ConfigError(
                    f"'{self.name}' makes no lift at alpha {math.degrees(alpha):.2f} deg; it cannot fly level there"
                )
            v_fps *= math.sqrt(weight / lift)
        return v_fps

    def _check_trim(self, acc: np.ndarray, condition: Condition, x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        names = ("udot", "vdot", "wdot", "pdot", "qdot", "rdot")
        bad = [
            f"{names[i]} = {acc[i]:.3g} {'m/s^2' if i < 3 else 'rad/s^2'}"
            for i in range(6)
            if abs(acc[i]) > (_TRIM_TOLERANCE["linear"] if i < 3 else _TRIM_TOLERANCE["angular"])
        ]
        if bad:
            free = "alpha" if condition.alpha_rad is None else "airspeed"
            which = (free, "elevator", "throttle", "sideslip", "aileron", "rudder")
            pinned = [which[i] for i in range(6) if x[i] <= lower[i] + 1e-9 or x[i] >= upper[i] - 1e-9]
            raise SimulationError(
                f"'{self.name}' cannot be trimmed at {condition.describe()}: residual {', '.join(bad)}"
                + (f" with {', '.join(pinned)} at its limit" if pinned else "")
                + "; choose another condition"
            )

    def _read_state_now(self) -> dict[str, float]:
        fdm = self._fdm
        return {
            "V": fdm["velocities/vt-fps"] * FT, "alpha": fdm["aero/alpha-rad"], "beta": fdm["aero/beta-rad"],
            "p": fdm["velocities/p-rad_sec"], "q": fdm["velocities/q-rad_sec"], "r": fdm["velocities/r-rad_sec"],
            "phi": fdm["attitude/phi-rad"], "theta": fdm["attitude/theta-rad"],
            "psi": _wrap(fdm["attitude/psi-rad"]), "h": fdm["position/h-sl-ft"] * FT,
        }

    def _start(self, trim: TrimPoint, dt: float | None = None) -> float:
        """Reset JSBSim to ``trim``: state, surfaces, and the throttle that gives the trim's thrust (returned)."""
        s = trim.state
        self._reset(dt=dt)
        h_ft, v_fps = s["h"] / FT, s["V"] / FT
        jsb = {ch: self._signs[ch] * trim.controls[ch] for ch in ("de", "da", "dr")}
        target = trim.controls["thrust"] / LBF

        def excess(throttle: float) -> float:
            self._set_ic(h_ft, v_fps, s["alpha"], s["beta"], phi=s["phi"], psi=s["psi"], pqr=(s["p"], s["q"], s["r"]))
            self._set_controls(jsb, throttle)
            self._run_ic()
            return self._fdm["forces/fbx-prop-lbs"] - target

        low, high = excess(0.0), excess(self._throttle_max)
        if not low <= 0.0 <= high:
            raise SimulationError(
                f"the trim's thrust {trim.controls['thrust']:.0f} N is outside what the engine of '{self.name}' "
                f"gives there ({low * LBF + trim.controls['thrust']:.0f}..{high * LBF + trim.controls['thrust']:.0f} N)"
            )
        throttle = optimize.brentq(excess, 0.0, self._throttle_max, xtol=1e-13, rtol=1e-13)
        excess(throttle)
        return throttle

    def _probe_signs(self) -> dict[str, float]:
        """Contract sign of each control: +1 where JSBSim's positive deflection already gives the contract's moment."""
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
                    f"({', '.join(p for p, _, _ in self._surfaces[ch]['props'])}) move no aerodynamic moment; "
                    "its tables read the control through properties the bare airframe does not drive"
                )
            signs[ch] = 1.0 if slope * _CONTRACT_MOMENT_SIGN[ch] > 0.0 else -1.0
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
        """The contract's channels (SI, rad) from the recorded JSBSim columns."""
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


# ---------------------------------------------------------------------- reading the aircraft XML

def _section(config: ET.Element, tag: str, folder: str) -> ET.Element:
    """A top-level section of an aircraft file, following its ``file=`` reference if it has one."""
    element = config.find(tag)
    if element is None:
        return ET.Element(tag)
    ref = element.get("file")
    if ref:
        path = os.path.join(folder, ref if ref.endswith(".xml") else f"{ref}.xml")
        return ET.parse(path).getroot() if os.path.isfile(path) else ET.Element(tag)
    return element


def _fcs_properties_read(aero: ET.Element) -> set[str]:
    """``fcs/`` properties the aerodynamics read (surface positions and the like)."""
    found = set()
    for el in aero.iter():
        if el.tag in ("property", "independentVar") and el.text:
            name = el.text.strip().lstrip("-")
            if name.startswith("fcs/"):
                found.add(name)
    return found


def _systems(config: ET.Element, folder: str, systems_dir: str) -> dict[int, ET.Element]:
    """The aircraft's ``<system>`` sections by position among them, read from their files where referenced."""
    found = {}
    for index, element in enumerate(config.findall("system")):
        ref = element.get("file")
        if not ref:
            found[index] = element
            continue
        name = ref if ref.endswith(".xml") else f"{ref}.xml"
        # JSBSim looks in the aircraft's Systems folder, the aircraft folder, then its systems path.
        for path in (os.path.join(folder, "Systems", name), os.path.join(folder, name), os.path.join(systems_dir, name)):
            if os.path.isfile(path):
                found[index] = ET.parse(path).getroot()
                break
    return found


def _outputs(section: ET.Element) -> set[str]:
    """Properties the components of a flight-control or system section write."""
    written = set()
    for component in section.iter():
        written.update(el.text.strip() for el in component.findall("output") if el.text)
        if component.tag not in ("channel", "system", "flight_control", "autopilot") and component.get("name"):
            written.add(component.get("name").strip())
    return written


def _surface_limits(fcs: ET.Element) -> dict[str, tuple[float, float]]:
    """Deflection ranges (rad, JSBSim sign) the aircraft's own flight-control system gives its ``-rad`` outputs."""
    limits: dict[str, tuple[float, float]] = {}
    for component in fcs.iter():
        targets = [el.text.strip() for el in component.findall("output") if el.text]
        if component.get("name"):
            targets.append(component.get("name").strip())
        targets = [t for t in targets if t.endswith("-rad")]
        scaled = component.tag == "aerosurface_scale"
        bounds = component.find("range") if scaled else component.find("clipto")
        if not targets or bounds is None:
            continue
        try:
            lo, hi = float(bounds.findtext("min")), float(bounds.findtext("max"))
            # an aerosurface_scale's gain multiplies its range (degrees to radians, often)
            gain = float(component.findtext("gain", "1")) if scaled else 1.0
        except (TypeError, ValueError):
            continue  # a range given by properties is not a fixed limit
        lo, hi = sorted((gain * lo, gain * hi))
        for target in targets:
            old = limits.get(target, (-math.inf, math.inf))
            limits[target] = (max(old[0], lo), min(old[1], hi))
    return limits


def _surface_writes(aircraft: str, read: set[str], limits: Mapping[str, tuple[float, float]]) -> dict[str, dict[str, Any]]:
    """For each contract control, the properties to write ``(property, gain, is_norm)`` and its range (rad)."""
    surfaces = {}
    for ch, bases in _SURFACE_BASES.items():
        props: list[tuple[str, float, bool]] = []
        lo, hi = -math.inf, math.inf
        for base, gain in bases:
            rad = f"{base}-rad"
            variants = ((rad, gain, False), (f"{base}-deg", gain * 180.0 / math.pi, False), (f"{base}-norm", gain, True))
            used = [v for v in variants if v[0] in read]
            if used and rad in limits:
                own = limits[rad] if gain > 0 else (-limits[rad][1], -limits[rad][0])
                lo, hi = max(lo, own[0]), min(hi, own[1])
            props.extend(used)
        if not props:
            raise ConfigError(
                f"JSBSim aircraft '{aircraft}': its aerodynamic tables read no {ch} surface property "
                f"({', '.join(b + '-rad' for b, _ in bases)}); the bare airframe cannot drive it"
            )
        if any(norm for _, _, norm in props) and not (math.isfinite(lo) and math.isfinite(hi)):
            raise ConfigError(
                f"JSBSim aircraft '{aircraft}': its tables read the {ch} surface normalised but its "
                "flight-control system gives no fixed deflection range to convert from radians"
            )
        surfaces[ch] = {"props": props, "limits": (lo, hi)}
    return surfaces


def _throttle_max(config: ET.Element, engine_dir: str) -> float:
    """Largest throttle setting: 2 for turbines whose afterburner takes throttle 1..2 (JSBSim ``augmethod`` 2), else 1."""
    top = 1.0
    propulsion = config.find("propulsion")
    for engine in [] if propulsion is None else propulsion.findall("engine"):
        path = os.path.join(engine_dir, f"{engine.get('file', '')}.xml")
        if not os.path.isfile(path):
            continue
        spec = ET.parse(path).getroot()
        if spec.findtext("augmented", "0").strip() == "1" and spec.findtext("augmethod", "0").strip() == "2":
            top = 2.0
    return top


def _table_range(aero: ET.Element, angle: str, default: tuple[float, float]) -> tuple[float, float]:
    """The span of ``aero/<angle>-rad`` (or ``-deg``) every aerodynamic table covers, rad."""
    lo, hi = -math.inf, math.inf
    for table in aero.iter("table"):
        variables = table.findall("independentVar")
        data = table.findall("tableData")
        if not data or not data[0].text:
            continue
        rows = [line.split() for line in data[0].text.strip().splitlines() if line.strip()]
        for var in variables:
            name = (var.text or "").strip()
            if name not in (f"aero/{angle}-rad", f"aero/{angle}-deg"):
                continue
            lookup = var.get("lookup", "row")
            try:
                if lookup == "table":
                    points = [float(d.get("breakPoint")) for d in data]
                elif lookup == "column":
                    points = [float(v) for v in rows[0]]
                elif any(v.get("lookup") == "column" for v in variables):
                    points = [float(r[0]) for r in rows[1:]]
                else:
                    points = [float(r[0]) for r in rows]
            except (TypeError, ValueError, IndexError):
                continue
            if name.endswith("-deg"):
                points = [math.radians(p) for p in points]
            lo, hi = max(lo, min(points)), min(hi, max(points))
    return (lo, hi) if lo < hi else default


def _write_bare_airframe(source: str, aircraft: str, tmp: str, *, declared: set[str], drop_systems: set[int]) -> None:
    """Copy the aircraft folder into ``tmp/aircraft`` with its flight controls replaced by bare declarations.

    The autopilot and the systems numbered in ``drop_systems`` go (they would fight the surfaces),
    and so do input and output sections (they would open sockets or write files).
    """
    target = os.path.join(tmp, "aircraft", aircraft)
    shutil.copytree(source, target)
    tree = ET.parse(os.path.join(source, f"{aircraft}.xml"))
    config = tree.getroot()
    for index, element in enumerate(config.findall("system")):
        if index in drop_systems:
            config.remove(element)
    position = len(config)
    for tag in ("flight_control", "autopilot", "input", "output"):
        for element in config.findall(tag):
            if tag == "flight_control":
                position = list(config).index(element)
            config.remove(element)
    bare = ET.Element("flight_control", name="sidplan bare airframe: surfaces written directly")
    for prop in sorted(declared):
        ET.SubElement(bare, "property").text = prop
    config.insert(min(position, len(config)), bare)
    tree.write(os.path.join(target, f"{aircraft}.xml"), encoding="utf-8", xml_declaration=True)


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


def _scaled(acc: np.ndarray) -> np.ndarray:
    # Angular accelerations weighted by 10 m so both kinds weigh alike in the trim's least squares.
    return np.concatenate([acc[:3], 10.0 * acc[3:]])


def _wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)
