"""Every aircraft the installed JSBSim ships, as a sidplan truth: does it trim and fly right?

Run as ``.venv/bin/python benchmarks/jsbsim_aircraft.py [NAME ...]`` (all installed aircraft when
no name is given). For each aircraft it prints

- whether a bare airframe can be made (else the reason it is refused);
- whether it trims at its default condition (``sid.truth.jsbsim.conditions``), and at what alpha;
- the response signs: the body rate 0.2 s after a step of each control (before the short period
  or Dutch roll turns it round), against a flight without it (+de must give -q, +da +p, +dr -r);
  the step is a quarter of the surface's range, at most 0.02 rad;
- the integrator check: the RMS difference of p, q, r over a 4 s flight with smooth doublets in
  every control at 120 Hz (the default) against the same flight at 1000 Hz, relative to their
  RMS;
- the wall time per simulated second of a 10 s flight at 120 Hz (50 Hz samples).

The summary counts the aircraft trimmed and flown with all three signs right.
"""
from __future__ import annotations

import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

import numpy as np

from sid.flight.condition import Condition
from sid.errors import SidplanError
from sid.truth.jsbsim import JSBSimTruth, installed_aircraft

RATE_HZ = 50.0
_SIGN_CHECK = {"de": ("q", -1.0), "da": ("p", 1.0), "dr": ("r", -1.0)}


def smooth_doublet(t: np.ndarray, start: float, width: float, amplitude: float) -> np.ndarray:
    """One sine period of ``2 width`` s from ``start`` (rad)."""
    phase = (t - start) / (2.0 * width)
    return np.where((phase >= 0.0) & (phase <= 1.0), amplitude * np.sin(2.0 * np.pi * phase), 0.0)


def step_size(sim: JSBSimTruth, ch: str) -> float:
    lo, hi = sim.control_limits[ch]
    return min(0.02, 0.25 * min(-lo if math.isfinite(lo) else 1.0, hi if math.isfinite(hi) else 1.0))


def signs(sim: JSBSimTruth, trim) -> dict[str, float]:
    """Body-rate change (rad/s) 0.2 s after a step of each control, times the sign it must have."""
    t = np.arange(0.0, 0.7 + 1e-9, 1.0 / RATE_HZ)
    base = sim.fly_clean({"t": t}, trim)
    found = {}
    for ch, (rate, sign) in _SIGN_CHECK.items():
        out = sim.fly_clean({"t": t, ch: np.where(t >= 0.5, step_size(sim, ch), 0.0)}, trim)
        found[ch] = sign * float(out[rate][-1] - base[rate][-1])
    return found


def integrator_error(aircraft: str, trim, sim: JSBSimTruth) -> float:
    """Relative RMS difference of p, q, r at 120 Hz against 1000 Hz (smooth doublets in every control)."""
    t = np.arange(0.0, 4.0 + 1e-9, 1.0 / 100.0)
    inputs = {"t": t, **{ch: smooth_doublet(t, 0.5 + i, 0.5, 0.5 * step_size(sim, ch)) for i, ch in enumerate(_SIGN_CHECK)}}
    coarse = sim.fly_clean(inputs, trim)
    fine = JSBSimTruth(aircraft, rate_hz=1000.0).fly_clean(inputs, trim)
    num = sum(np.sum((coarse[k] - fine[k]) ** 2) for k in "pqr")
    den = sum(np.sum(fine[k] ** 2) for k in "pqr")
    return float(math.sqrt(num / den))


def wall_per_second(sim: JSBSimTruth, trim) -> float:
    t = np.arange(0.0, 10.0 + 1e-9, 1.0 / RATE_HZ)
    start = time.perf_counter()
    sim.fly_clean({"t": t}, trim)
    return (time.perf_counter() - start) / 10.0


def row(name: str) -> tuple[str, bool]:
    """One aircraft's line of the table, and whether it trimmed and flew with all signs right."""
    try:
        sim = JSBSimTruth(name)
    except SidplanError as err:
        return f"{name:16s} refused: {err}", False
    d = sim.default_condition
    try:
        trim = sim.trim(Condition(d.altitude_m, airspeed_mps=d.airspeed_mps))
    except SidplanError as err:
        return f"{name:16s} no trim at {d.altitude_m:g} m {d.airspeed_mps:g} m/s: {str(err)[:150]}", False
    where = f"{d.altitude_m:g} m {d.airspeed_mps:g} m/s, alpha {math.degrees(trim.state['alpha']):.1f} deg"
    try:
        found = signs(sim, trim)
        error = integrator_error(name, trim, sim)
        wall = wall_per_second(sim, trim)
    except SidplanError as err:
        return f"{name:16s} {where:34s} flight failed: {str(err)[:150]}", False
    right = all(v > 0.0 for v in found.values())
    cells = " ".join(f"{v:9.2e}" for v in found.values())
    return f"{name:16s} {where:34s} {cells} {error:9.1e} {1e3 * wall:6.1f}{'' if right else '  WRONG SIGN'}", right


def main(names: list[str]) -> None:
    flown_right = []
    print(f"{'aircraft':16s} {'trim at default':34s} {'-dq/+de':>9s} {'dp/+da':>9s} {'-dr/+dr':>9s} {'integr.':>9s} {'ms/s':>6s}")
    for name in names:
        # Each aircraft in a process of its own: JSBSim aborts the process on some model errors.
        with ProcessPoolExecutor(max_workers=1) as pool:
            try:
                line, right = pool.submit(row, name).result()
            except BrokenProcessPool:
                line, right = f"{name:16s} JSBSim aborted the process", False
        print(line, flush=True)
        if right:
            flown_right.append(name)
    print(f"\n{len(flown_right)} of {len(names)} aircraft trimmed at their default and flown with all three signs right:")
    print("  " + " ".join(flown_right))


if __name__ == "__main__":
    main(sys.argv[1:] or installed_aircraft())
