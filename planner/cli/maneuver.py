"""``sidplan maneuver show | plot | export``: inspect, plot and export a maneuver.

FILE is a maneuver TOML file or a CSV of ``t,de,da,dr`` (rad, deviations from trim); see
:func:`maneuvers.schedule.load_maneuver`. Limits are given per channel as ``CHANNEL=VALUE`` in
rad (``--limit``) and rad/s (``--rate-limit``). Output files are written only when the command
succeeds, and replace an existing file only once complete.
"""
from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from planner.cli.app import app, user_errors

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from maneuvers.schedule import Maneuver
    from maneuvers.summary import ChannelSummary

maneuver_app = typer.Typer(help="Inspect, plot and export maneuvers.", no_args_is_help=True)
app.add_typer(maneuver_app, name="maneuver")

FileArgument = Annotated[Path, typer.Argument(metavar="FILE", show_default=False, help="Maneuver TOML file, or CSV of t,de,da,dr (rad).")]
LimitOption = Annotated[list[str] | None, typer.Option(
    "--limit", metavar="CHANNEL=RAD", help="Amplitude limit CHANNEL=RAD (deflection from trim), e.g. da=0.122; repeatable.")]
RateLimitOption = Annotated[list[str] | None, typer.Option(
    "--rate-limit", metavar="CHANNEL=RAD/S", help="Rate limit CHANNEL=RAD_PER_S, e.g. da=1.0; repeatable.")]

# Energy fractions that bound the reported band, and the sampling rate of every figure (Hz).
_BAND = (0.05, 0.95)
_RATE_HZ = 1000.0


@maneuver_app.command("show", epilog="Example: sidplan maneuver show plan/maneuver.toml --limit da=0.122")
def show(file: FileArgument, limit: LimitOption = None, rate_limit: RateLimitOption = None) -> None:
    """Summarise each channel: span, peak, RMS, relative peak factor, peak rate, energy band; check limits."""
    from maneuvers.schedule import load_maneuver
    from maneuvers.summary import summarise

    with user_errors():
        maneuver = load_maneuver(file)
        amplitude, rate = _parse_limits("--limit", limit), _parse_limits("--rate-limit", rate_limit)
        typer.echo(_describe(file, maneuver, summarise(maneuver, rate_hz=_RATE_HZ, fractions=_BAND)))
        if amplitude or rate:
            maneuver.check_limits(amplitude=amplitude, rate=rate, rate_hz=_RATE_HZ)
            typer.echo("limits: every channel within " + ", ".join(_limit_words(amplitude, rate)) + ".")


@maneuver_app.command("plot", epilog="Example: sidplan maneuver plot plan/maneuver.toml --out maneuver.png")
def plot(file: FileArgument,
         out: Annotated[Path, typer.Option("--out", metavar="IMAGE", help="Image to write (.png, or .pdf/.svg).")]) -> None:
    """Plot each channel's time history and energy spectrum into one figure."""
    from maneuvers.errors import ManeuverError
    from maneuvers.schedule import load_maneuver
    from maneuvers.summary import summarise
    from sid.data.files import atomic_write

    with user_errors():
        maneuver = load_maneuver(file)
        image_format = out.suffix.lower().lstrip(".")
        if image_format not in ("png", "pdf", "svg"):
            raise ManeuverError(f"--out {out}: the image must be .png, .pdf or .svg, not {out.suffix or 'no suffix'}.")
        figure = _figure(file, maneuver, summarise(maneuver, rate_hz=_RATE_HZ, fractions=_BAND))
        buffer = io.BytesIO()
        figure.savefig(buffer, format=image_format, dpi=120)
        atomic_write(out, buffer.getvalue())
        typer.echo(f"wrote {out}")


@maneuver_app.command("export", epilog="Example: sidplan maneuver export plan/maneuver.toml --rate 50 --out inputs.csv")
def export(file: FileArgument,
           rate: Annotated[float, typer.Option("--rate", metavar="HZ", help="Sampling rate (Hz).")],
           out: Annotated[Path, typer.Option("--out", metavar="OUT.csv", help="CSV to write: t,de,da,dr (s, rad).")],
           limit: LimitOption = None, rate_limit: RateLimitOption = None) -> None:
    """Sample the maneuver at --rate Hz and write t,de,da,dr (rad, deviations from trim) as CSV."""
    from maneuvers.schedule import load_maneuver
    from sid.data.files import atomic_write

    with user_errors():
        maneuver = load_maneuver(file)
        amplitude, rates = _parse_limits("--limit", limit), _parse_limits("--rate-limit", rate_limit)
        if amplitude or rates:
            maneuver.check_limits(amplitude=amplitude, rate=rates, rate_hz=_RATE_HZ)
        samples = maneuver.sample(rate)
        atomic_write(out, samples.csv_text())
        typer.echo(f"wrote {out}: {samples.t.size} samples at {rate:g} Hz, t = 0 to {samples.t[-1]:g} s")


def _parse_limits(option: str, values: list[str] | None) -> dict[str, float]:
    """``["da=0.122", ...]`` as ``{"da": 0.122}``; the value's checks are the maneuver's own."""
    from maneuvers.errors import ManeuverError
    from maneuvers.schedule import CHANNELS

    limits: dict[str, float] = {}
    for text in values or ():
        channel, equals, number = text.partition("=")
        channel = channel.strip()
        try:
            value = float(number)
        except ValueError:
            value = None
        if not equals or value is None:
            raise ManeuverError(f"{option} {text!r}: write CHANNEL=VALUE, e.g. {option} da=0.122.")
        if channel not in CHANNELS:
            raise ManeuverError(f"{option} {text!r}: unknown channel {channel!r}; the channels are "
                                f"{', '.join(CHANNELS)}.")
        limits[channel] = value
    return limits


def _limit_words(amplitude: dict[str, float], rate: dict[str, float]) -> list[str]:
    return ([f"|{c}| <= {v:g} rad" for c, v in amplitude.items()]
            + [f"|d{c}/dt| <= {v:g} rad/s" for c, v in rate.items()])


def _describe(file: Path, maneuver: Maneuver, summaries: tuple[ChannelSummary, ...]) -> str:
    title = f"maneuver {maneuver.name!r}" if maneuver.name else "maneuver"
    lines = [f"{title} ({file}): {maneuver.duration:g} s, channels {', '.join(maneuver.channels)}",
             f"{'channel':<8}{'start (s)':>10}{'length (s)':>11}{'peak (rad)':>12}{'RMS (rad)':>12}"
             f"{'RPF':>7}{'peak rate (rad/s)':>19}   energy {100 * _BAND[0]:g}-{100 * _BAND[1]:g} % (Hz)"]
    for s in summaries:
        rpf = "-" if s.rpf is None else f"{s.rpf:.3f}"
        band = "-" if s.band_hz is None else f"{s.band_hz[0]:.3g} - {s.band_hz[1]:.3g}"
        lines.append(f"{s.channel:<8}{s.start:>10.3f}{s.end - s.start:>11.3f}{s.peak:>12.4g}{s.rms:>12.4g}"
                     f"{rpf:>7}{s.peak_rate:>19.4g}   {band}")
    return "\n".join(lines)


def _figure(file: Path, maneuver: Maneuver, summaries: tuple[ChannelSummary, ...]) -> Figure:
    """One row per channel: time history (rad) on the left, energy spectrum (rad²·s²) on the right."""
    import numpy as np
    from matplotlib.figure import Figure  # a Figure without pyplot renders with Agg and keeps no global state

    t = maneuver.times(_RATE_HZ)
    top_hz = max([2.0 * s.band_hz[1] for s in summaries if s.band_hz] + [10.0 / maneuver.duration])
    f_hz = np.linspace(0.0, top_hz, 800)
    figure = Figure(figsize=(11.0, 2.8 * len(summaries) + 0.6), layout="constrained")
    axes = figure.subplots(len(summaries), 2, squeeze=False)
    for (history, spectrum), s in zip(axes, summaries):
        history.plot(t, maneuver.input(s.channel, t), label=s.channel)
        history.axvspan(s.start, s.end, color="0.9", label="signal span")
        history.set_xlabel("time t (s)")
        history.set_ylabel(f"{s.channel} (rad from trim)")
        history.legend(loc="upper right")
        energy = maneuver.energy_spectrum(s.channel, 2.0 * np.pi * f_hz)
        spectrum.plot(f_hz, energy, label=f"|U(jw)|² of {s.channel}")
        if s.band_hz:
            spectrum.axvspan(*s.band_hz, color="C1", alpha=0.15,
                             label=f"{100 * _BAND[0]:g}-{100 * _BAND[1]:g} % of the energy")
        spectrum.set_xlabel("frequency f (Hz)")
        spectrum.set_ylabel("energy spectrum (rad²·s²)")
        spectrum.legend(loc="upper right")
    figure.suptitle(f"{maneuver.name or file.name}: {maneuver.duration:g} s")
    return figure
