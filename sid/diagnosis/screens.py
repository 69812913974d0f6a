"""The guards of a diagnosis that are not a test of significance (:func:`sid.diagnosis.tracing.diagnose`):
plausibility of a value, relevance of a sensor channel, and the agreement of the two detectors of
a sensor error."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import scipy.stats

from sid.diagnosis.effects.aero_terms import TermGroup
from sid.diagnosis.effects.base import RECONSTRUCTION, Candidate
from sid.diagnosis.effects.compatibility import REQUIRED, reconstruct
from sid.diagnosis.effects.plausibility import Plausibility, term_implausible
from sid.diagnosis.residuals import ResidualAnalysis
from sid.errors import SidplanError
from sid.estimation.base import EstimationResult
from sid.model.terms import AeroEffect, SensorEffect, regressor_matrix
from sid.data.record import FlightRecord


class Screens:
    """The guards that are not a test of significance: plausibility, relevance and the agreement of the
    detectors (module docstring). ``channels``: those the declared model reads or fits."""

    def __init__(self, plausible: Plausibility, channels: set[str]) -> None:
        self.plausible, self.channels = plausible, channels
        self._consistency: dict[bytes, float | None] = {}

    def relevant(self, candidate: Candidate) -> bool:
        effect = candidate.effect
        return not isinstance(effect, SensorEffect) or effect.channel in self.channels

    def value(self, candidate: Candidate, value: float) -> str:
        """Why ``value`` of a sensor error is implausible, or ''."""
        return self.plausible.sensor(candidate.effect, value) if isinstance(candidate.effect, SensorEffect) else ""

    def fitted(self, candidate: Candidate, fit: EstimationResult, analysis: ResidualAnalysis) -> str:
        """Why the fitted value of a term, or of any member of a group, is implausible, or ''."""
        effect = candidate.effect
        for member in effect.members if isinstance(effect, TermGroup) else (effect,):
            coefficient = analysis.coefficients.get(member.coefficient)
            if not isinstance(member, AeroEffect) or coefficient is None:
                continue
            x = np.concatenate([regressor_matrix([member.term], t.variables)[..., 0] for t in analysis.trajectories])
            note = term_implausible(member.name, fit.value(member.name) * x, np.concatenate(coefficient.measured))
            if note:
                return note
        return ""

    def after(self, candidate: Candidate, full: EstimationResult, totals: Mapping[SensorEffect, float],
              analysis: ResidualAnalysis) -> str:
        """The plausibility of the converged value (a sensor error's total correction)."""
        effect = candidate.effect
        return self.value(candidate, totals[effect]) if isinstance(effect, SensorEffect) else self.fitted(candidate, full, analysis)

    def agree(self, candidate: Candidate, current: EstimationResult, full: EstimationResult, old: Sequence[FlightRecord],
              new: Sequence[FlightRecord], n: int, confidence: float) -> str:
        """Why the other detector's likelihood contradicts a sensor error, or ''."""
        effect = candidate.effect
        if not isinstance(effect, SensorEffect):
            return ""
        limit = float(scipy.stats.chi2.isf(1.0 - confidence, candidate.dof))
        if candidate.likelihood == RECONSTRUCTION:
            lr = n * float(np.sum(np.log(current.R)) - np.sum(np.log(full.R))) - candidate.data_term(current.spec, n)
            return "" if lr > -limit else f"rejected: it worsens the output-error fit (LR {lr:.1f} against -{limit:.1f})"
        if effect.channel not in REQUIRED:
            return ""
        before, after = self.consistency(old), self.consistency(new)
        if before is None or after is None or after - before < limit:
            return ""
        return (f"rejected: it worsens the records' kinematic consistency (flight-path reconstruction: -2 ln L "
                f"up by {after - before:.1f}, more than {limit:.1f})")

    def consistency(self, records: Sequence[FlightRecord]) -> float | None:
        """``-2 ln L`` (``sum n ln det R``) of the records' flight-path reconstructions; None when one lacks a channel."""
        if not all(r.has(*REQUIRED) for r in records):
            return None
        key = b"".join(r[ch].tobytes() for r in records for ch in REQUIRED)
        if key not in self._consistency:
            try:
                self._consistency[key] = sum(r.n * float(np.sum(np.log(reconstruct(r, tests=False).R))) for r in records)
            except SidplanError:
                self._consistency[key] = None
        return self._consistency[key]
