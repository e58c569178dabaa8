"""The sequential importance resampling (bootstrap) step as pure functions.

:func:`sir_step` does one full step (transition, reweighting, adaptive resampling) without
touching any object; :class:`~eigenwalk.filters.ParticleFilter` wraps the same pieces in
filterpy's ``predict`` / ``update`` shape. Weights are kept as normalised log-weights
(log-sum-exp equal to 0) throughout.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._random import as_generator
from ..errors import InputError
from .errors import DegenerateWeightsError, ModelError
from .resampling import as_resampler, check_indexes

__all__ = ["SIRStep", "sir_step", "effective_sample_size", "normalise_log_weights"]


def _declares(method: Callable, name: str) -> bool:
    """Whether ``method`` has an explicit parameter ``name`` that can be passed by keyword."""
    try:
        parameter = inspect.signature(method).parameters.get(name)
    except (TypeError, ValueError):
        return False
    return parameter is not None and parameter.kind in (
        inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)


class BoundModel:
    """A model with its optional keywords detected once and its outputs shape-checked.

    Parameters
    ----------
    model : StateSpaceModel
        The model; must have ``initial``, ``transition`` and ``log_likelihood``.
    """

    __slots__ = ("model", "transition_takes_t", "likelihood_takes_t", "likelihood_takes_x_prev")

    def __init__(self, model: Any) -> None:
        missing = [name for name in ("initial", "transition", "log_likelihood")
                   if not callable(getattr(model, name, None))]
        if missing:
            raise TypeError(
                f"model {type(model).__name__} lacks the method(s) {', '.join(missing)} of "
                "the StateSpaceModel interface")
        self.model = model
        self.transition_takes_t = _declares(model.transition, "t")
        self.likelihood_takes_t = _declares(model.log_likelihood, "t")
        self.likelihood_takes_x_prev = _declares(model.log_likelihood, "x_prev")

    def initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Initial cloud, checked to be (n, d) floats."""
        x = np.asarray(self.model.initial(n, rng), dtype=float)
        if x.ndim != 2 or x.shape[0] != n:
            raise ModelError(
                f"{type(self.model).__name__}.initial({n}, rng) returned shape {x.shape}; "
                f"expected ({n}, d)")
        return x

    def transition(self, x: np.ndarray, rng: np.random.Generator, t: int,
                   kw: dict[str, Any]) -> np.ndarray:
        """Successor cloud, checked to have the shape of ``x``."""
        if self.transition_takes_t:
            kw = {"t": t, **kw}
        out = np.asarray(self.model.transition(x, rng, **kw), dtype=float)
        if out.shape != x.shape:
            raise ModelError(
                f"{type(self.model).__name__}.transition returned shape {out.shape} for "
                f"particles of shape {x.shape}; expected {x.shape} (step {t})")
        return out

    def log_likelihood(self, x: np.ndarray, z: Any, x_prev: np.ndarray, t: int,
                       kw: dict[str, Any]) -> np.ndarray:
        """Per-particle log-likelihood (n,), checked for shape, NaN and +inf."""
        if self.likelihood_takes_t:
            kw = {"t": t, **kw}
        if self.likelihood_takes_x_prev:
            kw = {"x_prev": x_prev, **kw}
        ll = np.asarray(self.model.log_likelihood(x, z, **kw), dtype=float)
        name = f"{type(self.model).__name__}.log_likelihood"
        if ll.shape != (x.shape[0],):
            raise ModelError(
                f"{name} returned shape {ll.shape} for {x.shape[0]} particles; "
                f"expected ({x.shape[0]},) (step {t})")
        bad = np.isnan(ll) | (ll == np.inf)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise ModelError(
                f"{name} returned {int(bad.sum())} NaN or +inf value(s) at step {t} "
                f"(first at particle {first}: {ll[first]}); return -inf for impossible "
                "states instead")
        return ll


def normalise_log_weights(log_weights: np.ndarray) -> tuple[np.ndarray, float]:
    """Subtract the log-sum-exp so that the weights sum to one.

    Parameters
    ----------
    log_weights : ndarray, shape (N,)
        Unnormalised log-weights; ``-inf`` entries are allowed.

    Returns
    -------
    normalised : ndarray, shape (N,)
        ``log_weights - logsumexp(log_weights)``.
    logsumexp : float
        The log of the total weight; ``-inf`` when every entry is ``-inf``.
    """
    top = float(np.max(log_weights))
    if top == -np.inf:
        return np.full_like(log_weights, -np.inf), -np.inf
    total = top + float(np.log(np.sum(np.exp(log_weights - top))))
    return log_weights - total, total


def effective_sample_size(log_weights: np.ndarray) -> float:
    """Kish's effective sample size 1 / sum_i w_i^2 of normalised log-weights (N,)."""
    w = np.exp(log_weights)
    return float(1.0 / np.dot(w, w))


def reweight(bound: BoundModel, particles: np.ndarray, log_weights: np.ndarray, z: Any,
             x_prev: np.ndarray, t: int, kw: dict[str, Any]) -> tuple[np.ndarray, float]:
    """Multiply the weights by the likelihood of ``z``; return new log-weights and log evidence.

    The log evidence of the step is log sum_i w_i p(z | x_i) with w the incoming normalised
    weights.

    Raises
    ------
    DegenerateWeightsError
        When no particle with positive weight has a finite log-likelihood.
    """
    ll = bound.log_likelihood(particles, z, x_prev, t, kw)
    new, increment = normalise_log_weights(log_weights + ll)
    if increment == -np.inf:
        raise DegenerateWeightsError(
            f"every particle has log-likelihood -inf at step {t} (N = {ll.size}); the "
            "observation is impossible under every particle: widen the likelihood or the "
            "transition, or use more particles", step=t)
    return new, increment


def resample_if_needed(log_weights: np.ndarray, ess_threshold: float,
                       resample: Callable, rng: np.random.Generator
                       ) -> tuple[np.ndarray | None, float]:
    """Ancestor indices when ESS < ess_threshold * N (always when ess_threshold >= 1).

    Returns ``(indexes or None, ess)``.
    """
    n = log_weights.size
    w = np.exp(log_weights)
    ess = float(1.0 / np.dot(w, w))
    # ess of uniform weights can come out a hair below N: ">= 1" must mean "every step".
    if not (ess_threshold >= 1 or ess < ess_threshold * n):
        return None, ess
    idx = check_indexes(resample(w, rng), n,
                        getattr(resample, "__name__", repr(resample)))
    return idx, ess


def check_ess_threshold(ess_threshold: float) -> float:
    """Validate ``ess_threshold`` (a fraction of N in [0, 1])."""
    value = float(ess_threshold)
    if not 0.0 <= value <= 1.0:
        raise InputError(
            f"ess_threshold must be in [0, 1] (a fraction of N; 0 never resamples, 1 "
            f"resamples every step), got {ess_threshold!r}")
    return value


@dataclass(frozen=True)
class SIRStep:
    """The result of one :func:`sir_step`.

    Attributes
    ----------
    particles : ndarray, shape (N, d)
        The cloud after the step (resampled when ``resampled``).
    log_weights : ndarray, shape (N,)
        Normalised log-weights of ``particles`` (all -log N after resampling).
    ancestors : ndarray of intp, shape (N,)
        Row i of ``particles`` descends from row ``ancestors[i]`` of the incoming cloud
        (identity when not resampled).
    resampled : bool
        Whether the step resampled.
    log_likelihood : float
        Log of the step's evidence estimate, log sum_i w_i p(z | x_i).
    neff : float
        Effective sample size of the reweighted cloud, before resampling.
    predicted : ndarray, shape (N, d)
        The cloud after the transition, before resampling.
    predicted_log_weights : ndarray, shape (N,)
        Normalised log-weights of ``predicted``.
    """

    particles: np.ndarray
    log_weights: np.ndarray
    ancestors: np.ndarray
    resampled: bool
    log_likelihood: float
    neff: float
    predicted: np.ndarray
    predicted_log_weights: np.ndarray


def sir_step(model: Any, particles: np.ndarray, log_weights: np.ndarray, z: Any,
             rng: np.random.Generator | int | None = None, *,
             resample: str | Callable = "systematic", ess_threshold: float = 0.5,
             t: int = 1, transition_kw: dict[str, Any] | None = None,
             likelihood_kw: dict[str, Any] | None = None) -> SIRStep:
    """One bootstrap-filter step: transition, reweight by p(z | x), resample if ESS is low.

    Pure: the inputs are not modified and the only state used is ``rng``.

    Parameters
    ----------
    model : StateSpaceModel
        Provides ``transition`` and ``log_likelihood`` (see
        :class:`~eigenwalk.filters.StateSpaceModel` for the optional ``t`` and ``x_prev``).
    particles : ndarray, shape (N, d)
        The incoming cloud (states at time t - 1).
    log_weights : ndarray, shape (N,)
        Its normalised log-weights.
    z : object
        The observation at time t, passed to ``model.log_likelihood``.
    rng : numpy.random.Generator, int or None
        Random source for the transition and the resampling.
    resample : str or callable
        A name in :data:`~eigenwalk.filters.resampling.RESAMPLERS` or a callable (see
        :func:`~eigenwalk.filters.resampling.as_resampler`).
    ess_threshold : float
        Resample when the effective sample size is below ``ess_threshold * N``.
    t : int
        Time index of the new state, passed to model methods that declare ``t``.
    transition_kw, likelihood_kw : dict, optional
        Extra keyword arguments for ``model.transition`` and ``model.log_likelihood``.

    Returns
    -------
    SIRStep

    Raises
    ------
    ModelError
        When the model returns wrong shapes or NaN / +inf log-likelihoods.
    DegenerateWeightsError
        When every particle has log-likelihood -inf.
    """
    generator = as_generator(rng)
    bound = BoundModel(model)
    x_prev = np.asarray(particles, dtype=float)
    lw = np.asarray(log_weights, dtype=float)
    if x_prev.ndim != 2 or lw.shape != (x_prev.shape[0],):
        raise InputError(
            f"particles must be (N, d) and log_weights (N,); got {x_prev.shape} and {lw.shape}")
    resampler = as_resampler(resample)
    threshold = check_ess_threshold(ess_threshold)
    predicted = bound.transition(x_prev, generator, t, dict(transition_kw or {}))
    new_lw, increment = reweight(bound, predicted, lw, z, x_prev, t, dict(likelihood_kw or {}))
    idx, ess = resample_if_needed(new_lw, threshold, resampler, generator)
    if idx is None:
        return SIRStep(predicted, new_lw, np.arange(lw.size), False, increment, ess,
                       predicted, new_lw)
    return SIRStep(predicted[idx], np.full(lw.size, -np.log(lw.size)), idx, True, increment,
                   ess, predicted, new_lw)
