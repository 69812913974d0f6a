"""Truth simulators on our own 6-DOF dynamics (:mod:`sid.flight.dynamics`) with any aerodynamic model."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from sid.flight import dynamics
from sid.model.aero import AeroModel
from sid.flight.aircraft import Aircraft
from sid.flight.condition import Condition, TrimPoint
from sid.errors import SimulationError
from sid.model.spec import STATES
from sid.truth.base import TruthSimulator, deviation_inputs


class OwnDynamicsTruth(TruthSimulator):
    """Our own dynamics with an :class:`~sid.model.aero.AeroModel`; thrust held at trim.

    Parameters
    ----------
    aero : the aerodynamic model.
    aircraft : mass, inertia and geometry.
    max_step : longest RK4 step, s; each sample interval is split into enough equal steps.
    """

    name = "own-dynamics"

    def __init__(self, aero: AeroModel, aircraft: Aircraft, *, max_step: float = 0.02) -> None:
        self.aero = aero
        self.aircraft = aircraft
        self.max_step = max_step

    def trim(self, condition: Condition) -> TrimPoint:
        trim = dynamics.trim(self.aero, self.aircraft, condition)
        # The solver extrapolates the tables: a trim it finds outside them is no trim of this aircraft.
        ranges = {"alpha": (trim.state["alpha"], getattr(self.aero, "alpha_range", None))}
        for surface, (grid, _) in getattr(self.aero, "controls", {}).items():
            ranges[surface] = (trim.controls[surface], (float(grid[0]), float(grid[-1])))
        for name, (value, valid) in ranges.items():
            if valid is not None and not valid[0] <= value <= valid[1]:
                raise SimulationError(
                    f"the {self.name} aircraft cannot be trimmed at {condition.describe()}: it would need {name} "
                    f"{np.degrees(value):.1f} deg, outside its tables ({np.degrees(valid[0]):.1f}..{np.degrees(valid[1]):.1f} deg); "
                    "choose another condition"
                )
        return trim

    def fly_clean(
        self,
        inputs: Mapping[str, np.ndarray],
        trim: TrimPoint,
        *,
        turbulence: Any = None,
        rng: np.random.Generator | None = None,
    ) -> dict[str, np.ndarray]:
        t, deviations = deviation_inputs(inputs)
        controls = {ch: trim.controls[ch] + deviations[ch] for ch in deviations}
        controls["thrust"] = np.full_like(t, trim.controls["thrust"])
        extra = {}
        if turbulence is not None:
            gusts = turbulence.body_gusts(t, trim.state["V"], np.random.default_rng(rng))
            extra = dict(zip(dynamics.GUSTS, gusts.T))
        x0 = np.array([trim.state[s] for s in STATES])
        substeps = max(1, int(np.ceil((t[1] - t[0]) / self.max_step - 1e-6)))
        traj = dynamics.simulate(self.aero, self.aircraft, x0, t, controls, rho=trim.rho, extra=extra, substeps=substeps)
        if traj.diverged[0]:
            first = int(np.argmax(~np.isfinite(traj.states[0, :, 0])))
            raise SimulationError(
                f"the {self.name} aircraft departed at t = {t[first]:.2f} s (alpha, speed or pitch left the "
                f"envelope); reduce the maneuver's amplitude or change the condition ({trim.condition.describe()})"
            )
        for name, valid in (("alpha", self.aero.alpha_range), ("beta", self.aero.beta_range)):
            if valid is None:
                continue
            lo, hi = valid
            angle = traj.outputs[name][0]
            outside = (angle < lo) | (angle > hi)
            if outside.any():
                k = int(np.argmax(outside))
                raise SimulationError(
                    f"{name} left the table range {np.degrees(lo):.0f}..{np.degrees(hi):.0f} deg at t = {t[k]:.2f} s "
                    f"({np.degrees(angle[k]):.1f} deg); reduce the maneuver's amplitude"
                )
        out = {"t": t}
        out.update({name: values[0] for name, values in traj.outputs.items()})
        out["rho"] = np.full_like(t, trim.rho)
        return out
