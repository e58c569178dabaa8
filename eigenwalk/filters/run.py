"""One predict/update loop for every filter of filterpy's shape."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

__all__ = ["run_filter"]


def run_filter(f: Any, zs: Iterable[Any], saver: Any = None, *,
               predict_kw: dict[str, Any] | None = None,
               update_kw: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Call ``f.predict(); f.update(z)`` for each observation and collect the posteriors.

    Works for any :class:`~eigenwalk.filters.Filter`: filterpy's ``KalmanFilter`` (whose
    ``x`` is a column vector (d, 1), flattened here), ``UnscentedKalmanFilter``,
    ``ExtendedKalmanFilter`` (whose ``update`` needs ``HJacobian`` and ``Hx``: pass them
    in ``update_kw``) and :class:`~eigenwalk.filters.ParticleFilter`.

    Parameters
    ----------
    f : Filter
        Object with ``predict()``, ``update(z)``, ``x`` and ``P``.
    zs : iterable
        Observations, one per step.
    saver : filterpy.common.Saver, optional
        ``saver.save()`` is called after each update.
    predict_kw, update_kw : dict, optional
        Keyword arguments for every ``predict`` and every ``update`` call (a control
        input ``u``, an EKF's ``HJacobian`` and ``Hx``, or a particle filter model's
        keywords).

    Returns
    -------
    means : ndarray, shape (T, d)
        ``f.x`` after each update, as 1-D vectors.
    covs : ndarray, shape (T, d, d)
        Copies of ``f.P`` after each update.

    Raises
    ------
    TypeError
        When ``f`` lacks one of ``predict``, ``update``, ``x``, ``P``.
    """
    missing = [name for name in ("predict", "update", "x", "P") if not hasattr(f, name)]
    if missing:
        raise TypeError(
            f"run_filter needs a filter with predict(), update(z), x and P; "
            f"{type(f).__name__} lacks {', '.join(missing)}")
    predict_kw = dict(predict_kw or {})
    update_kw = dict(update_kw or {})
    means: list[np.ndarray] = []
    covs: list[np.ndarray] = []
    for z in zs:
        f.predict(**predict_kw)
        f.update(z, **update_kw)
        means.append(np.array(f.x, dtype=float).reshape(-1))
        covs.append(np.atleast_2d(np.array(f.P, dtype=float)))
        if saver is not None:
            saver.save()
    if not means:
        d = np.size(f.x)
        return np.empty((0, d)), np.empty((0, d, d))
    return np.stack(means), np.stack(covs)
