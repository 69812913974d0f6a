"""Every file in examples/ is read by the reader it is written for (found by content, so a new file
is covered as soon as it is added)."""
import ast
import tomllib
from pathlib import Path

import numpy as np
import pytest

from maneuvers import load_maneuver
from planner.campaign import CampaignConfig
from planner.config import Experiment
from sid.data.convert import ColumnMap
from sid.model.spec import ModelSpec

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FILES = sorted(p for p in EXAMPLES.rglob("*") if p.is_file())


def test_the_examples_are_found():
    assert len(FILES) >= 10


@pytest.mark.parametrize("path", FILES, ids=[str(p.relative_to(EXAMPLES)) for p in FILES])
def test_every_example_is_read(path):
    if path.suffix == ".py":
        ast.parse(path.read_text(encoding="utf-8"), filename=str(path))  # run by tests/planner/test_pytest_plugin.py
        return
    assert path.suffix == ".toml", f"{path}: no reader for this kind of example"
    sections = set(tomllib.loads(path.read_text(encoding="utf-8")))
    if "maneuver" in sections:
        samples = load_maneuver(path).sample(50.0)
        assert any(np.any(getattr(samples, c) != 0.0) for c in ("de", "da", "dr"))
    elif "campaign" in sections:
        campaign = CampaignConfig.read(path)
        assert campaign.alpha_deg and campaign.experiment.model.parameter_names
    elif "truth" in sections:
        experiment = Experiment.read(path)
        assert experiment.model.parameter_names and experiment.limits is not None and experiment.targets
    elif "coefficients" in sections:
        assert ModelSpec.read(path).parameter_names
    elif "columns" in sections:
        assert "t" in ColumnMap.read(path).columns
    else:
        pytest.fail(f"{path}: sections {sorted(sections)} match no reader")
