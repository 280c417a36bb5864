"""Validation helpers shared by every public entry point.

Every error raised for bad *user input* is an :class:`InputError` (a
``ValueError``) whose message names the argument, what was expected and what was
got, on one line. The command-line layer turns it into exit status 2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = [
    "InputError",
    "as_finite_array",
    "check_choice",
    "check_finite",
    "check_positive",
]


class InputError(ValueError):
    """Bad input from a user: a wrong value, shape, unit or file content."""


def _describe(value) -> str:
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float, or raise :class:`InputError` if not a finite number."""
    if isinstance(value, bool):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a finite number, got {_describe(value)}") from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be a finite number, got {number!r}")
    return number


def check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0 (>= 0 with allow_zero)."""
    number = check_finite(name, value)
    if number < 0 or (number == 0 and not allow_zero):
        expected = "non-negative" if allow_zero else "positive"
        raise InputError(f"{name} must be {expected}, got {number!r}")
    return number


def check_choice(name: str, value, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise naming the valid ones."""
    options = tuple(choices)
    if value not in options:
        raise InputError(f"{name} must be one of {', '.join(map(str, options))}; got {value!r}")
    return value


def as_finite_array(name: str, value, *, ndim: int | None = None, shape=None) -> np.ndarray:
    """Return ``value`` as a float ndarray, checking finiteness and (optionally) its shape.

    ``shape`` may contain ``None`` for a free dimension.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be an array of numbers, got {_describe(value)}") from None
    if ndim is not None and array.ndim != ndim:
        raise InputError(f"{name} must have {ndim} dimension(s), got shape {array.shape}")
    if shape is not None:
        ok = array.ndim == len(shape) and all(
            want is None or want == got for want, got in zip(shape, array.shape)
        )
        if not ok:
            want = "x".join("n" if s is None else str(s) for s in shape)
            raise InputError(f"{name} must have shape {want}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = int(np.size(array) - np.count_nonzero(np.isfinite(array)))
        raise InputError(f"{name} must be finite, got {bad} non-finite value(s)")
    return array
