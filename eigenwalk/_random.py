"""One place that turns the ``rng`` argument of every random function into a Generator."""

from __future__ import annotations

import numbers

import numpy as np

from .errors import InputError

__all__ = ["as_generator", "RandomLike"]

RandomLike = "np.random.Generator | int | None"


def as_generator(rng: np.random.Generator | int | None) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` for ``rng``.

    Parameters
    ----------
    rng : numpy.random.Generator, int or None
        An existing generator (returned as is, so that state is shared), a seed, or
        None for fresh OS entropy.
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or (isinstance(rng, numbers.Integral) and not isinstance(rng, bool)):
        if rng is not None and rng < 0:
            raise InputError(f"a seed must be an integer >= 0, got {rng}")
        return np.random.default_rng(rng)
    raise TypeError(
        f"rng must be a numpy.random.Generator, an int seed or None, not {type(rng).__name__}")
