"""A flight-test campaign across the envelope: a designed maneuver per trim, joined into a global model.

Hall, Gupta and Tyler identify local models along alpha and join them into Eq. (1) with polynomials
in alpha. At each trim alpha of ``[campaign] alpha_deg`` (at the condition's altitude) the campaign
designs that point's maneuver with the loop of :mod:`planner.loop` (the experiment's limits, its
excursion limits keeping the flight from departing), flies the final maneuver once more on the truth
with a fresh noise draw and identifies it (structure determination, then maximum likelihood, as
:func:`planner.evaluate.evaluate` does); with ``[campaign] records = N`` it flies it N times from
the trim, N records each with its own noise draw, and identifies them together. The local estimates and their bounds are joined per
parameter by :func:`sid.estimation.global_model.fit_global` (``[campaign] join``: every order weighted, the default, or the selected one).

A point that cannot be trimmed, departs, leaves its excursion limits on every design, or cannot
be identified is kept with its status and the reason; only identified points enter the global
model. A derivative the structure step left out of a point's local model is estimated from the
same flight with it freed (:func:`planner.point_model.freed_derivatives`): the point joins that parameter's curve too. The pitch hold: as the file says; where it says nothing and the design may use the
elevator, it is switched on at the points where the bare airframe leaves its excursion limits (or
departs) under the baseline doublets. Points run in parallel on Dask (a ``LocalCluster`` unless a
scheduler address is given), or one after another in this process with ``workers=0``.
:func:`redraw` flies a campaign's designed maneuvers again with another noise draw and joins them
anew: how much of the global model one draw of the sensor noise decides.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from maneuvers.schedule import Maneuver
from planner.config import Experiment
from planner.evaluate import FIT_ITERATIONS, fly
from planner.loop import baseline, design, peak_excursions, record_excursions
from planner.parallel import dask_client, default_workers
from planner.point_model import freed_derivatives, values_at_trim
from sid.flight.condition import Condition, TrimPoint
from sid.display import Summarised
from sid.errors import ConfigError, SidplanError, SimulationError
from sid.data.files import atomic_write, read_toml
from sid.estimation.global_model import JOINS, GlobalModel, fit_global
from sid.estimation.trim_values import TrimValues
from sid.identification import identify
from sid.truth import make_truth

STATUSES = ("identified", "untrimmable", "departed", "outside limits", "not identified")
"""What became of a point: only ``identified`` points enter the global model."""

MAX_DEFLECTION = 0.6
"""rad (34 deg): the travel assumed of a surface whose truth states no limits (the table aircraft)."""

SEED_STRIDE = 1000
"""Point k flies with the experiment's seed + SEED_STRIDE * (k + 1): independent noise at every point."""

DRAW_SEED = SEED_STRIDE // 2
"""The campaign flight of draw d at a point flies with that point's seed + DRAW_SEED + d: apart from
the design's flights (the point's seed + their iteration) and from every other point's. With N
records a draw, record r of draw d flies with the point's seed + DRAW_SEED + N d + r (one record:
the seeds above), so no two records of a campaign's draws share their noise."""


CAMPAIGN_KEYS = frozenset({"alpha_deg", "records", "join"})
"""The keys a ``[campaign]`` table may hold."""


@dataclasses.dataclass(frozen=True)
class CampaignConfig:
    """An experiment file with a ``[campaign]`` table.

    Attributes
    ----------
    experiment : the experiment, as ``sidplan design`` reads it (its condition gives the altitude).
    alpha_deg : the trim angles of attack, deg.
    auto_pitch_hold : the file leaves ``[truth] pitch_hold`` unset and the design may use the
        elevator: the hold is decided per point (module docstring).
    records : ``[campaign] records``: how many times each point's designed maneuver is flown from its
        trim, as separate records with their own noise, identified together (default 1).
    join : ``[campaign] join``: how the points' estimates of a parameter make its curve in alpha,
        ``average`` (default) or ``select`` (:data:`sid.estimation.global_model.JOINS`).
    """

    experiment: Experiment
    alpha_deg: tuple[float, ...]
    auto_pitch_hold: bool
    records: int = 1
    join: str = "average"

    @classmethod
    def read(cls, path: str | os.PathLike[str]) -> CampaignConfig:
        path = Path(path)
        return cls.from_dict(read_toml(path, "experiment file", ConfigError), source=str(path), base=path.parent)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str = "<experiment>", base: Path = Path(".")) -> CampaignConfig:
        data = dict(data)
        table = data.pop("campaign", None)
        if not isinstance(table, Mapping) or "alpha_deg" not in table:
            raise ConfigError(f"{source}: the [campaign] table with alpha_deg = [...] (trim angles of attack, deg) is missing")
        if set(table) - CAMPAIGN_KEYS:
            raise ConfigError(f"{source}: [campaign] has unknown key(s) {', '.join(sorted(set(table) - CAMPAIGN_KEYS))}")
        records = table.get("records", 1)
        if not isinstance(records, int) or isinstance(records, bool) or records < 1:
            raise ConfigError(f"{source}: [campaign] records must be a whole number of at least 1 (how many times each "
                              f"point's designed maneuver is flown from its trim, identified together), got {records!r}")
        join = table.get("join", "average")
        if join not in JOINS:
            raise ConfigError(f"{source}: [campaign] join must be one of {', '.join(JOINS)} (how the points make each "
                              f"parameter's curve in alpha: every order weighted, or the order the tests choose), got {join!r}")
        alphas = table["alpha_deg"]
        if (not isinstance(alphas, list) or not alphas
                or not all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in alphas)):
            raise ConfigError(f"{source}: [campaign] alpha_deg must be a non-empty list of numbers (deg), got {alphas!r}")
        if len(set(alphas)) != len(alphas):
            raise ConfigError(f"{source}: [campaign] alpha_deg lists a trim twice: {alphas}")
        experiment = Experiment.from_dict(data, source=source, base=base)
        if experiment.limits is None:
            raise ConfigError(f"{source}: a campaign designs every point's maneuver and needs a [limits] table")
        auto = "pitch_hold" not in data.get("truth", {}) and "de" in experiment.limits.amplitude and experiment.truth != "table"
        return cls(experiment, tuple(float(a) for a in sorted(alphas)), auto, records, join)


@dataclasses.dataclass(frozen=True)
class CampaignPoint:
    """One trim point of the campaign.

    Attributes
    ----------
    alpha_deg : the trim angle of attack asked, deg.
    status : one of :data:`STATUSES`; ``reason`` says why a point was not identified.
    trim : the trim flown from (None where it could not be trimmed).
    pitch_hold : whether the alpha-tracking elevator loop flew.
    maneuver : the designed maneuver's TOML text ("" where none was designed); ``duration`` in s.
    design : the loop's verdict: ``met`` and ``message``.
    estimates : parameter -> (value, std) of the campaign flight's maximum-likelihood estimate
        (std the coloured-residual Cramér-Rao bound, as ``identify`` gives it).
    peaks : response channel -> largest excursion from trim on the campaign flight (rad, rad/s).
    probe : where the truth is JSBSim, its local derivatives at the trim (coefficient -> variable -> value).
    at_trim : coefficient -> the local model's value and partial derivatives at the trim, with their
        covariance (:class:`~sid.estimation.trim_values.TrimValues`): the global model's cell slopes.
    left_out : parameter -> (value, std) of a derivative the structure step left out, estimated from
        the same flight with it freed (:func:`planner.point_model.freed_derivatives`); not part of the local model.
    flown : the designed maneuver was flown for identification (whatever became of that flight):
        :func:`redraw` flies it again.
    records : how many records of it were flown and identified together (0: none was flown).
    """

    alpha_deg: float
    status: str
    reason: str = ""
    trim: TrimPoint | None = None
    pitch_hold: bool = False
    maneuver: str = ""
    duration: float = 0.0
    design: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    estimates: Mapping[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    peaks: Mapping[str, float] = dataclasses.field(default_factory=dict)
    probe: Mapping[str, Mapping[str, float]] | None = None
    at_trim: Mapping[str, TrimValues] = dataclasses.field(default_factory=dict)
    left_out: Mapping[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    flown: bool = False
    records: int = 0

    @property
    def alpha(self) -> float:
        """The trim alpha flown (rad): the trim's, else the one asked."""
        return float(self.trim.state["alpha"]) if self.trim is not None else math.radians(self.alpha_deg)

    def to_json(self) -> dict[str, Any]:
        coefficients: dict[str, dict[str, dict[str, float]]] = {}
        for name, (value, std) in self.estimates.items():
            coef, term = name.split(": ", 1)
            coefficients.setdefault(coef, {})[term] = {"value": value, "std": std}
        return {
            "alpha_deg": self.alpha_deg, "status": self.status, "reason": self.reason,
            "condition": self.trim.to_dict() if self.trim is not None else None,
            "pitch_hold": self.pitch_hold, "records": self.records,
            "maneuver": {"duration": self.duration, "toml": self.maneuver} if self.maneuver else None,
            "design": dict(self.design), "coefficients": coefficients, "peaks": dict(self.peaks), "probe": self.probe,
            "at_trim": {c: v.to_json() for c, v in self.at_trim.items()},
            "left_out": {n: {"value": v, "std": s} for n, (v, s) in self.left_out.items()},
        }

    @property
    def joined(self) -> dict[str, tuple[float, float]]:
        """What the point gives the global model: its estimates and those of the derivatives left out."""
        return {**self.left_out, **self.estimates}


@dataclasses.dataclass(frozen=True, repr=False)
class Campaign(Summarised):
    """A campaign's points and the global model joined from the identified ones (None when none was).

    ``wall_time_s`` is the campaign's wall time; ``workers`` the Dask workers (0: this process).
    """

    config: CampaignConfig
    points: tuple[CampaignPoint, ...]
    global_model: GlobalModel | None
    wall_time_s: float
    workers: int

    @property
    def identified(self) -> tuple[CampaignPoint, ...]:
        return tuple(p for p in self.points if p.status == "identified")

    @property
    def reported(self) -> tuple[CampaignPoint, ...]:
        """The points that did not enter the global model."""
        return tuple(p for p in self.points if p.status != "identified")

    def to_json(self) -> dict[str, Any]:
        """``campaign.json``."""
        experiment = self.config.experiment
        return {
            "truth": experiment.truth, "model": experiment.model.name, "altitude_m": experiment.condition.altitude_m,
            "alpha_deg": list(self.config.alpha_deg), "records": self.config.records, "join": self.config.join,
            "points": [p.to_json() for p in self.points],
            "not_identified": [{"alpha_deg": p.alpha_deg, "status": p.status, "reason": p.reason} for p in self.reported],
            "wall_time_s": self.wall_time_s, "workers": self.workers,
        }

    def global_json(self) -> dict[str, Any]:
        """``global.json``: the global model, with what it was joined from."""
        if self.global_model is None:
            raise SimulationError(f"{self.config.experiment.source}: no point of the campaign was identified, so there is no global model")
        experiment = self.config.experiment
        return {"truth": experiment.truth, "model": experiment.model.name, "altitude_m": experiment.condition.altitude_m,
                "alpha_deg_identified": [p.alpha_deg for p in self.identified], **self.global_model.to_json()}

    def summary(self) -> str:
        lines = [f"campaign on {self.config.experiment.truth}, model '{self.config.experiment.model.name}': "
                 f"{len(self.identified)} of {len(self.points)} points identified in {self.wall_time_s:.1f} s"]
        for p in self.points:
            detail = (f"{len(p.estimates)} parameters, {p.duration:.1f} s maneuver" + (f" x {p.records}" if p.records > 1 else "")
                      + (", pitch hold" if p.pitch_hold else "")
                      if p.status == "identified" else p.reason)
            lines.append(f"  alpha {p.alpha_deg:5.1f} deg: {p.status}: {detail}")
        return "\n".join(lines)


def _point_experiment(experiment: Experiment, alpha_deg: float, index: int) -> Experiment:
    condition = Condition(experiment.condition.altitude_m, alpha_rad=math.radians(alpha_deg))
    return dataclasses.replace(experiment, condition=condition, monte_carlo=0, seed=experiment.seed + SEED_STRIDE * (index + 1))


def _within(peaks: Mapping[str, float], limits: Mapping[str, float]) -> dict[str, float]:
    """Channels over their excursion limit -> peak / limit."""
    return {c: peaks[c] / limits[c] for c in peaks if peaks[c] > limits[c]}


def _beyond_travel(truth, trim: TrimPoint) -> str:
    """The trim deflections outside the truth's control limits (or :data:`MAX_DEFLECTION` where it
    states none), as text; empty when every surface is within its travel."""
    limits = getattr(truth, "control_limits", {})
    out = []
    for ch in ("de", "da", "dr"):
        low, high = limits.get(ch, (-MAX_DEFLECTION, MAX_DEFLECTION))
        value = float(trim.controls[ch])
        if not low - 1e-9 <= value <= high + 1e-9:
            out.append(f"{ch} = {math.degrees(value):.1f} deg")
    return ", ".join(out)


def _needs_hold(experiment: Experiment, trim: TrimPoint) -> bool:
    """Whether the bare airframe leaves its excursion limits (or departs) under the baseline doublets."""
    truth = make_truth(experiment.truth, pitch_hold=False)
    try:
        record, _ = fly(dataclasses.replace(experiment, sensors=experiment.sensors.noiseless()), baseline(experiment),
                        truth=truth, trim=trim)
    except SimulationError:
        return True
    limits = experiment.limits.excursion
    return bool(_within(record_excursions([record], trim, limits), limits))


def fly_point(config: CampaignConfig, index: int) -> CampaignPoint:
    """Trim, design, fly and identify point ``index`` of ``config`` (see the module docstring)."""
    alpha_deg = config.alpha_deg[index]
    experiment = _point_experiment(config.experiment, alpha_deg, index)
    try:
        bare = make_truth(experiment.truth, pitch_hold=False)
        trim = bare.trim(experiment.condition)
    except SidplanError as err:
        return CampaignPoint(alpha_deg, "untrimmable", f"cannot be trimmed: {err}")
    beyond = _beyond_travel(bare, trim)
    if beyond:
        return CampaignPoint(alpha_deg, "untrimmable", f"the trim needs {beyond}, beyond the surface's travel")
    if config.auto_pitch_hold and not experiment.pitch_hold and _needs_hold(experiment, trim):
        experiment = dataclasses.replace(experiment, pitch_hold=True)
    hold = experiment.pitch_hold
    try:
        plan = design(experiment)
    except SimulationError as err:
        return CampaignPoint(alpha_deg, "departed", f"the design's flights departed: {err}", trim, hold)
    except SidplanError as err:
        return CampaignPoint(alpha_deg, "not identified", f"the design failed: {err}", trim, hold)
    maneuver = plan.final.maneuver
    common = dict(trim=trim, pitch_hold=hold, maneuver=maneuver.to_toml(), duration=float(maneuver.duration),
                  design={"met": plan.met, "message": plan.message})
    limits = experiment.limits.excursion
    over = _within(peak_excursions(plan.final.evaluation, trim, limits), limits)
    if over:
        worst = max(over, key=over.get)
        return CampaignPoint(alpha_deg, "outside limits", f"no design stayed within the excursion limits: the best overshoots "
                             f"{worst} by {100 * (over[worst] - 1):.0f} %", **common)
    return _fly_designed(experiment, maneuver, 0, config.records, common | {"alpha_deg": alpha_deg})


def _fly_designed(experiment: Experiment, maneuver: Maneuver, draw: int, records: int, common: Mapping[str, Any],
                  probe: Mapping[str, Mapping[str, float]] | None = None) -> CampaignPoint:
    """The campaign flight of a designed ``maneuver`` with the sensor noise of ``draw`` (0: the
    campaign's own), flown ``records`` times from the trim (:data:`DRAW_SEED`) and identified
    together; ``common`` holds the point's fields up to its design, ``probe`` the truth's derivatives
    at the trim where already known (they do not depend on the noise)."""
    trim, hold, limits = common["trim"], common["pitch_hold"], experiment.limits.excursion
    common = {**common, "flown": True, "records": records}
    truth = make_truth(experiment.truth, pitch_hold=hold)
    try:
        flown = [fly(experiment, maneuver, truth=truth, trim=trim, seed=experiment.seed + DRAW_SEED + records * draw + r)[0]
                 for r in range(records)]
        found = identify(flown, experiment.model, max_iter=FIT_ITERATIONS)
    except SimulationError as err:
        return CampaignPoint(status="departed", reason=f"the campaign flight departed: {err}", **common)
    except SidplanError as err:
        return CampaignPoint(status="not identified", reason=f"the campaign flight could not be identified: {err}", **common)
    peaks = record_excursions(flown, trim, limits)
    over = _within(peaks, limits)
    if over:
        worst = max(over, key=over.get)
        return CampaignPoint(status="outside limits", reason=f"the campaign flight overshot {worst} by {100 * (over[worst] - 1):.0f} %",
                             peaks=peaks, **common)
    estimate = found.estimate
    estimates = {n: (float(v), float(s)) for n, v, s in zip(estimate.names[: estimate.n_aero], estimate.values, estimate.crb_coloured)}
    left_out, freed = freed_derivatives(flown, found.structure.spec, estimate)
    return CampaignPoint(status="identified", estimates=estimates, peaks=peaks,
                         probe=_probe(truth, trim) if probe is None else probe,
                         at_trim=values_at_trim(estimate, trim, left_out, flown[0].aircraft, freed,
                                                np.concatenate([r["alpha"] for r in flown]) if all("alpha" in r for r in flown) else None),
                         left_out={e.name: v for e, v in left_out.items()}, **common)


def refly_point(config: CampaignConfig, point: CampaignPoint, draw: int) -> CampaignPoint:
    """``point`` of ``config`` with its designed maneuver flown again with the sensor noise of
    ``draw`` and identified anew (draw 0 repeats the campaign's own flight); a point whose maneuver
    was never flown (untrimmable, or no design within its limits) is returned as it is."""
    if not point.flown:
        return point
    index = config.alpha_deg.index(point.alpha_deg)
    experiment = dataclasses.replace(_point_experiment(config.experiment, point.alpha_deg, index), pitch_hold=point.pitch_hold)
    common = dict(alpha_deg=point.alpha_deg, trim=point.trim, pitch_hold=point.pitch_hold, maneuver=point.maneuver,
                  duration=point.duration, design=point.design)
    return _fly_designed(experiment, Maneuver.from_toml(point.maneuver), draw, config.records, common, point.probe)


def _probe(truth, trim: TrimPoint) -> dict[str, dict[str, float]] | None:
    from sid.truth.jsbsim import JSBSimTruth

    if not isinstance(truth, JSBSimTruth):
        return None
    from sid.truth.probe import probe_derivatives

    return {c: dict(d) for c, d in probe_derivatives(truth, trim).derivatives.items()}


def run_campaign(config: CampaignConfig, *, scheduler: str | None = None, workers: int | None = None,
                 progress: Callable[[str], None] | None = None) -> Campaign:
    """Every point of ``config`` and the global model of the identified ones.

    ``workers``: local Dask workers (default: one per core, at most one per point); 0 flies the
    points one after another in this process. ``scheduler``: a Dask scheduler address instead.
    """
    clock = time.perf_counter()
    points, used = _map(fly_point, config, [(i,) for i in range(len(config.alpha_deg))], scheduler, workers, progress)
    return _joined(config, points, clock, used)


def redraw(campaign: Campaign, draw: int, *, scheduler: str | None = None, workers: int | None = None,
           progress: Callable[[str], None] | None = None) -> Campaign:
    """``campaign`` with every point's designed maneuver flown again with the sensor noise of ``draw``
    (:func:`refly_point`; draw 0 is the campaign's own flight), identified and joined anew: the
    same designs, an independent noise draw of what they give. Workers as :func:`run_campaign`'s."""
    clock = time.perf_counter()
    config = campaign.config
    points, used = _map(refly_point, config, [(p, draw) for p in campaign.points], scheduler, workers, progress)
    return _joined(config, points, clock, used)


def _map(work: Callable[..., CampaignPoint], config: CampaignConfig, items: Sequence[Any], scheduler: str | None,
         workers: int | None, progress: Callable[[str], None] | None) -> tuple[list[CampaignPoint], int]:
    """``work(config, *item)`` for each item (a tuple), in order, on Dask or (``workers=0``, no
    scheduler) one after another in this process; the points and the workers used (0: this process)."""
    say = progress or (lambda line: None)
    points: list[CampaignPoint] = []
    if workers == 0 and scheduler is None:
        for args in items:
            points.append(work(config, *args))
            say(_line(points[-1]))
        return points, 0
    used = workers or default_workers(len(items))
    with dask_client(scheduler, workers=used) as client:
        futures = client.map(work, [config] * len(items), *zip(*items), pure=False)
        for future in futures:
            points.append(future.result())
            say(_line(points[-1]))
    return points, used


def _joined(config: CampaignConfig, points: Sequence[CampaignPoint], clock: float, workers: int) -> Campaign:
    """The campaign of ``points``, its global model joined from the identified ones; wall time since ``clock``."""
    identified = [p for p in points if p.status == "identified"]
    model = (fit_global([(p.alpha, p.joined) for p in identified], [p.at_trim for p in identified], join=config.join)
             if identified else None)
    return Campaign(config, tuple(points), model, time.perf_counter() - clock, workers)


def write_outputs(campaign: Campaign, out: Path, formats: Sequence[str] = ("html", "pdf")) -> None:
    """``campaign.json``, ``global.json`` and the report in ``formats`` into ``out`` (created if need be).

    Staged beside the outputs and moved in at the end: a failure leaves an earlier run in ``out`` whole.
    """
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out, prefix=".campaign-") as tmp:
        staging = Path(tmp)
        for name, payload in (("campaign.json", campaign.to_json()), ("global.json", campaign.global_json())):
            atomic_write(staging / name, json.dumps(payload, indent=2, allow_nan=False) + "\n")
        if formats:
            from planner.reporting.campaign import campaign_report
            from reports import write_report

            write_report(campaign_report(campaign), staging, formats)
        for item in staging.iterdir():
            os.replace(item, out / item.name)


def _line(point: CampaignPoint) -> str:
    return f"alpha {point.alpha_deg:.1f} deg: {point.status}" + (f" ({point.reason})" if point.reason else "")


def derivatives_at(data: Mapping[str, Any], alpha_deg: float) -> dict[str, Any]:
    """``sidplan derivatives``: the global model of ``global.json`` (``data``) at ``alpha_deg``.

    ``coefficients`` is shaped as ``identify``'s: coefficient -> term -> value and std (from the
    global fit), each with ``extrapolated`` where ``alpha_deg`` is outside that parameter's points.
    """
    model = GlobalModel.from_json(data)
    alpha = math.radians(alpha_deg)
    coefficients: dict[str, dict[str, dict[str, Any]]] = {}
    for name, (value, std) in model.at(alpha).items():
        coef, term = name.split(": ", 1)
        coefficients.setdefault(coef, {})[term] = {"value": value, "std": std,
                                                   "extrapolated": model.terms[name].extrapolated(alpha)}
    low, high = (math.degrees(a) for a in model.alpha_range)
    return {"alpha_deg": alpha_deg, "extrapolated": model.extrapolated(alpha), "flown_alpha_deg": [low, high],
            "coefficients": coefficients}

