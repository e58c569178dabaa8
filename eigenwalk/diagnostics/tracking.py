"""Posterior checks of a saved tracking run (:class:`eigenwalk.tracking.TrackResult`).

The tracker's likelihood compares frame t with frame t-1 at each particle's ancestor
state, so the one-step filtering density given the saved cloud at t-1 is the ancestor
mixture

    p(x | I_1..t)  ∝  sum_j w_j p(x | x_j) p(I_t | x, x_prev = x_j, I_t-1).

The ancestors are fixed for the whole MCMC run, so the likelihood's t-1 side (projecting
each ancestor's samples and reading I_t-1 there) is computed once
(:meth:`eigenwalk.tracking.TrackingModel.prepare_previous`), and each state's t side
(kinematics, occlusion, I_t) once per state for all its ancestors; what remains per
(state, ancestor) pair is a gather and a sum. Even so the exact mixture costs a multiple of
the distinct ancestors, so :func:`check_track_frame` by default evaluates the likelihood
only for the k ancestors with the largest ``w_j p(x | x_j)`` (``ancestor=k``, default 4)
and gives the remaining ancestors' prior mass the likelihood of the first of them.
Measured on a 13-D run (tests/test_diagnostics_tracking.py's scene, 1000
particles, 300 kept, 100 states of the cloud at K): against the exact mixture the log
target is off by at most 6.4 with k = 1 (one state whose matching ancestor was not the
most probable one held 99 % of the importance correction), by at most 0.005 with k = 4,
and by < 0.0005 with k = 16. ``ancestor="mixture"`` gives the exact target. On the
synthetic benchmark (benchmarks/posterior_check.py: 35_05 rendered at 640x480, 1000
particles, frame 10, 500 kept of which 63 distinct, 52 walkers, 1500 steps, 13
dimensions; one shared 2-core machine) the whole check took 19 s with k = 4, 18 s with
k = 1 and 42 s with the exact mixture (45 s with k = 4 before the ancestor side was
prepared once).

The saved clouds are random subsets (``n_keep``) of the filter's; the check uses the saved
cloud at K-1 as the previous cloud (a Monte Carlo approximation of the full one) and
compares with the saved cloud at K. When the cloud at K-1 is such a subset (fewer
particles than the run's ``n_particles``) its sampling noise is added to the noise bound
(``prev_subset``, with a warning).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from .check import PosteriorCheck, posterior_check

__all__ = ["check_track_frame", "tracking_periodic_dims"]


def tracking_periodic_dims(model: Any) -> dict[int, float]:
    """``{dimension: period}`` of a tracking model's phase, empty for models without one.

    Parameters
    ----------
    model : eigenwalk.tracking.TrackingModel
        The model (its ``dynamics.layout`` tells which column is the phase and
        ``dynamics.n_samples`` the period in prior samples).
    """
    dynamics = getattr(model, "dynamics", None)
    layout = getattr(dynamics, "layout", None)
    phase = getattr(layout, "phase", None)
    period = getattr(dynamics, "n_samples", None)
    if phase is None or period is None:
        return {}
    return {int(phase): float(period)}


def check_track_frame(model: Any, result: Any, frames: np.ndarray, frame: int, *,
                      dims: Sequence[str] | Sequence[int] | None = None,
                      n_steps: int = 2000, n_walkers: int | None = None,
                      ancestor: str | int = 4, rng: np.random.Generator | int | None = None,
                      **options: Any) -> PosteriorCheck:
    """Check the tracker's posterior at frame ``frame`` against an MCMC sample.

    Parameters
    ----------
    model : eigenwalk.tracking.TrackingModel
        The run's model (same dynamics, body, camera and likelihood surface samples).
    result : eigenwalk.tracking.TrackResult
        A run saved with particle sets at ``frame - 1`` and ``frame``.
    frames : ndarray, shape (T, H, W)
        The video the run tracked.
    frame : int
        The checked frame K >= 1.
    dims : sequence of str or int, optional
        State dimensions to compare, by name (``result.state_names``) or index; default
        all. Every dimension is sampled either way (exact marginals) unless
        ``fix_other_dims=True`` is passed through ``options``.
    n_steps, n_walkers, rng
        As :func:`~eigenwalk.diagnostics.posterior_check`.
    ancestor : {"best", "mixture"} or int
        How the likelihood's dependence on the previous state is handled (module notes);
        default 4 ancestors.
    **options
        Passed to :func:`~eigenwalk.diagnostics.posterior_check` (``burn``,
        ``thresholds``, ``backend``, ``backend_group``, ``quiet``, ...).

    Returns
    -------
    PosteriorCheck

    Raises
    ------
    InputError
        When the particle sets at K-1 or K are missing, ``frame`` is out of range, or a
        dimension name is unknown.
    """
    frames = np.asarray(frames)
    frame = int(frame)
    if not 1 <= frame < frames.shape[0]:
        raise InputError(f"frame must be in [1, {frames.shape[0] - 1}] for a video of "
                         f"{frames.shape[0]} frames, got {frame}")
    sets = getattr(result, "particle_sets", {})
    missing = [k for k in (frame - 1, frame) if k not in sets]
    if missing:
        raise InputError(
            f"the track has no particle set at frame(s) {missing} (it has "
            f"{sorted(sets)}); track again with --keep-particles {frame - 1} {frame}")
    names = tuple(result.state_names) or tuple(f"x{i}" for i in
                                               range(sets[frame].particles.shape[1]))
    if dims is None:
        indices = None
    else:
        indices = []
        for item in dims:
            if isinstance(item, str):
                if item not in names:
                    raise InputError(f"unknown state dimension {item!r}; the state has "
                                     f"{', '.join(names)}")
                indices.append(names.index(item))
            else:
                indices.append(int(item))
    previous, current = sets[frame - 1], sets[frame]
    options.setdefault("backend_group", f"frame_{frame:04d}")
    # A "mean"-reference model places the samples in I_K-1 with the posterior mean at K-1,
    # which the run recorded; the model's own value (the last tracked frame's) is restored.
    mean_reference = getattr(model, "reference", None) == "mean"
    kept_state = getattr(model, "previous_state", None)
    if mean_reference:
        model.previous_state = np.asarray(result.states[frame - 1], dtype=np.float64)
    try:
        return posterior_check(
            model, previous.particles, previous.weights, frames[frame], current.particles,
            current.weights, n_walkers=n_walkers, n_steps=n_steps, rng=rng, dims=indices,
            names=names, periodic=tracking_periodic_dims(model),
            likelihood_kwargs={"z_prev": frames[frame - 1]}, ancestor=ancestor,
            prev_subset=previous.particles.shape[0] < getattr(result, "n_particles", 0),
            **options)
    finally:
        if mean_reference:
            model.previous_state = kept_state
