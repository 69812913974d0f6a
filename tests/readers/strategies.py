"""Hypothesis strategies for the readers' property tests: valid files with one thing spoilt, and garbage.

A reader given any input must return a parsed object or raise one error that is the user's to fix
(:class:`~sid.errors.SidplanError`; :class:`~maneuvers.errors.ManeuverError` for maneuvers, which
depend on nothing of ours); any other exception is a bug the CLI would show as a traceback.
"""
from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import tomli_w
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

# The number of examples is the profile's (tests/conftest.py): few on every run.
FAST = settings(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

ROOT = Path(__file__).resolve().parents[2]

names = st.sampled_from(["t", "V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h", "ax", "ay", "az",
                         "de", "da", "dr", "rho", "x", "", " ", "t "]) | st.text(max_size=6)
numbers = (st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10**20, 10**20)
           | st.sampled_from([0, 1, -1, 0.5, 1e-300, 1e300]))
scalars = st.booleans() | st.integers(-2**63, 2**63 - 1) | st.floats() | st.text(max_size=8) | names
toml_values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(names, inner, max_size=4),
                           max_leaves=8)
json_values = st.recursive(st.none() | scalars, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(names, inner, max_size=4), max_leaves=8)


def load_toml(path: Path) -> dict[str, Any]:
    return tomllib.loads(path.read_text(encoding="utf-8"))


def _paths(tree: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path into nested dicts and lists (the root excluded)."""
    out = []
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        out.extend(_paths(value, prefix + (key,)))
    return out


@st.composite
def spoilt(draw, base: dict[str, Any], values=toml_values) -> dict[str, Any]:
    """``base`` with one to three places replaced by another value, deleted, or given an extra key."""
    tree = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(tree)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = tree
        for key in path[:-1]:
            parent = parent[key]
        action = draw(st.sampled_from(["replace", "delete", "add"]))
        if action == "replace":
            parent[path[-1]] = draw(values)
        elif action == "delete":
            del parent[path[-1]]
        elif isinstance(parent, dict):
            parent[draw(names)] = draw(values)
        else:
            parent.append(draw(values))
    return tree


def toml_text(data: dict[str, Any]) -> str | None:
    """``data`` as TOML, or None when TOML cannot hold it (a list mixing tables and values)."""
    try:
        return tomli_w.dumps(data)
    except (TypeError, ValueError):
        return None


csv_cells = st.one_of(numbers.map(repr), st.sampled_from(["", " ", "nan", "inf", "-inf", "1e999", "0x10", "1,5", "\"", "1;2"]),
                      st.text(max_size=5))


@st.composite
def csv_text(draw, header=names) -> str:
    """A CSV of a header and rows of cells, numbers mostly, some rows of the wrong width."""
    head = draw(st.lists(header, min_size=1, max_size=5))
    width = len(head)
    rows = draw(st.lists(st.lists(csv_cells, min_size=max(width - 1, 0), max_size=width + 1), max_size=6))
    separator = draw(st.sampled_from([",", ",", ";", "\t"]))
    lines = [separator.join(head)] + [separator.join(r) for r in rows]
    return "\n".join(lines) + draw(st.sampled_from(["", "\n", "\n\n", "\r\n"]))
