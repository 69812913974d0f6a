"""The benchmarks' own bookkeeping (the figures themselves are printed by each benchmark, not tested here)."""
from types import SimpleNamespace

import numpy as np

from benchmarks import campaign, design_vs_baseline
from planner.plan import MonteCarlo


def test_design_benchmark_without_draws_skips_the_monte_carlo_and_says_so(capsys):
    """``--draws 0`` skips the noise draws (as ``[design] monte_carlo = 0`` does) instead of failing on an
    empty set of fits, and the row says the Monte Carlo was not run; with draws the row prints their scatter."""
    assert design_vs_baseline._scatter(None, None, 0) is None  # nothing flown: a draw would fail on None
    evaluation = SimpleNamespace(worst_bound=("CY: da", 0.123), duration=10.0)
    design_vs_baseline._row("table", 12.0, "baseline", evaluation, 1.0, False, None, None, None)
    skipped = capsys.readouterr().out
    assert "not run" in skipped and "12.30" in skipped and "CY: da" in skipped
    mc = MonteCarlo(20, ("CY: da", "CY: 1"), np.zeros(2), np.array([0.9, 5.0]), np.array([1.0, 1.0]))
    design_vs_baseline._row("table", 12.0, "baseline", evaluation, 1.0, False, mc, None, None)
    flown = capsys.readouterr().out
    assert "not run" not in flown and "0.90-0.90" in flown  # the constant CY: 1 is left out of the scatter


def test_the_campaign_benchmarks_duration_replaces_every_points_longest_maneuver_and_leaves_the_example(tmp_path):
    """``benchmarks/campaign.py --duration`` measures a longer card on the family's experiment without
    editing the example users run: the config's limits change, the file and its other limits do not."""
    family = campaign.FAMILIES["longitudinal"]
    text = family.experiment.read_text()
    as_file = campaign.config(family, [20.0, 25.0], tmp_path / "file.toml").experiment.limits
    longer = campaign.config(family, [20.0, 25.0], tmp_path / "longer.toml", 15.0).experiment.limits
    assert as_file.duration == 10.0 and longer.duration == 15.0
    assert (longer.amplitude, longer.excursion) == (as_file.amplitude, as_file.excursion)
    assert family.experiment.read_text() == text
