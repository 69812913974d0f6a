"""Speed and integration accuracy of the JSBSim truth aircraft.

Run as ``.venv/bin/python benchmarks/jsbsim_truth.py``. Prints

- the wall time of one 10 s flight of the F-16 bare airframe at 120 Hz (zero input, and a roll
  doublet with the pitch hold at Hall, Gupta and Tyler's 17.5 deg alpha);
- the roll-rate RMS difference of a 10 s flight with aileron and rudder doublets flown at 100 Hz,
  relative to the RMS roll rate, against the same flight at 1000 Hz: JSBSim's default integrators
  (rectangular Euler for the rotational rates) against Adams-Bashforth 3 for all four integrations,
  the bridge's default. Smooth (one-sine-period) doublets show the integrators' own error; square
  doublets add the error of a multistep method stepping over a discontinuous input.
"""
from __future__ import annotations

import math
import time

import numpy as np

from sid.flight.condition import Condition
from sid.truth.jsbsim import JSBSimTruth


def doublet(t: np.ndarray, start: float, width: float, amplitude: float) -> np.ndarray:
    """A square doublet (rad): +amplitude for ``width`` s from ``start``, then -amplitude for ``width`` s."""
    return amplitude * (((t >= start) & (t < start + width)).astype(float) - ((t >= start + width) & (t < start + 2 * width)))


def smooth_doublet(t: np.ndarray, start: float, width: float, amplitude: float) -> np.ndarray:
    """One sine period of ``2 width`` s from ``start`` (rad): a doublet without discontinuities."""
    phase = (t - start) / (2.0 * width)
    return np.where((phase >= 0.0) & (phase <= 1.0), amplitude * np.sin(2.0 * np.pi * phase), 0.0)


def wall_time(sim: JSBSimTruth, inputs: dict[str, np.ndarray], trim, repeats: int = 5) -> float:
    """Best wall time of ``repeats`` flights, s."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        sim.fly_clean(inputs, trim)
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    t120 = np.arange(0.0, 10.0 + 1e-9, 1.0 / 120.0)
    level = Condition(altitude_m=4572.0, mach=0.6)
    sim = JSBSimTruth(rate_hz=120.0)
    trim = sim.trim(level)
    alpha_deg = math.degrees(trim.state["alpha"])
    print(f"F-16 bare airframe, {level.describe()}: V {trim.state['V']:.1f} m/s, alpha {alpha_deg:.2f} deg")
    print(f"  10 s flight at 120 Hz, zero input:        {1e3 * wall_time(sim, {'t': t120}, trim):6.1f} ms")
    held = JSBSimTruth(pitch_hold=True, rate_hz=120.0)
    seed = held.trim(Condition(altitude_m=4572.0, alpha_rad=math.radians(17.5)))
    roll = {"t": t120, "da": doublet(t120, 1.0, 1.0, 0.05)}
    print(f"  10 s flight at 120 Hz, pitch hold at 17.5 deg, roll doublet: {1e3 * wall_time(held, roll, seed):6.1f} ms")

    t100 = np.arange(0.0, 10.0 + 1e-9, 1.0 / 100.0)
    print("roll-rate RMS error at 100 Hz against 1000 Hz, relative to the RMS roll rate:")
    for label, shape in (("smooth doublets", smooth_doublet), ("square doublets", doublet)):
        inputs = {"t": t100, "da": shape(t100, 1.0, 1.0, 0.05), "dr": shape(t100, 5.0, 1.0, 0.05)}
        reference = JSBSimTruth(rate_hz=1000.0).fly_clean(inputs, trim)["p"]
        scale = float(np.sqrt(np.mean(reference**2)))
        for integrator in ("jsbsim-default", "adams-bashforth-3"):
            p = JSBSimTruth(rate_hz=100.0, integrator=integrator).fly_clean(inputs, trim)["p"]
            error = float(np.sqrt(np.mean((p - reference) ** 2)))
            detail = f"{math.degrees(error):.2e} deg/s of {math.degrees(scale):.2f}"
            print(f"  {label}, {integrator:18s} {error / scale:9.2e}  ({detail})")

if __name__ == "__main__":
    main()
