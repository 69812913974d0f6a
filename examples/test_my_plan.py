"""Check in your own test suite that a maneuver will identify what you need, before it is flown.

Run it with ``pytest examples/test_my_plan.py``. The ``identifiability`` fixture comes with sidplan
(a pytest plugin: nothing to import). Give it a maneuver (a ``Maneuver``, a maneuver file, the
``maneuver.csv`` that ``sidplan design`` writes, or a ``Plan``) and the experiment: either an
experiment file (``experiment="experiment.toml"``) or the truth aircraft, identification model and
trim condition as keywords. It flies the maneuver on the truth aircraft with sensor noise, determines
the model's structure, estimates it and returns the predicted Cramér-Rao bounds; ``assert_bound`` and
``assert_identifiable`` fail with the bound achieved, the target, and the weak directions of the
information that spoil it. Tests asking about the same maneuver share one evaluation.

Here: Hall, Gupta and Tyler's lateral baseline input (a rudder half-sine pulse, then an aileron sine doublet) on
sidplan's table aircraft at 10 deg angle of attack, against the lateral model of ``models/``.
"""
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def seed_baseline(identifiability):
    """What Hall, Gupta and Tyler's baseline input identifies on the table aircraft at alpha 10 deg, 4572 m."""
    return identifiability(
        HERE / "lateral-baseline.toml",
        aircraft="table",
        model=HERE / "models" / "lateral.toml",
        condition={"alpha_deg": 10.0, "altitude_m": 4572.0},
        targets={"rel_crb": 0.10},
    )


def test_static_stability_derivatives_within_ten_percent(seed_baseline):
    for parameter in ("CY: beta", "Cl: beta", "Cn: beta"):
        seed_baseline.assert_bound(parameter, rel=0.10)


def test_aileron_and_rudder_power_are_identifiable(seed_baseline):
    seed_baseline.assert_identifiable("Cl: da")
    seed_baseline.assert_identifiable("Cn: dr")


def test_roll_damping_to_two_percent(seed_baseline):
    bound = seed_baseline.assert_bound("Cl: phat", rel=0.02)
    assert bound.value < 0.0, "roll damping must come out stable"
