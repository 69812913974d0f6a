"""Batched RK4 simulator against a loop of scipy's solve_ivp on the same equations.

Prints trajectory-steps per second for batch sizes 1, 32 and 256 and the per-trajectory speed-up
over solve_ivp (RK45, rtol 1e-6), flying the table aircraft through a 10 s lateral-longitudinal
maneuver sampled at 50 Hz. Target: at batch 32, at least 20x faster per trajectory.

    .venv/bin/python benchmarks/simulate.py
"""
from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from sid.flight import dynamics
from sid.flight.condition import Condition
from sid.model.spec import STATES
from sid.truth.tables import TableTruth


def main() -> None:
    truth = TableTruth()
    trim = truth.trim(Condition(4572.0, alpha_rad=np.radians(8.0)))
    t = np.arange(0.0, 10.0 + 1e-9, 0.02)
    controls = {
        "de": trim.controls["de"] + np.radians(1.0) * np.sin(2 * np.pi * 0.3 * t),
        "da": trim.controls["da"] + np.radians(3.0) * np.sin(2 * np.pi * 0.5 * t),
        "dr": trim.controls["dr"] + np.radians(2.0) * np.sin(2 * np.pi * 0.2 * t),
        "thrust": np.full_like(t, trim.controls["thrust"]),
    }
    x0 = np.array([trim.state[s] for s in STATES])
    steps = len(t) - 1

    def f(s, x):
        u = {k: np.interp(s, t, v) for k, v in controls.items()}
        return dynamics.derivatives(x[None], u, truth.aero, truth.aircraft, trim.rho).xdot[0]

    fine = solve_ivp(f, (0.0, t[-1]), x0, t_eval=t, rtol=1e-11, atol=1e-13, max_step=0.005).y.T
    p_index = STATES.index("p")

    def p_error(states: np.ndarray) -> float:
        return float(np.sqrt(np.mean((states[:, p_index] - fine[:, p_index]) ** 2)) / np.sqrt(np.mean(fine[:, p_index] ** 2)))

    n_ref = 4
    start = time.perf_counter()
    for i in range(n_ref):
        ref = solve_ivp(f, (0.0, t[-1]), x0 * (1.0 + 1e-6 * i), t_eval=t, rtol=1e-6, atol=1e-9)
    per_traj_ref = (time.perf_counter() - start) / n_ref
    print(f"solve_ivp (RK45, rtol 1e-6) loop: {per_traj_ref * 1e3:8.1f} ms per trajectory, "
          f"{steps / per_traj_ref:8.0f} trajectory-steps/s, roll-rate error {p_error(ref.y.T):.1e} rms")
    print(f"{'batch':>6} {'ms/trajectory':>14} {'traj-steps/s':>14} {'speed-up':>9}   (fixed-step RK4, one step per sample)")
    for batch in (1, 32, 256):
        xb = x0 + np.outer(np.linspace(-1.0, 1.0, batch), np.r_[1.0, 1e-3, 1e-3, np.zeros(7)])
        start = time.perf_counter()
        dynamics.simulate(truth.aero, truth.aircraft, xb, t, controls, rho=trim.rho)
        per_traj = (time.perf_counter() - start) / batch
        print(f"{batch:>6} {per_traj * 1e3:14.2f} {steps / per_traj:14.0f} {per_traj_ref / per_traj:8.1f}x")
    single = dynamics.simulate(truth.aero, truth.aircraft, x0, t, controls, rho=trim.rho).states[0]
    print(f"fixed-step RK4 at the 50 Hz sample rate: roll-rate error {p_error(single):.1e} rms "
          "(relative to a solve_ivp reference at rtol 1e-11)")


if __name__ == "__main__":
    main()
