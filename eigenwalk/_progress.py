"""Progress bars that show on a terminal and stay quiet in pipes, tests and when asked."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")

__all__ = ["progress"]


def progress(iterable: Iterable[T], desc: str, *, total: int | None = None,
             quiet: bool | None = None, unit: str = "it") -> Iterator[T]:
    """Iterate over ``iterable`` with a tqdm bar on stderr.

    Parameters
    ----------
    iterable : iterable
        What to iterate over.
    desc : str
        Label shown before the bar.
    total : int, optional
        Number of items when ``iterable`` has no ``len``.
    quiet : bool or None
        True hides the bar, False forces it; None (default) shows it only when stderr is
        a terminal.
    unit : str
        Unit name shown in the rate.
    """
    if quiet is None:
        try:
            quiet = not sys.stderr.isatty()
        except (AttributeError, ValueError, OSError):   # no stderr, or a closed one
            quiet = True
    if quiet:
        yield from iterable
        return
    from tqdm.auto import tqdm

    yield from tqdm(iterable, desc=desc, total=total, unit=unit, leave=False)
