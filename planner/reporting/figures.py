"""The figures an estimate is judged by: every parameter with its ±2σ bar against its target, the
correlations and weak directions of the information, the convergence, the residuals' whiteness and
the spectra of the inputs.

Each function returns a :class:`reports.chart.Chart` (or None where its data is missing); what they
show is computed here from the estimate and the records, so the reports package only draws.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from planner.reporting.common import CONTROL_NAMES, DEG, display_unit, squared_unit
from reports.chart import BLACK, BLUE, CYCLE, INPUTS, MEASURED, VERMILLION, Chart, Panel, Series, floats

if TYPE_CHECKING:
    from sid.estimation.base import EstimationResult
    from sid.estimation.information import Information
    from sid.data.record import FlightRecord

Z95 = 1.96
"""Two-sided 95 % point of the normal distribution: the whiteness bounds."""


def controls_used(spec) -> list[str]:
    """The control surfaces the model's terms (and candidates) name, in de, da, dr order."""
    named = {v for coef in spec.coefficients.values() for term in coef.terms + coef.candidates for v in term.variables}
    return [c for c in CONTROL_NAMES if c in named]


def parameters_chart(names: Sequence[str], values: Sequence[float], std: Sequence[float],
                     targets: Mapping[str, float | None] | None = None) -> Chart | None:
    """Every parameter's estimate with its ±2σ bar, relative to its own magnitude so all share one
    axis: the point is at +1 or -1 (the sign), the bar spans ``±2σ/|value|``, and a parameter with a
    relative target has the grey bar ``±2·target`` its ±2σ must fit in. A bar that crosses zero is
    a parameter the data do not tell from zero."""
    values, std = np.asarray(values, dtype=float), np.asarray(std, dtype=float)
    if len(names) == 0:
        return None
    x = np.arange(len(names), dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        sign = np.where(values < 0.0, -1.0, 1.0)
        spread = np.where(values != 0.0, 2.0 * std / np.abs(values), np.nan)
    series = []
    goals = [(i, t) for i, n in enumerate(names) if targets and (t := targets.get(n)) is not None]
    if goals:
        xs = np.array([i for i, _ in goals], dtype=float)
        allowed = np.array([2.0 * t for _, t in goals])
        series.append(Series("interval", floats(xs), floats(sign[xs.astype(int)] - allowed),
                             floats(sign[xs.astype(int)] + allowed), label="target: ±2 × relative bound asked",
                             color="#999999", width=7.0, alpha=0.5, size=0.0))
    met = spread <= np.array([2.0 * (targets or {}).get(n, math.inf) if (targets or {}).get(n) is not None else math.inf
                              for n in names])
    for ok, label, color in ((True, "estimate ± 2σ", BLUE), (False, "estimate ± 2σ, target missed", VERMILLION)):
        chosen = np.flatnonzero(met == ok)
        if chosen.size:
            series.append(Series("interval", floats(x[chosen]), floats(sign[chosen] - spread[chosen]),
                                 floats(sign[chosen] + spread[chosen]), label=label, color=color, width=1.6, size=6.0))
            series.append(Series("points", floats(x[chosen]), floats(sign[chosen]), color=color, marker="o", size=4.5))
    series.append(Series("hline", y=(0.0,), color=BLACK, style=":", width=0.8))
    panel = Panel(tuple(series), ylabel="estimate / |estimate| (–)", categories=tuple(names))
    return Chart((panel,), rows=1, height_in=3.6)


def correlation_chart(information: Information, count: int) -> Chart | None:
    """Heat map of the correlations of the first ``count`` parameters (the aerodynamic ones), from
    the inverse information; |r| near 1 is a pair the maneuver hardly separates."""
    if count < 2:
        return None
    names = tuple(information.names[:count])
    corr = np.clip(np.nan_to_num(np.asarray(information.correlation)[:count, :count]), -1.0, 1.0)
    side = min(6.5, 1.6 + 0.32 * count)
    panel = Panel((Series("heatmap", y=floats(corr.ravel()), label="correlation (–)"),),
                  categories=names, ycategories=names)
    return Chart((panel,), rows=1, width_in=max(side + 1.2, 4.5), height_in=side)


def weak_directions_chart(information: Information, count: int, directions: int = 3) -> Chart | None:
    """The weakest directions of the normalised information of the first ``count`` parameters: each
    a bar per parameter, its weight in the unit eigenvector; the legend gives the eigenvalue
    (1 for an independent, well-excited parameter, 0 for a combination the data cannot separate)."""
    if count < 2:
        return None
    from sid.estimation.information import Information

    aero = Information.from_matrix(np.asarray(information.matrix)[:count, :count], information.names[:count])
    weak = aero.weak_directions(count=directions, threshold=0.0)
    if not weak:
        return None
    names = tuple(aero.names)
    series = []
    width = 0.8 / len(weak)
    for k, direction in enumerate(weak):
        shift = (k - (len(weak) - 1) / 2) * width
        w = np.array([direction.combination.get(n, 0.0) for n in names])
        series.append(Series("interval", floats(np.arange(len(names)) + shift), floats(np.zeros(len(names))), floats(w),
                             label=f"direction {k + 1}: eigenvalue {direction.eigenvalue:.2g}",
                             color=CYCLE[k % len(CYCLE)], width=max(2.0, 40.0 * width / max(len(names), 1)), size=0.0))
    series.append(Series("hline", y=(0.0,), color=BLACK, width=0.8))
    panel = Panel(tuple(series), ylabel="weight in the eigenvector (–)", categories=names, ylim=(-1.05, 1.05))
    return Chart((panel,), rows=1, height_in=3.4)


def convergence_chart(estimate: EstimationResult) -> Chart | None:
    """The cost det(R) and the largest parameter step (in Cramér-Rao bounds) at every iteration."""
    logs = list(estimate.iterations)
    if not logs:
        return None
    it = [e.iteration for e in logs]
    costs = [e.cost for e in logs if math.isfinite(e.cost) and e.cost > 0.0]
    # a log axis over less than a decade has no labelled tick: the usual fit from a good start
    wide = bool(costs) and max(costs) > 10.0 * min(costs)
    cost = Panel((Series("line", floats(it), floats(e.cost for e in logs), label="cost det(R)", color=BLUE, marker="o"),),
                 xlabel="Gauss-Newton iteration (–)", ylabel="det(R) (output units², product)",
                 yscale="log" if wide else "linear", integer_x=True)
    steps = [max(e.step, 1e-12) for e in logs]
    step = Panel((Series("line", floats(it), floats(steps), label="largest step", color=VERMILLION, marker="s"),
                  Series("hline", y=(1.0,), label="one bound", color=BLACK, style="--", width=0.8)),
                 xlabel="Gauss-Newton iteration (–)", ylabel="largest step (bounds)", yscale="log", integer_x=True)
    return Chart((cost, step), rows=1, cols=2, height_in=2.6)


def whiteness_chart(estimate: EstimationResult, dt: float, index: int = 0, max_lag_s: float = 3.0) -> Chart | None:
    """Per output, record ``index``'s residual autocorrelation against lag with the whiteness bounds
    ``±1.96/sqrt(n)``, and its power spectral density (Welch) with the level white noise of the
    same variance has and the 95 % band a Welch estimate of that noise wanders in."""
    import scipy.signal
    import scipy.stats

    from sid.diagnosis.residuals import autocorrelation

    if len(estimate.residuals) <= index:
        return None
    v = np.asarray(estimate.residuals[index], dtype=float)
    n = v.shape[0]
    max_lag = int(min(n // 5, max(2, round(max_lag_s / dt))))
    rho = autocorrelation(v, max_lag)
    segment = min(n, 128)
    f, psd = scipy.signal.welch(v - v.mean(axis=0), fs=1.0 / dt, nperseg=segment, axis=0)
    # Welch with half-overlapping segments averages about 2n/L - 1 of them: chi-square, twice that dof
    dof = 2 * max(1, 2 * n // segment - 1)
    low, high = scipy.stats.chi2.ppf([0.025, 0.975], dof) / dof
    lags = np.arange(max_lag + 1) * dt
    bound = Z95 / math.sqrt(n)
    panels = []
    outputs = list(estimate.spec.outputs)
    for j, name in enumerate(outputs):
        scale, unit = display_unit(name)
        last = j == len(outputs) - 1
        panels.append(Panel((
            Series("band", floats([0.0, lags[-1]]), floats([-bound, -bound]), floats([bound, bound]),
                   label="white-noise bounds ±1.96/√n", color="#999999", alpha=0.3),
            Series("line", floats(lags), floats(rho[:, j]), label="residual autocorrelation", color=MEASURED,
                   marker=".", size=3),
        ), ylabel=f"{name} (–)", xlabel="lag (s)" if last else "", ylim=(-0.5, 1.05),
            title="autocorrelation" if j == 0 else ""))
        level = float(np.var(v[:, j])) * scale**2 * 2.0 * dt
        panels.append(Panel((
            Series("band", floats([f[1], f[-1]]), floats([level * low] * 2), floats([level * high] * 2),
                   label="white noise of the same variance (95 %)", color=BLUE, alpha=0.18),
            Series("line", floats(f[1:]), floats(np.maximum(psd[1:, j] * scale**2, 1e-30)), label="residual spectrum",
                   color=VERMILLION),
        ), ylabel=f"{name} ({squared_unit(unit)}/Hz)", xlabel="frequency (Hz)" if last else "", yscale="log",
            title="power spectral density" if j == 0 else ""))
    return Chart(tuple(panels), rows=len(outputs), cols=2, height_in=1.3 * len(outputs) + 0.8)


def input_spectra_chart(records: Sequence[FlightRecord], controls: Sequence[str]) -> Chart | None:
    """Power spectral density (Welch) of every control the model uses, as deviations from trim,
    record by record: the band the maneuvers excite."""
    import scipy.signal

    moving = [c for c in controls if any(c in r and np.ptp(r[c]) > 0.0 for r in records)]
    if not moving:
        return None
    series = []
    for c in moving:
        for k, rec in enumerate(records):
            if c not in rec:
                continue
            u = (rec[c] - rec[c][0]) * DEG
            f, psd = scipy.signal.welch(u - u.mean(), fs=1.0 / rec.dt, nperseg=min(len(u), 256))
            label = f"{c} ({CONTROL_NAMES[c]})" + (f", record {k + 1}" if len(records) > 1 else "")
            series.append(Series("line", floats(f[1:]), floats(np.maximum(psd[1:], 1e-12)), label=label,
                                 color=INPUTS[c], style=("-", "--", "-.", ":")[k % 4]))
    panel = Panel(tuple(series), xlabel="frequency (Hz)", ylabel="power spectral density (deg²/Hz)", yscale="log")
    return Chart((panel,), rows=1, height_in=2.8)

