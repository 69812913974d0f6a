"""Checking and normalising the physical parameters of signals and maneuvers.

Every check raises :class:`~maneuvers.errors.ManeuverError` with a message that names the owner
(a signal kind or a maneuver part) and the parameter, so that a value read from a TOML file can be
traced back to the line that holds it. The helpers return plain Python values (``float``, ``int``,
tuples of them) so that frozen dataclasses holding them compare, hash and serialise exactly.
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Iterable

import numpy as np

from maneuvers.errors import ManeuverError


def real(owner: str, name: str, value: object) -> float:
    """``value`` as a finite float; bools and strings are refused (TOML would accept them)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ManeuverError(f"{owner}: {name} must be a number, got {value!r}.")
    number = float(value)
    if not math.isfinite(number):
        raise ManeuverError(f"{owner}: {name} must be finite, got {number!r}.")
    return number


def positive(owner: str, name: str, value: object, unit: str = "s") -> float:
    """``value`` as a finite float greater than zero (``unit`` is only for the message)."""
    number = real(owner, name, value)
    if number <= 0.0:
        raise ManeuverError(f"{owner}: {name} must be a positive number of {unit}, got {number!r}.")
    return number


def non_negative(owner: str, name: str, value: object, unit: str = "s") -> float:
    """``value`` as a finite float, zero or greater (``unit`` is only for the message)."""
    number = real(owner, name, value)
    if number < 0.0:
        raise ManeuverError(f"{owner}: {name} must be zero or a positive number of {unit}, got {number!r}.")
    return number


def integer(owner: str, name: str, value: object, minimum: int = 1) -> int:
    """``value`` as an int of at least ``minimum``; floats are refused even when whole."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ManeuverError(f"{owner}: {name} must be an integer, got {value!r}.")
    if value < minimum:
        raise ManeuverError(f"{owner}: {name} must be at least {minimum}, got {value}.")
    return int(value)


def reals(owner: str, name: str, values: object, length: int | None = None) -> tuple[float, ...]:
    """``values`` as a non-empty tuple of finite floats (of ``length`` items when given)."""
    array = _vector(owner, name, values, "fiu", "numbers")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise ManeuverError(f"{owner}: {name}[{bad[0]}] must be finite, got {float(array[bad[0]])!r}.")
    _check_length(owner, name, array, length)
    return tuple(array.astype(float).tolist())


def integers(owner: str, name: str, values: object, minimum: int = 1,
             length: int | None = None) -> tuple[int, ...]:
    """``values`` as a non-empty tuple of ints, each at least ``minimum``; floats are refused."""
    array = _vector(owner, name, values, "iu", "integers")
    bad = np.flatnonzero(array < minimum)
    if bad.size:
        raise ManeuverError(f"{owner}: {name}[{bad[0]}] must be at least {minimum}, got {int(array[bad[0]])}.")
    _check_length(owner, name, array, length)
    return tuple(array.astype(int).tolist())


def _vector(owner: str, name: str, values: object, kinds: str, what: str) -> np.ndarray:
    """``values`` as a non-empty 1-D array whose dtype kind is one of ``kinds`` (so no bools, no text)."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise ManeuverError(f"{owner}: {name} must be a list of {what}, got {values!r}.")
    items = values if isinstance(values, np.ndarray) else list(values)
    array = np.asarray(items)
    # numpy would quietly turn True into 1 beside numbers
    mixed_bool = not isinstance(items, np.ndarray) and any(type(v) is bool for v in items)
    if array.ndim != 1 or array.dtype.kind not in kinds or mixed_bool:
        raise ManeuverError(f"{owner}: {name} must be a flat list of {what}, got {_abridged(values)}.")
    if array.size == 0:
        raise ManeuverError(f"{owner}: {name} must not be empty.")
    return array


def _abridged(values: object) -> str:
    text = repr(list(values)) if not isinstance(values, np.ndarray) else repr(values.tolist())
    return text if len(text) <= 80 else text[:77] + "..."


def _check_length(owner: str, name: str, items: np.ndarray, length: int | None) -> None:
    if length is not None and items.size != length:
        raise ManeuverError(f"{owner}: {name} must have {length} items, got {items.size}.")
