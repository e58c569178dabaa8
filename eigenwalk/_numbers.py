"""Scalar checks shared by the public boundaries: what counts as a real number."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["real", "positive", "all_numbers"]


def real(value) -> float:
    """``value`` as a float: NaN unless it is a real number (a bool or text is not),
    +-inf for an integer too large for a float (which JSON headers can hold)."""
    if isinstance(value, (bool, np.bool_, str, bytes)):
        return math.nan
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf
    except (TypeError, ValueError):
        return math.nan


def positive(value) -> bool:
    """Whether ``value`` is a real number, finite and > 0."""
    number = real(value)
    return math.isfinite(number) and number > 0


def all_numbers(value) -> bool:
    """Whether ``value`` is a number or nested lists of numbers, as JSON holds them: ints
    and floats, never a bool, text or null (which numpy's conversion would turn into
    1.0, a parsed number or NaN)."""
    if isinstance(value, (list, tuple)):
        return all(all_numbers(v) for v in value)
    return isinstance(value, (int, float)) and not isinstance(value, bool)
