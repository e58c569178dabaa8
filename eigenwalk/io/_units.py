"""Unit conversions of the readers: the one place where degrees become radians.

Every reader and writer in :mod:`eigenwalk.io` converts through these functions, so that
the in-memory convention (radians, metres) is decided here and nowhere else.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ANGLE_UNITS", "angle_factor", "to_radians", "inch_length_scale"]

#: Radians per unit for the angle units that file headers may declare.
ANGLE_UNITS = {"deg": np.pi / 180.0, "degrees": np.pi / 180.0, "rad": 1.0, "radians": 1.0}

#: Metres per inch; CMU's lengths are inches divided by the ASF ``length`` value.
_METRES_PER_INCH = 2.54 / 100.0


def angle_factor(unit: str) -> float:
    """Radians per unit of an angle.

    Parameters
    ----------
    unit : str
        ``"deg"``/``"degrees"`` or ``"rad"``/``"radians"``, case-insensitive.

    Returns
    -------
    float
        Radians per ``unit``.

    Raises
    ------
    KeyError
        For an unknown unit; callers turn it into a :class:`~eigenwalk.errors.ParseError`
        that names the file and line.
    """
    return ANGLE_UNITS[unit.lower()]


def to_radians(values: np.ndarray, unit: str = "deg") -> np.ndarray:
    """Angles converted to radians.

    Parameters
    ----------
    values : array_like, any shape
        Angles in ``unit``.
    unit : str
        As for :func:`angle_factor` (default degrees).

    Returns
    -------
    ndarray, same shape, float64
        Radians.
    """
    return np.asarray(values, dtype=np.float64) * angle_factor(unit)


def inch_length_scale(length: float) -> float:
    """Metres per ASF length unit for an ASF that declares ``:units length`` = ``length``.

    CMU's FAQ: the lengths on disk are inches times ``length`` (0.45), so one unit is
    ``(1 / length) * 2.54 / 100`` metres (0.056444 m for 0.45).

    Parameters
    ----------
    length : float
        The ASF's ``:units length`` value.

    Returns
    -------
    float
        Metres per ASF length unit.
    """
    return (1.0 / length) * _METRES_PER_INCH
