"""Trimming a JSBSim bare airframe, and starting a flight from a trim.

Steady wings-level flight is solved with the throttle (propeller and jet engines alike, the engine
at its steady state), the elevator and alpha (or airspeed, at a given alpha), and with sideslip,
aileron and rudder for the lateral balance, all from JSBSim's own accelerations.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from sid.flight.condition import Condition, TrimPoint
from sid.errors import ConfigError, SimulationError
from sid.truth.jsbsim.airframe import FT, LBF, SLUG_FT3

TRIM_TOLERANCE = {"linear": 1e-6, "angular": 1e-7}
"""Largest residual of a trim: m/s^2 for udot, vdot, wdot; rad/s^2 for pdot, qdot, rdot."""


class Trimming:
    """The trim and start of :class:`~sid.truth.jsbsim.JSBSimTruth` (which provides the JSBSim plumbing)."""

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

        de_lo, de_hi = self.airframe.channel_limits["de"]
        da_lo, da_hi = self.airframe.channel_limits["da"]
        dr_lo, dr_hi = self.airframe.channel_limits["dr"]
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

    def trim_residuals(self, trim: TrimPoint) -> dict[str, float]:
        """JSBSim's accelerations at ``trim``: ``udot vdot wdot`` (m/s^2) and ``pdot qdot rdot`` (rad/s^2)."""
        self._start(trim)
        acc = self._accelerations_now()
        return dict(zip(("udot", "vdot", "wdot", "pdot", "qdot", "rdot"), (float(v) for v in acc)))

    def pitch_hold_gains(self, trim: TrimPoint) -> tuple[float, float]:
        """Gains ``(k_alpha, k_q)`` of the pitch hold at ``trim``: ``de = k_alpha (alpha - alpha_trim) + k_q q``.

        rad/rad and rad/(rad/s), the record's signs (positive: more alpha or pitch rate gives more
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
            if abs(acc[i]) > (TRIM_TOLERANCE["linear"] if i < 3 else TRIM_TOLERANCE["angular"])
        ]
        if bad:
            free = "alpha" if condition.alpha_rad is None else "airspeed"
            which = (free, "elevator", "throttle", "sideslip", "aileron", "rudder")
            near = 1e-6 * np.nan_to_num(upper - lower, nan=0.0, posinf=0.0)  # the solver stops within its tolerance of a bound
            pinned = [which[i] for i in range(6) if x[i] <= lower[i] + near[i] or x[i] >= upper[i] - near[i]]
            raise SimulationError(
                f"'{self.name}' cannot be trimmed at {condition.describe()}: residual {', '.join(bad)}"
                + (f" with {', '.join(pinned)} at its limit" if pinned else "")
                + "; choose another condition"
            )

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

    def _read_state_now(self) -> dict[str, float]:
        fdm = self._fdm
        return {
            "V": fdm["velocities/vt-fps"] * FT, "alpha": fdm["aero/alpha-rad"], "beta": fdm["aero/beta-rad"],
            "p": fdm["velocities/p-rad_sec"], "q": fdm["velocities/q-rad_sec"], "r": fdm["velocities/r-rad_sec"],
            "phi": fdm["attitude/phi-rad"], "theta": fdm["attitude/theta-rad"],
            "psi": _wrap(fdm["attitude/psi-rad"]), "h": fdm["position/h-sl-ft"] * FT,
        }


def _scaled(acc: np.ndarray) -> np.ndarray:
    # Angular accelerations weighted by 10 m so both kinds weigh alike in the trim's least squares.
    return np.concatenate([acc[:3], 10.0 * acc[3:]])


def _wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)
