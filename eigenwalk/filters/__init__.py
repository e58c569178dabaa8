"""A generic SIR particle filter that stands beside filterpy's filters.

- :class:`ParticleFilter`: sequential importance resampling with filterpy's names
  (``predict``, ``update``, ``x``, ``P``, ``x_prior``, ``x_post``, ``log_likelihood``),
  log-space weights and adaptive resampling; :func:`sir_step` is the same step as a pure
  function.
- :class:`StateSpaceModel`: what a model provides (``initial``, ``transition``,
  ``log_likelihood`` over the whole cloud); :class:`LinearGaussianModel` and
  :class:`UnivariateGrowthModel` are two ready ones.
- :class:`Filter` and :func:`run_filter`: one loop for filterpy's ``KalmanFilter``,
  ``UnscentedKalmanFilter`` and :class:`ParticleFilter`.
- :mod:`eigenwalk.filters.resampling`: systematic, stratified, residual and multinomial
  resampling, ``f(weights, rng) -> indexes``.
- :func:`metropolis_move` (:mod:`eigenwalk.filters.moves`): random-walk Metropolis steps
  with one target per particle, behind :meth:`ParticleFilter.move` (resample-move).

This package knows nothing of bodies, images or motion priors.
"""

from __future__ import annotations

from . import moves, resampling
from .errors import DegenerateWeightsError, ModelError
from .interface import Filter, StateSpaceModel, TransitionDensity
from .models import LinearGaussianModel, UnivariateGrowthModel
from .moves import MoveResult, metropolis_move
from .particle_filter import ParticleFilter
from .resampling import RESAMPLERS
from .run import run_filter
from .sir import SIRStep, effective_sample_size, sir_step

__all__ = [
    "ParticleFilter",
    "sir_step",
    "SIRStep",
    "effective_sample_size",
    "run_filter",
    "Filter",
    "StateSpaceModel",
    "TransitionDensity",
    "LinearGaussianModel",
    "UnivariateGrowthModel",
    "DegenerateWeightsError",
    "ModelError",
    "RESAMPLERS",
    "resampling",
    "metropolis_move",
    "MoveResult",
    "moves",
]
