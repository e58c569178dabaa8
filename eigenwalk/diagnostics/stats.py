"""Weighted sample statistics used to compare an MCMC sample with a weighted particle cloud.

Everything here works one dimension at a time on plain arrays, so that it can be tested
against SciPy's unweighted versions and against repeated samples (integer weights).
"""

from __future__ import annotations

import math

import numpy as np

from .._numbers import wrap_into
from ..errors import InputError

__all__ = [
    "weighted_mean_std",
    "weighted_ks_statistic",
    "effective_sample_size",
    "circular_mean",
    "unwrap_around",
]

#: Mean resultant length below which a circular mean's direction is round-off.
_UNDIRECTED = 1e-9


def _check_period(period: float) -> float:
    value = float(period)
    if not (np.isfinite(value) and value > 0):
        raise InputError(f"period must be finite and > 0, got {period!r}")
    return value


def _check_sample(values: np.ndarray, weights: np.ndarray | None, name: str
                  ) -> tuple[np.ndarray, np.ndarray]:
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or values.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D array, got shape {values.shape}")
    if not np.isfinite(values).all():
        first = int(np.argmin(np.isfinite(values)))
        raise InputError(f"{name} must be finite; entry {first} is {values[first]}")
    return values, _normalised_weights(weights, values.shape[0], name)


def _normalised_weights(weights: np.ndarray | None, n: int, name: str) -> np.ndarray:
    """``weights`` (n,) checked and divided by their sum; equal weights for None."""
    if weights is None:
        return np.full(n, 1.0 / n)
    weights = np.asarray(weights, dtype=np.float64)
    if weights.shape != (n,):
        raise InputError(f"{name} weights have shape {weights.shape}, expected ({n},)")
    if not np.all(np.isfinite(weights)) or np.any(weights < 0) or weights.sum() <= 0:
        raise InputError(f"{name} weights must be finite, >= 0 and not all zero")
    return weights / weights.sum()


def weighted_mean_std(values: np.ndarray, weights: np.ndarray | None = None,
                      axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean and standard deviation along ``axis``.

    Parameters
    ----------
    values : ndarray, shape (n, ...)
        Samples along ``axis``.
    weights : ndarray, shape (n,), optional
        Non-negative weights (normalised here); equal weights when omitted.
    axis : int
        The sample axis.

    Returns
    -------
    mean, std : ndarray
        ``values``' shape without ``axis``. The standard deviation is the plug-in
        (divide by the total weight) estimate, which is what a particle filter's
        weighted cloud represents.
    """
    values = np.moveaxis(np.asarray(values, dtype=np.float64), axis, 0)
    n = values.shape[0]
    if n == 0:
        raise InputError("values hold no sample along axis")
    w = _normalised_weights(weights, n, "values'")
    w = w.reshape((n,) + (1,) * (values.ndim - 1))
    mean = np.sum(w * values, axis=0)
    var = np.sum(w * (values - mean) ** 2, axis=0)
    return mean, np.sqrt(var)


def weighted_ks_statistic(a: np.ndarray, b: np.ndarray, weights_a: np.ndarray | None = None,
                          weights_b: np.ndarray | None = None) -> float:
    """Two-sample Kolmogorov-Smirnov statistic with optional weights on either side.

    Parameters
    ----------
    a, b : ndarray, shape (n,) and (m,)
        The two samples.
    weights_a, weights_b : ndarray, optional
        Non-negative weights of the samples (normalised here); equal weights when omitted.

    Returns
    -------
    float
        ``sup_x |F_a(x) - F_b(x)|`` where ``F`` are the weighted empirical distribution
        functions. With equal weights this is :func:`scipy.stats.ks_2samp`'s statistic;
        integer weights give the statistic of the sample with points repeated.

    Notes
    -----
    Both empirical CDFs are step functions that jump only at sample values, so the
    supremum is attained at one of the pooled sample values, evaluated right-continuously.
    """
    a, wa = _check_sample(a, weights_a, "a")
    b, wb = _check_sample(b, weights_b, "b")
    order_a = np.argsort(a, kind="stable")
    order_b = np.argsort(b, kind="stable")
    a_sorted, cum_a = a[order_a], np.concatenate([[0.0], np.cumsum(wa[order_a])])
    b_sorted, cum_b = b[order_b], np.concatenate([[0.0], np.cumsum(wb[order_b])])
    grid = np.concatenate([a_sorted, b_sorted])
    cdf_a = cum_a[np.searchsorted(a_sorted, grid, side="right")]
    cdf_b = cum_b[np.searchsorted(b_sorted, grid, side="right")]
    return float(np.max(np.abs(cdf_a - cdf_b)))


def effective_sample_size(weights: np.ndarray) -> float:
    """Kish's effective sample size ``1 / sum(w_i^2)`` of normalised weights.

    Parameters
    ----------
    weights : ndarray, shape (n,)
        Non-negative weights, not all zero (normalised here).
    """
    _, w = _check_sample(np.zeros(np.size(weights)), weights, "ESS")
    return float(1.0 / np.sum(w ** 2))


def circular_mean(values: np.ndarray, period: float, weights: np.ndarray | None = None
                  ) -> float:
    """Weighted circular mean of ``values`` on a circle of length ``period``, in [0, period).

    Parameters
    ----------
    values : ndarray, shape (n,)
        Positions on the circle, any real number (taken modulo ``period``).
    period : float
        Circumference, > 0, in the units of ``values``.
    weights : ndarray, shape (n,), optional
        Non-negative weights; equal when omitted.

    Raises
    ------
    InputError
        When the mean has no direction: the weighted mean of the unit vectors at
        ``values`` is shorter than ``1e-9`` (e.g. two opposite points, or points spread
        evenly around the circle), so that its angle would be set by round-off.
    """
    values, w = _check_sample(values, weights, "circular values")
    period = _check_period(period)
    angle = 2.0 * np.pi * values / period
    sin, cos = np.sum(w * np.sin(angle)), np.sum(w * np.cos(angle))
    if math.hypot(sin, cos) < _UNDIRECTED * np.sum(w):
        raise InputError(
            f"the circular mean of {values.size} value(s) on a circle of length {period:g} "
            f"has no direction: they are spread evenly around it (mean resultant length "
            f"{math.hypot(sin, cos) / np.sum(w):.2g})")
    # wrap_into, not np.mod: a direction a rounding below 0 (0.9 and 0.1 on a circle of
    # length 1) would give ``period`` itself, outside [0, period)
    return float(wrap_into(np.arctan2(sin, cos) * period / (2.0 * np.pi), period))


def unwrap_around(values: np.ndarray, centre: float, period: float) -> np.ndarray:
    """Map ``values`` modulo ``period`` into ``[centre - period/2, centre + period/2)``.

    Parameters
    ----------
    values : ndarray, shape (...)
        Positions on the circle, any real number.
    centre : float
        Centre of the window, in the units of ``values``.
    period : float
        Circumference, > 0.

    Returns
    -------
    ndarray, shape (...)
        ``values`` shifted by whole periods into the window.

    Notes
    -----
    Linear statistics (mean, standard deviation, KS) of a periodic coordinate are taken
    in this window, which is meaningful while the distribution is concentrated well
    within half a period of ``centre``.
    """
    values = np.asarray(values, dtype=np.float64)
    period = _check_period(period)
    return centre + np.mod(values - centre + 0.5 * period, period) - 0.5 * period
