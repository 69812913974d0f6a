"""The document of a maneuver: its inputs, time history, energy spectrum and a pilot card."""
from __future__ import annotations

import textwrap
from typing import TYPE_CHECKING

import numpy as np

from maneuvers.summary import describe_signal, summarise
from planner.reporting.common import CONTROL_NAMES, CONTROL_SENSE, DEG
from reports.chart import CYCLE, Chart, Panel, Series, floats
from reports.document import Figure, Paragraph, Section, Table, num

if TYPE_CHECKING:
    from maneuvers import Maneuver


def maneuver_section(maneuver: Maneuver | None, condition: str | None = None, *, id: str = "maneuver",
                     title: str = "Maneuver") -> Section | None:
    """The maneuver's inputs (segments and per-channel figures), its time history and energy
    spectrum, and a pilot card; ``condition`` is the trim in words for the card."""
    if maneuver is None:
        return None
    segments = []
    for channel, segs in maneuver.channels.items():
        for seg in segs:
            segments.append((channel, f"{seg.start:.2f}", f"{seg.end:.2f}", describe_signal(seg.signal)))
    channel_rows = []
    for s in summarise(maneuver):
        band = "–" if s.band_hz is None else f"{s.band_hz[0]:.3g}-{s.band_hz[1]:.3g}"
        channel_rows.append((s.channel, f"{s.start:.2f}-{s.end:.2f}", num(s.peak * DEG, 3), num(s.rms * DEG, 3),
                             num(s.rpf, 3), num(s.peak_rate * DEG, 3), band))
    name = f"'{maneuver.name}'" if maneuver.name else "The maneuver"
    return Section(id, title, (
        Paragraph(f"{name} lasts {maneuver.duration:.2f} s; deflections are from trim."),
        Table(("channel", "start (s)", "end (s)", "input"), tuple(segments), "Inputs, in channel order.", "lrrl"),
        Table(("channel", "span (s)", "peak (deg)", "RMS (deg)", "RPF", "peak rate (deg/s)", "energy band (Hz)"),
              tuple(channel_rows), "Per channel over its span: relative peak factor (RPF, 1 for a sine) and the band "
                                   "holding 90 % of the input energy (5 % to 95 %).", "lrrrrrr"),
        Figure(maneuver_chart(maneuver), "Deflections from trim and their energy spectra |U(jω)|²."),
        Figure(pilot_card_chart(maneuver, condition), "Pilot card: the inputs in time order, to fly from trim."),
    ))


PLOT_RATE_HZ = 100.0
"""Rate at which inputs are sampled for plotting, Hz: edges of 10 ms are sharp enough on paper."""


def maneuver_chart(maneuver) -> Chart:
    """The maneuver's deflections against time (deg) and each channel's energy spectrum.

    The spectrum ``|U(jω)|²`` is shown in (deg·s)² against frequency in Hz, on a log scale floored
    at 10⁻⁴ of its peak (the nulls of a doublet would otherwise be minus infinity).
    """
    t = maneuver.times(PLOT_RATE_HZ)
    channels = list(maneuver.channels)
    summaries = {s.channel: s for s in summarise(maneuver)}
    high = max([2.0] + [3.0 * s.band_hz[1] for s in summaries.values() if s.band_hz is not None])
    f = np.linspace(0.0, high, 400)
    inputs, spectra = [], []
    for k, c in enumerate(channels):
        style = dict(label=f"{c} ({CONTROL_NAMES[c]})", color=CYCLE[k], style=("-", "--", "-.")[k])
        inputs.append(Series("line", floats(t), floats(maneuver.input(c, t) * DEG), **style))
        energy = maneuver.energy_spectrum(c, 2 * np.pi * f) * DEG**2
        floor = max(float(np.max(energy)), 1e-300) * 1e-4
        spectra.append(Series("line", floats(f), floats(np.maximum(energy, floor)), **style))
    return Chart((
        Panel(tuple(inputs), xlabel="time (s)", ylabel="deflection from trim (deg)", xlim=(0.0, float(maneuver.duration))),
        Panel(tuple(spectra), xlabel="frequency (Hz)", ylabel="energy |U(jω)|² ((deg·s)²)", yscale="log", xlim=(0.0, high)),
    ), rows=2, height_in=5.4)


CARD_WIDTH = 80
"""Characters per line of the pilot card's text: 8 pt monospace (4.8 pt a character) across the
card's frame, the width of the strip charts."""
CARD_LINE_IN = 8.0 * 1.35 / 72.0
"""Height of a line of the card, in."""


def pilot_card_lines(maneuver, condition: str | None = None) -> tuple[str, ...]:
    """The pilot card's text: trim, then each input in time order with its sense and timing."""
    lines = [f"PILOT CARD  {maneuver.name or 'maneuver'}".upper()[:CARD_WIDTH]]
    if condition:
        lines.append(f"Trim: {condition}, wings level, controls at trim")
    lines.append(f"Total {maneuver.duration:.1f} s from the call 'now'; hold trim outside the inputs.")
    lines.append("")
    lines.append(f"{'#':>2}  {'t (s)':>6}  {'control':<8}  input")
    events = sorted(((seg.start, c, seg) for c, segs in maneuver.channels.items() for seg in segs),
                    key=lambda e: (e[0], e[1]))
    for n, (start, c, seg) in enumerate(events, 1):
        text = textwrap.wrap(describe_signal(seg.signal), CARD_WIDTH - 23)
        lines.append(f"{n:>2}  {start:6.2f}  {CONTROL_NAMES[c]:<8}  {text[0]}")
        lines += [" " * 22 + more for more in text[1:]]
    lines.append(f"{'':>2}  {maneuver.duration:6.2f}  {'all':<8}  end: release to trim, hands off")
    lines.append("")
    lines.append("Senses: " + "; ".join(f"{c} {CONTROL_SENSE[c]}" for c in maneuver.channels))
    return tuple(line[:CARD_WIDTH] for line in lines)


def pilot_card_chart(maneuver, condition: str | None = None) -> Chart:
    """A kneeboard card: the input sequence as text, then a strip chart per control (deg against s)
    with a line at every input's start."""
    text = pilot_card_lines(maneuver, condition)
    t = maneuver.times(PLOT_RATE_HZ)
    panels = [Panel(text=text)]
    channels = list(maneuver.channels)
    for k, c in enumerate(channels):
        starts = sorted({seg.start for seg in maneuver.channels[c]})
        panels.append(Panel((
            Series("vline", x=floats(starts), color="#888888", style=":", width=1.0),
            Series("line", floats(t), floats(maneuver.input(c, t) * DEG), color=CYCLE[k], width=1.6),
        ), ylabel=f"{CONTROL_NAMES[c]} (deg)", xlabel="time (s)" if k == len(channels) - 1 else "",
            xlim=(0.0, float(maneuver.duration))))
    # constrained layout takes the strips' tick labels out of the total first; the rows' inches are
    # shares of what is left, so the card gets room to spare rather than too little
    text_height = CARD_LINE_IN * len(text) + 0.35
    strip = 1.25
    return Chart(tuple(panels), rows=len(panels), height_in=text_height + (strip + 0.35) * len(channels) + 0.3,
                 height_ratios=(text_height,) + (strip,) * len(channels))
