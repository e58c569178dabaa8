"""The two interfaces of the filters package: what a model provides, what a filter provides.

A *model* (:class:`StateSpaceModel`) describes a hidden Markov process over all particles at
once, particles on the leading axis, as ``particles``' ``StateSpaceModel`` does with
``PX0``, ``PX`` and ``PY``; it knows nothing about the algorithm. A *filter*
(:class:`Filter`) is anything with filterpy's ``predict()``, ``update(z)``, ``x`` and ``P``:
filterpy's ``KalmanFilter`` and ``UnscentedKalmanFilter`` satisfy it as they are, and so
does :class:`eigenwalk.filters.ParticleFilter`, so one loop
(:func:`eigenwalk.filters.run_filter`) runs all three.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["StateSpaceModel", "TransitionDensity", "Filter"]


@runtime_checkable
class StateSpaceModel(Protocol):
    """A state-space model evaluated over a whole particle cloud at once.

    Optional keyword parameters, detected once from the method signatures when a
    :class:`~eigenwalk.filters.ParticleFilter` is built:

    - ``t`` in ``transition`` or ``log_likelihood``: the filter passes the time index of
      the current state (1 for the state drawn by the first ``predict``, as ``particles``
      numbers ``PX(t, xp)``).
    - ``x_prev`` in ``log_likelihood``: the filter passes the particles as they were before
      the last ``predict``, row i being the pre-transition state of particle i (like the
      ``xp`` of ``particles``' ``PY(t, xp, x)``).

    Any other keyword arguments given to ``predict(**kw)`` / ``update(z, **kw)`` are passed
    through unchanged.
    """

    def initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Draw ``n`` states from the initial distribution, shape (n, d)."""
        ...

    def transition(self, x: np.ndarray, rng: np.random.Generator, **kw: Any) -> np.ndarray:
        """Draw one successor of each row of ``x`` (n, d); returns a new array (n, d).

        ``x`` must not be written to: the filter keeps it (the previous posterior, and
        ``x_prev`` of a likelihood that takes one).
        """
        ...

    def log_likelihood(self, x: np.ndarray, z: Any, **kw: Any) -> np.ndarray:
        """Log density of the observation ``z`` given each row of ``x`` (n, d); shape (n,).

        ``x`` (and ``x_prev``, when declared) must not be written to: they are the
        filter's particles, which it gets read-only.
        """
        ...


@runtime_checkable
class TransitionDensity(Protocol):
    """A model that can also evaluate its transition density (used by the diagnostics)."""

    def transition_log_density(self, x: np.ndarray, x_prev: np.ndarray,
                               **kw: Any) -> np.ndarray:
        """Log density of row i of ``x`` (n, d) given row i of ``x_prev`` (n, d); shape (n,).

        Neither is written to (a filter's moves pass its particles, read-only).
        """
        ...


@runtime_checkable
class Filter(Protocol):
    """filterpy's filter shape: ``predict()``, ``update(z)``, state mean ``x``, covariance ``P``.

    ``x`` may be 1-D (UKF, ParticleFilter) or a column vector (filterpy's KalmanFilter).
    """

    x: Any
    P: Any

    def predict(self) -> Any:
        """Advance the state one step."""
        ...

    def update(self, z: Any) -> Any:
        """Condition the state on the observation ``z``."""
        ...
