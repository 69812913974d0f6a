"""Frequency responses from a record (spectral estimates) and from an identified linear model.

From a record, the response of ``output`` to ``input`` is the H1 estimate ``H = G_uy / G_uu`` with
the cross and auto spectra by Welch's method (``scipy.signal.csd``: Hann windows overlapping by
half), conditioned on the record's other inputs where asked, and the coherence ``G_uy^2 / (G_uu G_yy)`` says where the output is linearly explained by
that input: near 1 where the input excites the output above the noise and the other inputs,
lower where it does not. From a model, the response is python-control's of the linear part about
the reference point (:class:`~sid.frequency.linear_model.LinearRecordModel`).
"""
from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import control
import numpy as np
from scipy import signal

from sid.display import Summarised
from sid.errors import RecordError
from sid.data.record import FlightRecord

WINDOWS = 4
"""Default segments per record length: with half overlap, 7 averages, a resolution of 4 / T."""

EXCITED_DB = 10.0
"""The excited band: the frequencies where the input's auto-spectrum is within this many dB of its
peak (over the frequencies the response is given at). A 3-2-1-1 has nulls between its lobes, where
no estimator sees a response and the coherence falls with the input's power; there it is not asked of."""

COHERENT = 0.8
"""The coherence above which an output is taken as linearly explained by the input."""


@dataclasses.dataclass(frozen=True, repr=False)
class FrequencyResponse(Summarised):
    """A frequency response of ``output`` to ``input``.

    Attributes
    ----------
    input, output : channel names.
    frequency_hz : ``(n,)`` Hz.
    response : ``(n,)`` complex, output unit per input unit.
    coherence : ``(n,)`` in [0, 1] from a record's spectra; None for a model's response.
    window_s : the Welch segment length, s (None for a model).
    conditioned_on : the other inputs the spectra were conditioned on (partial coherence).
    input_power : ``(n,)`` the input's own auto-spectrum (before any conditioning), unit^2/Hz; None for a model.
    """

    input: str
    output: str
    frequency_hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray | None = None
    window_s: float | None = None
    conditioned_on: tuple[str, ...] = ()
    input_power: np.ndarray | None = None

    @property
    def excited(self) -> np.ndarray:
        """``(n,)`` True where the input's auto-spectrum is within :data:`EXCITED_DB` of its peak."""
        if self.input_power is None:
            raise RecordError(f"the response {self.output}/{self.input} is a model's; only a record's has an excited band")
        peak = np.max(self.input_power) if len(self.input_power) else 0.0
        return self.input_power >= peak * 10.0 ** (-EXCITED_DB / 10.0) if peak > 0.0 else np.zeros(len(self.input_power), bool)

    def excited_band(self) -> dict[str, Any]:
        """The excited band as intervals (Hz) of adjacent excited frequencies, and the coherence over it."""
        mask = self.excited
        edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
        intervals = [[float(self.frequency_hz[a]), float(self.frequency_hz[b - 1])] for a, b in zip(edges[::2], edges[1::2])]
        inside = self.coherence[mask]
        return {"definition": f"{self.input}'s auto-spectrum within {EXCITED_DB:g} dB of its peak",
                "within_db": EXCITED_DB, "intervals_hz": intervals, "frequencies": int(mask.sum()),
                "share_of_frequencies": float(mask.mean()) if len(mask) else 0.0,
                "coherence_median": float(np.median(inside)) if len(inside) else None,
                "coherence_minimum": float(np.min(inside)) if len(inside) else None,
                f"share_coherence_above_{COHERENT:g}": float(np.mean(inside > COHERENT)) if len(inside) else None}

    @property
    def magnitude_db(self) -> np.ndarray:
        return 20.0 * np.log10(np.maximum(np.abs(self.response), 1e-300))

    @property
    def phase_deg(self) -> np.ndarray:
        return np.degrees(np.unwrap(np.angle(self.response)))

    def within(self, low_hz: float, high_hz: float) -> FrequencyResponse:
        """The part from ``low_hz`` to ``high_hz``."""
        keep = (self.frequency_hz >= low_hz) & (self.frequency_hz <= high_hz)
        return dataclasses.replace(self, frequency_hz=self.frequency_hz[keep], response=self.response[keep],
                                   coherence=None if self.coherence is None else self.coherence[keep],
                                   input_power=None if self.input_power is None else self.input_power[keep])

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"input": self.input, "output": self.output, "frequency_hz": self.frequency_hz.tolist(),
                               "magnitude_db": self.magnitude_db.tolist(), "phase_deg": self.phase_deg.tolist()}
        if self.coherence is not None:
            out["coherence"] = self.coherence.tolist()
            out["window_s"] = self.window_s
            out["overlap"] = 0.5
            out["conditioned_on"] = list(self.conditioned_on)
            out["input_power_db"] = (10.0 * np.log10(np.maximum(self.input_power, 1e-300))).tolist()
            out["excited_band"] = self.excited_band()
        return out

    def summary(self, rows: int = 12) -> str:
        given = f", conditioned on {', '.join(self.conditioned_on)}" if self.conditioned_on else ""
        lines = [f"frequency response {self.output}/{self.input}" + (f" (Welch, {self.window_s:.3g} s windows, half overlap{given})"
                                                                   if self.window_s else " (model)"),
                 f"{'f Hz':>8}  {'mag dB':>8}  {'phase deg':>9}" + ("  coherence" if self.coherence is not None else "")]
        for i in np.unique(np.linspace(0, len(self.frequency_hz) - 1, min(rows, len(self.frequency_hz))).astype(int)):
            line = f"{self.frequency_hz[i]:>8.3g}  {self.magnitude_db[i]:>8.2f}  {self.phase_deg[i]:>9.1f}"
            if self.coherence is not None:
                line += f"  {self.coherence[i]:>9.3f}"
            lines.append(line)
        if self.coherence is not None and np.any(self.excited):
            band = self.excited_band()
            spans = ", ".join(f"{a:.3g}-{b:.3g}" for a, b in band["intervals_hz"])
            lines.append(f"excited band ({band['definition']}): {spans} Hz; coherence there median "
                         f"{band['coherence_median']:.3f}, above {COHERENT:g} at {band[f'share_coherence_above_{COHERENT:g}']:.0%}")
        return "\n".join(lines)


def record_response(record: FlightRecord, input: str, output: str, *, others: Sequence[str] = (),
                    window_s: float | None = None) -> FrequencyResponse:
    """The H1 response of ``output`` to ``input`` and their coherence, by Welch's method on ``record``
    (segments of ``window_s`` seconds, default a quarter of the record, Hann, half overlap).

    With ``others`` (inputs flown in the same record), the spectra are first conditioned on them, as
    CIFER's multi-input analysis does: ``G_ab.o = G_ab - G_ao G_oo^-1 G_ob``, so the response is
    ``output``'s to ``input`` with the others' linear share removed, and the coherence the partial
    coherence. Without it a second input that also drives ``output`` lowers the ordinary coherence
    although the output is linear in both.
    """
    channels = [input, *others, output]
    record.require(channels, f"the frequency response {output}/{input}")
    for ch in (input, *others):
        if not np.ptp(record[ch]) > 0.0:
            raise RecordError(f"{record.source}: the input '{ch}' is constant; it excites nothing, so there is no response to it")
    fs = 1.0 / record.dt
    nperseg = int(round((window_s or record.duration / WINDOWS) * fs))
    if not 8 <= nperseg <= record.n:
        raise RecordError(f"{record.source}: a window of {nperseg} samples does not fit the record's {record.n}; "
                          "give a window between 8 samples and the record's length")
    z = [record[ch] - np.mean(record[ch]) for ch in channels]
    # G[f, a, b] = E[conj(Z_a) Z_b], scipy's convention for csd(z_a, z_b).
    f, _ = signal.welch(z[0], fs, nperseg=nperseg, noverlap=nperseg // 2)
    G = np.empty((len(f), len(z), len(z)), dtype=complex)
    for a in range(len(z)):
        for b in range(a, len(z)):
            G[:, a, b] = signal.csd(z[a], z[b], fs, nperseg=nperseg, noverlap=nperseg // 2)[1]
            G[:, b, a] = np.conj(G[:, a, b])
    keep = f > 0.0
    G, f = G[keep], f[keep]
    power = G[:, 0, 0].real.copy()
    if others:
        o = slice(1, 1 + len(others))
        G = G[:, [0, -1]][:, :, [0, -1]] - G[:, [0, -1], o] @ np.linalg.solve(G[:, o, o], G[:, o][:, :, [0, -1]])
    with np.errstate(divide="ignore", invalid="ignore"):
        uu, uy, yy = G[:, 0, 0].real, G[:, 0, -1], G[:, -1, -1].real
        H = np.where(uu > 0.0, uy / uu, 0.0)
        coherence = np.where(uu * yy > 0.0, np.abs(uy) ** 2 / (uu * yy), 0.0)
    return FrequencyResponse(input, output, f, H, np.clip(coherence, 0.0, 1.0), nperseg / fs, tuple(others), power)


def model_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, inputs: list[str], outputs: list[str],
                   input: str, output: str, frequency_hz: np.ndarray) -> FrequencyResponse:
    """The response of ``output`` to ``input`` of the linear model ``A B C D`` (inputs and outputs
    named), at ``frequency_hz``, by python-control."""
    if input not in inputs:
        raise RecordError(f"the model has no input '{input}' (its inputs: {', '.join(inputs)})")
    if output not in outputs:
        raise RecordError(f"the model has no output '{output}' (its outputs: {', '.join(outputs)})")
    system = control.ss(A, B[:, [inputs.index(input)]], C[[outputs.index(output)]], D[[outputs.index(output)]][:, [inputs.index(input)]])
    fr = control.frequency_response(system, 2.0 * np.pi * np.asarray(frequency_hz))
    return FrequencyResponse(input, output, np.asarray(frequency_hz), np.asarray(fr.complex).reshape(-1))


def identified_responses(result, records, controls: Sequence[str] = ("de", "da", "dr")) -> list[tuple[FrequencyResponse, FrequencyResponse]]:
    """For each control a record moves, the record's response of the output it explains best (highest
    median partial coherence over the band) beside the identified linear model's, over the band.

    ``result`` is a frequency-domain :class:`~sid.estimation.base.EstimationResult` (its extras hold
    the band and the linear model of each record); ``records`` the records it was fitted to.
    """
    band = result.extras["band"]
    pairs = []
    for record, linear in zip(records, result.extras["linear_models"]):
        A, B, C, D = linear.arrays(result.values[: result.n_aero])
        moving = [ch for ch in controls if ch in linear.inputs]
        for control_input in moving:
            candidates = []
            for output in result.spec.outputs:
                measured = record_response(record, control_input, output, others=[c for c in moving if c != control_input])
                measured = measured.within(band.low_hz, band.high_hz)
                if len(measured.frequency_hz):
                    candidates.append((float(np.median(measured.coherence)), output, measured))
            if candidates:
                _, output, measured = max(candidates, key=lambda c: c[0])
                model = model_response(A, B, C, D, linear.inputs, list(result.spec.outputs), control_input, output,
                                       measured.frequency_hz)
                pairs.append((measured, model))
    return pairs
