"""The table truth aircraft: our own 6-DOF dynamics flying gridded aerodynamic tables.

:func:`example_fighter` builds the shipped example, a fighter of F-16 size whose tables come from
documented analytic functions (below) with the features that make high-alpha identification hard:

- lift: a linear lift curve blended into flat-plate flow by a separation function centred at
  ``ALPHA_STALL`` (30 deg), so the lift-curve slope breaks and CL peaks (1.56) near 28 deg;
- pitch: stable ``Cm_alpha`` at low alpha with a pitch-up bump (unstable between about 17 and
  24 deg), elevator power falling as cos^2(alpha) and saturating in deflection;
- directional: ``Cn_beta = 0.10 - 0.45 alpha^2`` which is lost above about 27 deg, dihedral
  ``Cl_beta`` growing with alpha, side force with a cubic term in beta;
- damping derivatives and control powers varying with alpha (aileron power fading, adverse yaw).

These are tables, not the polynomials being fitted: interpolated linearly on a 1-deg alpha grid and
a 2-deg beta grid, with shapes no low-order polynomial of the identification model reproduces
exactly, so every simulated experiment on it carries model error, as Hall, Gupta and Tyler require.
"""
from __future__ import annotations

import numpy as np

from sid.model.aero import TableAero
from sid.flight.aircraft import Aircraft
from sid.truth.own_dynamics import OwnDynamicsTruth

ALPHA_STALL = np.radians(30.0)

FIGHTER = Aircraft(
    name="table-fighter", mass=9295.0, Ixx=12875.0, Iyy=75674.0, Izz=85552.0, Ixz=1331.0,
    S=27.87, b=9.144, cbar=3.45,
)
"""Mass, inertia and geometry of the example (those of the F-16 in the sidecar example of ``docs/records.md``)."""


def _separation(alpha: np.ndarray) -> np.ndarray:
    """0 for attached flow, 1 for fully separated, smooth around +-ALPHA_STALL."""
    steep = 12.0
    return 1.0 / (1.0 + np.exp(-steep * (np.abs(alpha) - ALPHA_STALL)))


def example_fighter() -> TableAero:
    """Tables of the example fighter (see the module docstring for the functions)."""
    alpha = np.radians(np.arange(-20.0, 90.0 + 0.5, 1.0))
    beta = np.radians(np.arange(-30.0, 30.0 + 0.5, 2.0))
    a, b = np.meshgrid(alpha, beta, indexing="ij")
    sigma = _separation(a)
    cl_attached = 0.05 + 3.8 * a
    cl_plate = 2.8 * np.sin(a) * np.cos(a) ** 2
    cl = (1.0 - sigma) * cl_attached + sigma * cl_plate
    cd = 0.022 + 0.12 * cl_attached**2 * (1.0 - sigma) + sigma * 1.9 * np.sin(a) ** 2 + 0.4 * np.sin(b) ** 2
    cx = -cd * np.cos(a) + cl * np.sin(a)
    cz = -cd * np.sin(a) - cl * np.cos(a)
    cm = (0.01 - 0.55 * a + 0.12 * np.exp(-(((a - np.radians(24.0)) / np.radians(6.0)) ** 2))
          - 0.3 * sigma * np.sin(a) - 0.2 * np.sin(b) ** 2)
    cy_beta = -1.0 + 0.3 * a
    cy = cy_beta * b + 0.9 * b**3
    cl_beta = -0.06 - 0.20 * a + 0.15 * sigma
    cll = cl_beta * b - 0.05 * b**3
    cn_beta = 0.10 - 0.45 * a**2
    cn = cn_beta * b - 0.02 * b**3
    static = np.stack([cx, cy, cz, cll, cm, cn], axis=-1)

    def control_table(grid: np.ndarray, per_unit: np.ndarray, saturation: float) -> np.ndarray:
        # Control power per rad (len(alpha), 6), saturating smoothly in deflection.
        effective = saturation * np.tanh(grid / saturation)
        return per_unit[:, None, :] * effective[None, :, None]

    z = np.zeros_like(alpha)
    ca2 = np.cos(alpha) ** 2
    de_grid = np.radians(np.arange(-25.0, 25.0 + 0.5, 1.0))
    de_power = np.stack([-0.10 * np.sin(alpha), z, -0.60 * ca2, z, -0.95 * ca2, z], axis=-1)
    da_grid = np.radians(np.arange(-21.5, 21.5 + 0.5, 0.5))
    da_power = np.stack([z, 0.02 * ca2, z, 0.075 * ca2 * (1.0 - 0.6 * _separation(alpha)), z, -0.005 - 0.05 * alpha], axis=-1)
    dr_grid = np.radians(np.arange(-30.0, 30.0 + 0.5, 1.0))
    dr_power = np.stack([z, 0.09 * np.cos(alpha), z, 0.012 + 0.01 * alpha, z, -0.055 * np.cos(alpha)], axis=-1)
    controls = {
        "de": (de_grid, control_table(de_grid, de_power, np.radians(20.0))),
        "da": (da_grid, control_table(da_grid, da_power, np.radians(18.0))),
        "dr": (dr_grid, control_table(dr_grid, dr_power, np.radians(25.0))),
    }
    sep = _separation(alpha)
    damping = {
        "phat": np.stack([z, 0.1 - 0.4 * alpha, z, -0.40 + 0.25 * sep, z, -0.03 - 0.25 * alpha], axis=-1),
        "qhat": np.stack([-0.5 + 1.0 * alpha, z, -6.0 + 2.0 * sep, z, -6.5 + 3.0 * sep, z], axis=-1),
        "rhat": np.stack([z, 0.5 + z, z, 0.06 + 0.45 * alpha, z, -0.35 - 0.1 * alpha], axis=-1),
    }
    return TableAero(alpha=alpha, beta=beta, static=static, controls=controls, damping=damping, name="example fighter")


class TableTruth(OwnDynamicsTruth):
    """Our own dynamics flying gridded tables; the example fighter by default.

    Parameters
    ----------
    tables : the aerodynamic tables; :func:`example_fighter` by default.
    aircraft : mass, inertia and geometry; :data:`FIGHTER` by default.
    max_step : longest RK4 step, s.
    """

    name = "table"

    def __init__(self, tables: TableAero | None = None, aircraft: Aircraft | None = None, *, max_step: float = 0.02) -> None:
        super().__init__(example_fighter() if tables is None else tables, FIGHTER if aircraft is None else aircraft, max_step=max_step)
