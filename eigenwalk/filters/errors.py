"""Errors raised by the particle filter when a model misbehaves or the weights collapse."""

from __future__ import annotations

from ..errors import EigenwalkError, InputError

__all__ = ["DegenerateWeightsError", "ModelError"]


class ModelError(InputError):
    """A model method returned something the filter cannot use.

    Raised for an array of the wrong shape (the message names the method, the shape it
    returned and the shape expected), for log densities that are no real numbers
    (complex, bool, text; the message names the method, the step and the dtype), for NaN
    or ``+inf`` log-likelihoods (the message names the filter step and the first
    offending particle), and for a method that writes into the read-only particles it
    is given.
    """


class DegenerateWeightsError(EigenwalkError):
    """Every particle has log-likelihood ``-inf`` at one step, so no weight survives.

    The filter's state is left as it was before the failing ``update``, so the caller can
    inspect ``particles`` or retry with a broader likelihood or more particles.

    Parameters
    ----------
    message : str
        What happened.
    step : int
        The filter step (number of ``predict`` calls so far) at which it happened.
    """

    def __init__(self, message: str, step: int) -> None:
        self.step = step
        super().__init__(message)
