"""Small experiments on the table aircraft (no JSBSim), shared by the planner tests."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def write_experiment(path: Path, targets="rel_crb = 0.15", limits="duration = 8.0\nda = 0.1\ndr = 0.1\nbeta = 0.12",
                     design="rate_hz = 25.0\niterations = 3\nmonte_carlo = 0", model="lateral") -> Path:
    """An experiment file on the table aircraft at 10 deg alpha on ``examples/models/MODEL.toml``;
    keyword arguments replace whole sections."""
    path.write_text(f"""
[truth]
aircraft = "table"
[condition]
alpha_deg = 10.0
altitude_m = 4572.0
[model]
file = "{ROOT / 'examples/models' / (model + '.toml')}"
[limits]
{limits}
[targets]
{targets}
[design]
{design}
""")
    return path


DECLARED = ("CY: beta", "CY: dr", "Cl: beta", "Cl: phat", "Cl: rhat", "Cl: da", "Cn: beta", "Cn: rhat", "Cn: dr")
"""The lateral model file's own terms. A blanket 15 % is out of reach within the experiment's limits:
structure determination selects the table aircraft's small CY: da, whose bound stays at 21-22 % over
eight iterations; reachable targets are those on the terms the model declares (the rest is held to
:data:`planner.evaluate.IDENTIFIABLE_REL`)."""

REACHABLE = "\n".join(f'"{name}" = 0.15' for name in DECLARED)
"""A ``[targets]`` body of 15 % on every one of :data:`DECLARED`."""


@pytest.fixture
def experiment_file(tmp_path):
    return lambda **sections: write_experiment(tmp_path / "experiment.toml", **sections)
