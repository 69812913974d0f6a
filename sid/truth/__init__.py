"""Truth simulators behind one interface (:class:`sid.truth.base.TruthSimulator`).

``tables`` flies our own dynamics with gridded tables (no JSBSim needed); ``jsbsim`` flies a
JSBSim aircraft as a bare airframe.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from sid.errors import ConfigError

if TYPE_CHECKING:  # base needs numpy, which the defaults table of ``simulate --help`` does not
    from sid.truth.base import TruthSimulator


def make_truth(name: str, *, pitch_hold: bool = False) -> TruthSimulator:
    """A truth simulator by the experiment file's name: ``table``, ``jsbsim:NAME`` or a JSBSim aircraft name.

    ``pitch_hold`` adds an alpha-tracking elevator loop (JSBSim aircraft only).
    """
    if name == "table":
        if pitch_hold:
            raise ConfigError("pitch_hold is available for JSBSim aircraft only; the table aircraft flies open loop")
        from sid.truth.tables import TableTruth

        return TableTruth()
    aircraft = name.split(":", 1)[1] if name.startswith("jsbsim:") else name
    if not aircraft:
        raise ConfigError(f"truth aircraft '{name}': give a JSBSim aircraft after 'jsbsim:', e.g. 'jsbsim:f16'")
    from sid.truth.jsbsim import JSBSimTruth

    return JSBSimTruth(aircraft, pitch_hold=pitch_hold)
