"""Unit conversions of the readers: the one place where degrees become radians.

Every reader and writer in :mod:`eigenwalk.io` converts through these functions, so that
the in-memory convention (radians, metres) is decided here and nowhere else.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ANGLE_UNITS", "angle_factor", "to_radians", "inch_length_scale", "to_metres"]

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


def to_metres(values, scale: float) -> tuple[np.ndarray, int | None, str]:
    """Finite lengths in file units converted to metres, and what overflowed.

    The readers check that a file's values are finite before they scale them, and a
    large value times a scale over 1 (``length 0.01`` in an ASF is 2.54 m per unit) can
    be beyond the range of a float: each reader refuses it, naming its line.

    Parameters
    ----------
    values : array_like, any shape
        Finite lengths in file units.
    scale : float
        Metres per file unit (positive, finite).

    Returns
    -------
    metres : ndarray, same shape, float64
        ``values * scale`` (computed without numpy's overflow warning).
    bad : int or None
        The flat index of the first value whose product is infinite; None when none is.
    problem : str
        For the reader's message when ``bad`` is not None: that value and ``scale``.
    """
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(over="ignore"):
        metres = values * scale
    beyond = np.flatnonzero(~np.isfinite(metres))
    if not beyond.size:
        return metres, None, ""
    bad = int(beyond[0])
    return metres, bad, (f"{values.flat[bad]:g} is beyond the range of a float once "
                         f"scaled to metres ({scale:g} m per unit)")
