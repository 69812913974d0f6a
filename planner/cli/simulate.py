"""``sidplan simulate``: fly a maneuver on a truth aircraft and write the flight record."""
from __future__ import annotations

from pathlib import Path

from typing import TYPE_CHECKING

import typer

from planner.cli.app import app, say, user_errors
from sid.errors import ConfigError
from sid.truth.jsbsim.conditions import describe_table

if TYPE_CHECKING:
    from sid.flight.condition import Condition
    from sid.flight.sensors import SensorModel

DEFAULT_ALTITUDE_M = 4572.0
DEFAULT_AIRSPEED_MPS = 150.0
DEFAULT_RATE_HZ = 50.0


def _condition(truth, altitude: float | None, airspeed: float | None, alpha_deg: float | None, mach: float | None) -> Condition:
    """The asked condition; what is not asked comes from the aircraft's default condition."""
    import numpy as np

    from sid.flight.condition import Condition

    given = [v for v in (airspeed, alpha_deg, mach) if v is not None]
    if len(given) > 1:
        raise ConfigError("give at most one of --airspeed, --alpha-deg and --mach")
    default = getattr(truth, "default_condition", None)
    if altitude is None:
        altitude = DEFAULT_ALTITUDE_M if default is None else default.altitude_m
    if not given:
        airspeed = DEFAULT_AIRSPEED_MPS if default is None else default.airspeed_mps
    return Condition(altitude, alpha_rad=None if alpha_deg is None else np.radians(alpha_deg), airspeed_mps=airspeed, mach=mach)


def _sensors(noise: list[str], noise_free: bool) -> SensorModel:
    from sid.flight.sensors import DEFAULT_NOISE, SensorModel

    table = {} if noise_free else dict(DEFAULT_NOISE)
    for item in noise:
        channel, sep, value = item.partition("=")
        if not sep:
            raise ConfigError(f"--noise '{item}': write CHANNEL=STD in SI units, e.g. --noise alpha=0.001")
        try:
            table[channel.strip()] = float(value)
        except ValueError:
            raise ConfigError(f"--noise '{item}': '{value}' is not a number") from None
    return SensorModel(noise=table)


def _rate(maneuver, rate: float | None) -> float:
    """The asked rate, else a tabulated (CSV) maneuver's own, else the default."""
    import numpy as np

    from maneuvers import Tabulated

    if rate is not None:
        return rate
    signals = [s.signal for segments in maneuver.channels.values() for s in segments]
    if signals and all(isinstance(s, Tabulated) for s in signals):
        return float(1.0 / np.median(np.diff(signals[0].t)))
    return DEFAULT_RATE_HZ


@app.command("simulate", epilog="Example: sidplan simulate --maneuver maneuver.toml --aircraft f16 --alpha-deg 12 "
                                "--out run1.csv")
def simulate_command(
    maneuver_path: Path = typer.Option(..., "--maneuver", metavar="MANEUVER", help="Maneuver file (TOML) or CSV t,de,da,dr of deviations from trim (rad)."),
    out: Path = typer.Option(..., "--out", metavar="RUN.csv", help="Flight record to write (RUN.csv and RUN.json)."),
    aircraft: str = typer.Option("f16", "--aircraft", metavar="NAME", help="Truth aircraft: f16 (JSBSim), table, or any JSBSim aircraft name."),
    altitude: float | None = typer.Option(
        None, "--altitude", metavar="M",
        help=f"Trim altitude, m (default: the aircraft's own, listed above; table aircraft {DEFAULT_ALTITUDE_M:g})."),
    airspeed: float | None = typer.Option(
        None, "--airspeed", metavar="M/S",
        help="Trim true airspeed, m/s (default, when no other is given: the aircraft's own, listed above; "
             f"table aircraft {DEFAULT_AIRSPEED_MPS:g})."),
    alpha_deg: float | None = typer.Option(None, "--alpha-deg", metavar="DEG", help="Trim angle of attack, deg."),
    mach: float | None = typer.Option(None, "--mach", metavar="MACH", help="Trim Mach number."),
    rate: float | None = typer.Option(None, "--rate", metavar="HZ", help=f"Sample rate, Hz (default: a CSV's own, else {DEFAULT_RATE_HZ:g})."),
    noise: list[str] = typer.Option([], "--noise", metavar="CHANNEL=STD", help="Sensor noise CHANNEL=STD (SI), repeatable; overrides the defaults."),
    noise_free: bool = typer.Option(False, "--noise-free", help="No sensor noise except what --noise adds."),
    turbulence: str | None = typer.Option(None, "--turbulence", metavar="LEVEL", help="Dryden turbulence: light, moderate, severe or an RMS in m/s."),
    pitch_hold: bool = typer.Option(False, "--pitch-hold", help="Alpha-tracking elevator loop (JSBSim aircraft); de records the surface flown."),
    seed: int = typer.Option(0, "--seed", metavar="N", help="Random seed of the sensor-noise and turbulence draws (the same seed, the same record)."),
) -> None:
    """Fly a maneuver on a truth aircraft from trim and write a flight record (CSV and JSON sidecar).

    Default trim conditions of JSBSim aircraft (altitude, true airspeed): DEFAULTS. Any other
    JSBSim aircraft trims at 3000 m at the airspeed of lift coefficient 0.4 (at most Mach 0.8).
    The record's sidecar names the aircraft's default condition under truth_default_condition.
    """
    import numpy as np

    from maneuvers import load_maneuver
    from sid.truth import make_truth
    from sid.flight.turbulence import Dryden

    with user_errors():
        maneuver = load_maneuver(maneuver_path)
        samples = maneuver.sample(_rate(maneuver, rate))
        truth = make_truth(aircraft if aircraft in ("table",) or ":" in aircraft else f"jsbsim:{aircraft}", pitch_hold=pitch_hold)
        condition = _condition(truth, altitude, airspeed, alpha_deg, mach)
        say(f"{truth.name}: trimming at {condition.describe()} and flying {maneuver.duration:g} s ...")
        trim = truth.trim(condition)
        gusts = None
        if turbulence is not None:
            gusts = Dryden.from_intensity(float(turbulence) if turbulence.replace(".", "", 1).isdigit() else turbulence)
        record = truth.fly({"t": samples.t, "de": samples.de, "da": samples.da, "dr": samples.dr}, trim,
                           sensors=_sensors(noise, noise_free), turbulence=gusts, seed=seed)
        record.write(out)
        typer.echo(
            f"{truth.name}: trimmed at {condition.describe()} (V {trim.state['V']:.1f} m/s, alpha "
            f"{np.degrees(trim.state['alpha']):.2f} deg, Mach {trim.mach:.3f}); flew {record.duration:.2f} s at "
            f"{1.0 / record.dt:.4g} Hz; wrote {out} and {out.with_suffix('.json')}"
        )


simulate_command.__doc__ = simulate_command.__doc__.replace("DEFAULTS", describe_table())
