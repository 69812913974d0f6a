"""maneuvers.flyable: the pilot's rules find every breach, and the sequence card reads the signals right."""
import numpy as np
import pytest

from maneuvers import Doublet, HalfSinePulse, Maneuver, ManeuverError, Multisine, Multistep, Pulse, Sine, SineDoublet
from maneuvers.flyable import PilotRules, edges, sequence, width


def flyable() -> Maneuver:
    return Maneuver(channels={
        "dr": [(0.0, HalfSinePulse(0.17, 2.5)), (6.0, Multistep(-0.1, 0.4, (3, 2, 1, 1)))],
        "da": [(2.5, SineDoublet(0.12, 2.4)), (8.8, Sine(0.05, 1.25, 0.8))],
    }, duration=12.0)


def test_a_flyable_maneuver_breaks_no_rule():
    assert PilotRules().violations(flyable()) == []
    PilotRules().check(flyable())


@pytest.mark.parametrize("channels, rules, words", [
    ({"da": [(0.05, Doublet(0.1, 1.0))]}, PilotRules(), "edge at 0.05 s is off the 0.1 s grid"),
    ({"da": [(0.0, Doublet(0.1, 1.05))]}, PilotRules(), "edge at 1.05 s is off the 0.1 s grid"),
    ({"da": [(0.0, Multistep(0.1, 0.2, (3, 2, 1, 1)))]}, PilotRules(), "a step of 0.2 s is shorter than 0.3 s"),
    ({"da": [(0.0, Sine(0.1, 2.5, 0.8))]}, PilotRules(), "a step of 0.2 s is shorter than 0.3 s"),
    ({"da": [(0.0, Pulse(0.1, 1.0)), (2.0, Pulse(0.1, 1.0))]}, PilotRules(max_signals=1), "2 signals, more than 1"),
    ({"da": [(0.0, Doublet(0.1, 1.0)), (1.5, Pulse(0.1, 1.0))]}, PilotRules(), "starts before the doublet"),
    ({"da": [(0.0, Multisine(2.0, (1, 2), (0.1, 0.1), (0.0, 0.0)))]}, PilotRules(), "not a classical signal"),
    ({"da": [(0.0, Doublet(0.1, 0.5))]}, PilotRules(min_width_s=0.6), "shorter than 0.6 s"),
    ({"da": [(0.0, Doublet(0.1, 0.5))]}, PilotRules(grid_s=0.2), "off the 0.2 s grid"),
])
def test_each_breach_is_named(channels, rules, words):
    maneuver = Maneuver(channels=channels, duration=10.0)
    found = rules.violations(maneuver)
    assert len(found) == 1 and words in found[0], found
    with pytest.raises(ManeuverError, match="not flyable by hand"):
        rules.check(maneuver)


def test_edges_are_the_steps_and_zero_crossings():
    assert np.allclose(edges(Multistep(0.1, 0.5, (2, 1, 1))), [0.0, 1.0, 1.5, 2.0])
    assert np.allclose(edges(SineDoublet(0.1, 2.0)), [0.0, 1.0, 2.0])
    sine = Sine(0.1, 0.5, 4.0)
    assert np.allclose(edges(sine), [0.0, 1.0, 2.0, 3.0, 4.0])
    crossings = edges(sine)[1:-1]
    assert np.allclose(sine.sample(crossings - 1e-9) * sine.sample(crossings + 1e-9) < 0.0, True)


def test_the_sequence_card_lists_shape_amplitude_start_and_width_in_time_order():
    card = sequence(flyable())
    assert [(e.channel, e.shape, e.start_s) for e in card] == [
        ("dr", "half sine pulse", 0.0), ("da", "sine doublet", 2.5), ("dr", "3-2-1-1 multistep", 6.0),
        ("da", "sine (1 period)", 8.8)]
    assert [e.width_s for e in card] == pytest.approx([2.5, 1.2, 0.4, 0.4])
    assert [e.amplitude for e in card] == [0.17, 0.12, -0.1, 0.05]
    assert width(Pulse(0.1, 0.7)) == 0.7 and width(Doublet(0.1, 0.9)) == 0.9
