"""Metropolis moves that rejuvenate a particle cloud after resampling (resample-move).

After resampling, a cloud holds runs of copies of few particles; a bootstrap filter only
spreads them again by the next transition. A Markov kernel that leaves each particle's
target invariant can move the copies apart at once without changing what the weighted
cloud estimates (Gilks and Berzuini 2001): here row i's target is the filtering density of
its state x_t given its own past, pi_i(x) proportional to p(x | x_prev_i) p(z | x, x_prev_i),
and the kernel is random-walk Metropolis with a fixed Gaussian step per coordinate.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._numbers import count, real_array
from ..errors import InputError

__all__ = ["MoveResult", "metropolis_move"]


@dataclass(frozen=True)
class MoveResult:
    """The outcome of :func:`metropolis_move`.

    Attributes
    ----------
    particles : ndarray, shape (N, d)
        The moved cloud (a new array).
    log_target : ndarray, shape (N,)
        Each row's log target at its new state.
    acceptance : float
        Fraction of proposals accepted, over all rows and steps.
    """

    particles: np.ndarray
    log_target: np.ndarray
    acceptance: float


def _check_step_std(step_std, dim: int) -> np.ndarray:
    """``step_std`` as a (dim,) array of finite standard deviations >= 0, not all 0
    (no bool, which numpy reads as 1.0, nor text, which it parses or fails on)."""
    std = real_array(step_std, "step_std")
    if std.ndim == 0:
        std = np.broadcast_to(std, (dim,))
    if std.shape != (dim,):
        raise InputError(f"step_std must be a scalar or have shape ({dim},), got shape "
                         f"{std.shape}")
    if not np.isfinite(std).all() or (std < 0).any() or not std.any():
        raise InputError(f"step_std must be finite, >= 0 and not all 0, got {step_std!r}")
    return std


def metropolis_move(particles: np.ndarray, log_target: Callable[[np.ndarray], np.ndarray],
                    step_std, rng: np.random.Generator, n_steps: int = 1,
                    wrap: Callable[[np.ndarray], np.ndarray] | None = None,
                    current: np.ndarray | None = None) -> MoveResult:
    """Random-walk Metropolis steps, all rows at once, each row with its own target.

    Every step proposes ``x' = x + step_std * e`` with e standard normal (then
    ``wrap(x')``, e.g. an angle taken modulo its period, which keeps the proposal
    symmetric) and
    accepts row i with probability min(1, exp(log_target(x')_i - log_target(x)_i)).

    Parameters
    ----------
    particles : ndarray, shape (N, d)
        Starting states (not modified).
    log_target : callable
        ``log_target(x (N, d)) -> (N,)``: row i's unnormalised log target at row i of x;
        -inf rejects.
    step_std : float or array_like, shape (d,)
        Proposal standard deviation per coordinate, in the state's units.
    rng : numpy.random.Generator
    n_steps : int
        Number of steps, >= 1.
    wrap : callable, optional
        Maps proposals (N, d) onto the state space by periodicity, e.g. an angle taken
        modulo its period (may work in place; returns the array). The proposal stays
        symmetric only for such a wrap: a map that clips or reflects would bias the chain.
    current : ndarray, shape (N,), optional
        ``log_target(particles)`` when known (saves one evaluation).

    Returns
    -------
    MoveResult

    Raises
    ------
    InputError
        For a bad ``n_steps``, ``step_std`` or ``current``, a ``log_target`` that returns
        no real numbers (complex, bool, text), the wrong shape, NaN or +inf, or a ``wrap``
        that returns no real numbers or the wrong shape.
    """
    x = np.array(particles, dtype=np.float64)
    if x.ndim != 2:
        raise InputError(f"particles must be (N, d), got shape {x.shape}")
    n_steps = count(n_steps, 1, "n_steps")
    std = _check_step_std(step_std, x.shape[1])

    def evaluate(states: np.ndarray) -> np.ndarray:
        # complex, bool or text values refused: a cast would drop, misread or parse them
        values = real_array(log_target(states), "log_target's output")
        if values.shape != (x.shape[0],):
            raise InputError(f"log_target returned shape {values.shape} for {x.shape[0]} "
                             f"states; expected ({x.shape[0]},)")
        if not (values < np.inf).all():
            bad = int(np.flatnonzero(~(values < np.inf))[0])
            raise InputError(f"log_target returned {values[bad]} for state {bad}; return "
                             "-inf for impossible states")
        return values

    if x.shape[0] == 0:
        raise InputError("particles is empty: nothing to move")
    if current is None:
        lt = evaluate(x)
    else:
        lt = np.array(current, dtype=np.float64)
        if lt.shape != (x.shape[0],):
            raise InputError(f"current must have shape ({x.shape[0]},), got {lt.shape}")
        if not (lt < np.inf).all():
            raise InputError("current must hold finite values or -inf (no NaN or +inf)")
    accepted = 0
    for _ in range(n_steps):
        proposal = x + std * rng.standard_normal(x.shape)
        if wrap is not None:
            # checked here: a wrong shape failed in numpy's broadcasting below
            proposal = real_array(wrap(proposal), "wrap's output")
            if proposal.shape != x.shape:
                raise InputError(f"wrap returned shape {proposal.shape} for proposals of "
                                 f"shape {x.shape}; it must return an array of their shape")
        proposed = evaluate(proposal)
        # log(U) < -inf is False: a proposal with target -inf is never taken, and a row
        # stuck at -inf takes any finite proposal (-inf - -inf is NaN, so test it apart).
        with np.errstate(invalid="ignore"):
            take = (np.log(rng.random(x.shape[0])) < proposed - lt) \
                | ((lt == -np.inf) & (proposed > -np.inf))
        x[take] = proposal[take]
        lt[take] = proposed[take]
        accepted += int(np.count_nonzero(take))
    return MoveResult(x, lt, accepted / (x.shape[0] * n_steps))
