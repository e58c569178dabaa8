"""One place that turns the ``rng`` argument of every random function into a Generator."""

from __future__ import annotations

import numbers

import numpy as np

from .errors import InputError

__all__ = ["as_generator", "spawn", "RandomLike"]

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


def spawn(rng: np.random.Generator) -> np.random.Generator:
    """A generator whose stream is independent of ``rng``'s, which it leaves where it is.

    ``rng.spawn(1)[0]`` (numpy >= 1.25), written with the bit generator's seed sequence so
    that older numpy gives the same stream; a generator without a seed sequence to spawn
    from is seeded from one draw of ``rng`` instead.
    """
    bit = rng.bit_generator
    sequence = getattr(bit, "seed_seq", None) or getattr(bit, "_seed_seq", None)
    if isinstance(sequence, np.random.SeedSequence):
        return np.random.Generator(type(bit)(sequence.spawn(1)[0]))
    return np.random.default_rng(int(rng.integers(2 ** 63)))
