"""The warning of an iterative fit that stopped at its limit (the alignment and the
functional PCA), so that both say it in the same words."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .._warnings import warn

__all__ = ["warn_not_converged"]


def warn_not_converged(what: str, max_iter: int, steps: str, errors: Sequence[float],
                       tol: float, *, detail: str = "",
                       remedy: str = "raise max_iter (--max-iter) or tol") -> None:
    """Warn that ``what`` stopped after ``max_iter`` ``steps`` without converging.

    Parameters
    ----------
    what : str
        The fit, as the message begins ("alignment").
    max_iter : int
        The limit it reached.
    steps : str
        What it counts ("offset updates", "iterations").
    errors : sequence of float
        Its error after each step; the last relative improvement is that of the last two
        (not said when there are fewer, or the one before last is zero).
    tol : float
        The relative improvement it stops below.
    detail : str, optional
        Said after the tolerance, in the same parentheses.
    remedy : str, optional
        What to do, at the end.

    Warns
    -----
    UserWarning
        Always.
    """
    change = (errors[-2] - errors[-1]) / errors[-2] \
        if len(errors) > 1 and errors[-2] != 0 else math.nan
    said = ("" if math.isnan(change) else f"last relative improvement {change:.3g}, ") \
        + f"tol {tol:g}" + (f"; {detail}" if detail else "")
    # at the line that called into eigenwalk, whether the fit was called directly or
    # through learn_prior
    warn(f"{what} stopped after max_iter={max_iter} {steps} without converging "
         f"({said}): {remedy}")
