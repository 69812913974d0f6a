"""What a campaign point's flight gives the global model besides its local estimates.

:func:`freed_derivatives` estimates the derivatives the structure step left out of the point's local
model, from the same flight with them freed; :func:`values_at_trim` takes the local model's value
and partial derivatives at the trim, the cells of the global model's curves in alpha
(:mod:`planner.campaign` joins them).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

import numpy as np

from planner.evaluate import FIT_ITERATIONS
from sid.data.record import FlightRecord
from sid.errors import SidplanError
from sid.estimation.base import EstimationResult
from sid.estimation.output_error import OutputError
from sid.estimation.trim_values import PARTIAL_VARIABLES, TrimValues, trim_values
from sid.flight.aircraft import Aircraft
from sid.flight.condition import TrimPoint
from sid.model.spec import ModelSpec
from sid.model.terms import ABSOLUTE, AeroEffect, Term, aero_variables, parse_term
from sid.structure.determine import inseparable_terms
from sid.structure.equation_error import trim_coefficients

BESIDE_A_PARTIAL: frozenset[Term] = frozenset(parse_term(a) for a in ABSOLUTE)
"""Candidates the fit that frees a point's left-out derivatives (:func:`freed_derivatives`) carries beside
them: the surfaces' absolute deflections (:data:`~sid.model.terms.ABSOLUTE`), the other half of a
surface's slope at the trim, each beside its own surface's left-out derivative only. Where the
force's slope changes at zero deflection and the flight crosses zero, the surface's term alone
estimates the secant of the two sides. Neither half is joined into the global model itself (the
partial at the trim is), nor is a partial derivative the local model kept taken from this fit.

JSBSim's F-16 (``benchmarks/campaign.py``, the longitudinal campaign's flights, ten noise draws at
each point, CX_de against the probe's): at 15 deg the structure left out ``CX: de`` and ``abs_de``
in two of the benchmark's three draws (the elevator 42 % of the flight past zero), and the freed
``de`` was 0.004 +- 0.010 and -0.001 +- 0.009 against 0.048; over ten draws 0.014 (scatter 0.034)
before, 0.057 (0.017) now. At 5 deg 0.052 (0.047) before, 0.094 (0.032) now, against 0.080. At
10 deg, flown with the pitch hold (the elevator commanded on alpha and q besides the maneuver's
input), 0.051 (0.026) before, 0.058 (0.020) now, against 0.074; at 20 deg 0.023 (0.019) before,
0.035 (0.017) now, against 0.003; at 25 and 30 deg unchanged.

Not ``alpha^2`` (the bend in alpha at the table's row each campaign trim sits on, which an elevator
that follows alpha takes up; the F-16's CX at 10 deg: slope 0.449 below the row, 0.688 above):
beside it too, the 10 deg point's CX_de is 0.069 (0.025) over the ten draws, but the 25 deg point's
moves from -0.021 to -0.009 against -0.032, and on the benchmark's three draws the longitudinal
campaign passed one cell-draw fewer (131 of 135 against 132)."""


def freed_derivatives(records: Sequence[FlightRecord], spec: ModelSpec, estimate: EstimationResult
                      ) -> tuple[dict[AeroEffect, tuple[float, float]], EstimationResult | None]:
    """Each derivative (a candidate of degree one in a variable of
    :data:`~sid.estimation.trim_values.PARTIAL_VARIABLES`) the structure step left out of the point's
    local model (``spec``, with the candidates it left; ``estimate``, its fit) -> (value, coloured bound) of maximum likelihood on the same ``records`` with them all
    freed, from the local estimate (none where that fit fails, or a bound is not finite); and that
    freed fit (None where there is none), whose partials at the trim :func:`values_at_trim` takes.

    A curve joined from the points that kept a term skips the others: JSBSim's F-16 Cn_da crosses
    zero at 20 deg, where the step rightly left it out, and the curve through the other points missed
    the truth on both sides by 50-150 %. The flight's estimate, not the local model's zero: the step
    also leaves out terms the truth holds where its equation-error test lacks the power (CY_da,
    -0.023 at every alpha, left out at 10, 25 and 30 deg), and a zero there is a biased datum.

    The freed fit also carries, where the coefficient's candidates offer them and the flight can
    separate them (:func:`sid.structure.determine.inseparable_terms`), the terms of
    :data:`BESIDE_A_PARTIAL`: a surface's derivative is freed beside the other half of its slope
    at the trim."""
    dropped = {c: tuple(t for t in s.candidates if t.degree == 1 and t.factors[0][0] in PARTIAL_VARIABLES)
               for c, s in spec.coefficients.items()}
    dropped = {c: ts for c, ts in dropped.items() if ts}
    if not dropped:
        return {}, None
    beside = {c: tuple(t for t in spec.coefficients[c].candidates
                       if t in BESIDE_A_PARTIAL and any(d.factors[0][0] == ABSOLUTE[t.factors[0][0]] for d in ts))
              for c, ts in dropped.items()}
    terms = {c: spec.coefficients[c].terms + ts + beside[c] for c, ts in dropped.items()}
    held = inseparable_terms(records, spec.with_terms(terms), beside)
    wider = spec.with_terms({c: tuple(t for t in ts if t not in held.get(c, ())) for c, ts in terms.items()})
    try:
        freed = OutputError(wider, max_iter=FIT_ITERATIONS, check_identifiable=False).fit(
            records, dict(zip(estimate.names, estimate.values))).result_
    except SidplanError:
        return {}, None
    found = {n: (float(v), float(s)) for n, v, s in zip(freed.names, freed.values, freed.crb_coloured)}
    # Freed together, terms the flight cannot separate get no finite bound: those stay out.
    return {e: found[e.name] for e in (AeroEffect(c, t) for c, ts in dropped.items() for t in ts)
            if np.isfinite(found[e.name][1]) and found[e.name][1] > 0.0}, freed


EDGE_SHARE = 0.05
"""A trim with less than this share of its flight's alpha samples on one side of it lies on the
flight's edge, where :func:`values_at_trim` takes the partials by alpha at the flight's mean alpha."""


def values_at_trim(estimate, trim: TrimPoint, left_out: Mapping[AeroEffect, tuple[float, float]],
             aircraft: Aircraft, freed: EstimationResult | None = None,
             alpha_flown: np.ndarray | None = None) -> dict[str, TrimValues]:
    """The local model at its trim; the covariance is the plain bounds' correlation scaled to the
    coloured bounds (the ones every point states). The partial by the variable of a derivative
    ``left_out`` is the ``freed`` fit's (:func:`freed_derivatives`), taken as uncorrelated with the rest: that
    fit estimated the derivative beside its own values of the kept terms in the same variable, and
    the two are not separable from the local model's. On JSBSim's F-16 at 10 deg the structure kept
    ``CX: abs_de`` (-0.037; the elevator crosses zero in 3 % of the flight, so ``abs_de`` is nearly
    ``-de``) and left out ``CX: de``; freed, ``de`` and ``abs_de`` are -0.082 and -0.141 (correlation
    0.96), whose partial at the trim is +0.059 +- 0.018 against the probe's 0.074, where the freed
    ``de`` added to the local ``abs_de`` made -0.045 +- 0.057.

    Each coefficient's value at the trim is the one the trim's equilibrium implies
    (:func:`sid.structure.equation_error.trim_coefficients`, the accelerometers' steady reading with
    the mass and thrust the local model is fitted with), not the local model's there: a polynomial in
    alpha fitted over a maneuver's excursion rounds a table's breakpoint at the trim, and the values
    make the cell slopes, divided by the 5 deg between trims. JSBSim's F-16 tables its coefficients
    on a 5 deg alpha grid and every campaign trim sits on a row: at 20 deg, where the drag table's
    slope steps up, the local CX was 0.1211, the equilibrium's 0.1278 (the probe's, JSBSim's own
    forces, 0.1275), and the 0.0064 put the global CX: alpha at 22.5 deg at 0.124 against the
    probe's 0.063 (with the equilibrium's values, 0.059: ``benchmarks/campaign.py``).
    The value keeps the local estimate's variance, uncorrelated with its partials: the equilibrium
    rests on the thrust and mass, known to the identification no better than the fit assumes them.

    A trim on the edge of its flight in alpha (``alpha_flown``, rad, every record's samples; fewer
    than :data:`EDGE_SHARE` of them on one side): there the partial by alpha would be the local
    polynomial's beyond its data, each power ``(alpha - alpha_ref)^k`` adding ``k c (alpha_trim -
    alpha_ref)^(k-1)`` that the flight did not measure. It is taken at the flight's mean alpha (by
    default the reference, where the powers add nothing; the trim's other variables), uncorrelated
    with the rest as a left-out derivative's. JSBSim's F-16 at 30 deg, flown three times, is such a
    trim: its flight lies 1 % above it, and the quartic in alpha those records admit put its slope at
    0.92 against the probe's 0.245, which took the global CX: alpha off its cell steps
    (``benchmarks/campaign.py``'s docstring has the figures, ``benchmarks/campaign_records.py`` the points)."""
    out = _trim_values(estimate, trim)
    steady = trim_coefficients(trim, aircraft, out)
    for coefficient, values in out.items():
        k = values.index("value")
        out[coefficient] = _uncorrelated(values, k, steady[coefficient], values.covariance[k, k])
    wider = _trim_values(freed, trim) if left_out else {}
    for effect in left_out:
        values, freed_values, partial = out[effect.coefficient], wider[effect.coefficient], f"d/{effect.term.factors[0][0]}"
        j = freed_values.index(partial)
        out[effect.coefficient] = _uncorrelated(values, values.index(partial), freed_values.mean[j], freed_values.covariance[j, j])
    at = float(trim.state["alpha"])
    # A sample at the trim itself lies on both sides of it.
    if alpha_flown is not None and min(np.mean(alpha_flown >= at), np.mean(alpha_flown <= at)) < EDGE_SHARE:
        centre = float(np.mean(alpha_flown))
        freed_alpha = {e.coefficient for e in left_out if e.term.factors[0][0] == "alpha"}
        local = _trim_values(estimate, trim, centre)
        wider = _trim_values(freed, trim, centre) if freed_alpha else {}
        for coefficient, values in out.items():
            source, k = (wider if coefficient in freed_alpha else local)[coefficient], values.index("d/alpha")
            j = source.index("d/alpha")
            if source.mean[j] != values.mean[k]:  # a slope without powers of alpha keeps its correlations
                out[coefficient] = _uncorrelated(values, k, source.mean[j], source.covariance[j, j])
    return out


def _uncorrelated(values: TrimValues, k: int, mean: float, variance: float) -> TrimValues:
    """``values`` with entry ``k`` replaced by ``mean`` and ``variance``, uncorrelated with the rest."""
    means, cov = values.mean.copy(), values.covariance.copy()
    means[k] = mean
    cov[k, :], cov[:, k] = 0.0, 0.0
    cov[k, k] = variance
    return dataclasses.replace(values, mean=means, covariance=cov)


def _trim_values(estimate: EstimationResult, trim: TrimPoint, alpha: float | None = None) -> dict[str, TrimValues]:
    """``estimate``'s coefficients and partials at ``trim`` (at ``alpha`` instead of the trim's, rad,
    where given), their covariance the plain bounds' correlation scaled to the coloured bounds."""
    n = estimate.n_aero
    std = estimate.crb_coloured[:n]
    covariance = np.nan_to_num(estimate.information.correlation[:n, :n]) * np.outer(std, std)
    np.fill_diagonal(covariance, std**2)
    s, c = trim.state, trim.controls
    # The rates are zero at a trim, so the span and chord the nondimensional rates need do not matter.
    variables = aero_variables(alpha=s["alpha"] if alpha is None else alpha, beta=s["beta"], p=s["p"], q=s["q"], r=s["r"], V=s["V"], de=c["de"],
                               da=c["da"], dr=c["dr"], b=1.0, cbar=1.0, reference=estimate.reference)
    return trim_values(estimate.spec.parameters, estimate.values[:n], covariance, variables)
