"""The sequential importance resampling (bootstrap) step as pure functions.

:func:`sir_step` does one full step (transition, reweighting, adaptive resampling) without
touching any object; :class:`~eigenwalk.filters.ParticleFilter` wraps the same pieces in
filterpy's ``predict`` / ``update`` shape. Weights live in log space; internally
(:class:`Weights`) they stay unnormalised, with their log total beside them, so that a
step spends no pass over the particles on normalising what the next step would rescale
anyway.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._numbers import real, real_array
from .._random import as_generator
from .._signature import declares
from ..errors import InputError
from .errors import DegenerateWeightsError, ModelError
from .resampling import (RESAMPLERS, _Scratch, _systematic_trusted, as_resampler,
                         check_indexes)

__all__ = ["SIRStep", "sir_step", "effective_sample_size", "normalise_log_weights", "Weights"]


def readonly(a: np.ndarray) -> np.ndarray:
    """A read-only view of ``a`` (no copy)."""
    view = a.view()
    view.flags.writeable = False
    return view


#: Why a likelihood or transition density gets read-only states, and what to do instead.
_KEEPS_CLOUD = ("x is the filter's cloud (the arrays it handed out are views of it), x_prev "
                "the previous one. Compute on a copy (np.abs(x), not x[:] = np.abs(x))")


class BoundModel:
    """A model with its optional keywords detected once and its outputs shape-checked.

    Parameters
    ----------
    model : StateSpaceModel
        The model; must have ``initial``, ``transition`` and ``log_likelihood``.
    """

    __slots__ = ("model", "transition_takes_t", "likelihood_takes_t", "likelihood_takes_x_prev",
                 "density_takes_t")

    def __init__(self, model: Any) -> None:
        missing = [name for name in ("initial", "transition", "log_likelihood")
                   if not callable(getattr(model, name, None))]
        if missing:
            raise TypeError(
                f"model {type(model).__name__} lacks the method(s) {', '.join(missing)} of "
                "the StateSpaceModel interface")
        self.model = model
        self.transition_takes_t = declares(model.transition, "t")
        self.likelihood_takes_t = declares(model.log_likelihood, "t")
        self.likelihood_takes_x_prev = declares(model.log_likelihood, "x_prev")
        density = getattr(model, "transition_log_density", None)
        self.density_takes_t = callable(density) and declares(density, "t")

    def _states(self, value: Any, method: str, t: int | None) -> np.ndarray:
        """``value`` as float64 states; complex, text, object or boolean states are refused
        (a cast would drop their imaginary part, fail later, far from the model, or make
        True and False the numbers 1 and 0)."""
        raw = np.asarray(value)
        if raw.dtype.kind not in "iuf":
            at = "" if t is None else f" at step {t}"
            raise ModelError(
                f"{type(self.model).__name__}.{method} returned states of dtype {raw.dtype}"
                f"{at}; states are real numbers, kept as float64")
        return raw if raw.dtype == np.float64 else raw.astype(np.float64)

    def initial(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Initial cloud, checked to be (n, d) real numbers (kept as float64)."""
        x = self._states(self.model.initial(n, rng), "initial", None)
        if x.ndim != 2 or x.shape[0] != n:
            raise ModelError(
                f"{type(self.model).__name__}.initial({n}, rng) returned shape {x.shape}; "
                f"expected ({n}, d)")
        return x

    def transition(self, x: np.ndarray, rng: np.random.Generator, t: int,
                   kw: dict[str, Any]) -> np.ndarray:
        """Successor cloud, checked to have the shape of ``x``; ``x`` is not written to."""
        if self.transition_takes_t:
            kw = {"t": t, **kw}
        # The incoming cloud stays in use (x_prev of the likelihood, the posterior of the
        # previous step), so the model gets a read-only view: a transition that wrote its
        # result into it would change both. Returning it unchanged (a static state) is fine.
        incoming = readonly(x)
        result = self._call(
            "transition", t, "the filter keeps the incoming particles. Return "
            "a new array (x + noise, not x += noise)", self.model.transition, incoming, rng,
            **kw)
        if result is incoming:
            # a static state, returned as it came: the cloud goes on as the caller's array
            return x
        out = self._states(result, "transition", t)
        if out.shape != x.shape:
            raise ModelError(
                f"{type(self.model).__name__}.transition returned shape {out.shape} for "
                f"particles of shape {x.shape}; expected {x.shape} (step {t})")
        return out

    def log_likelihood(self, x: np.ndarray, z: Any, x_prev: np.ndarray, t: int,
                       kw: dict[str, Any]) -> np.ndarray:
        """Per-particle log-likelihood (n,), checked for shape (NaN and +inf: reweight)."""
        if self.likelihood_takes_t:
            kw = {"t": t, **kw}
        if self.likelihood_takes_x_prev:
            kw = {"x_prev": readonly(x_prev), **kw}
        # Read-only views, as for the transition: x is the cloud (the prior moments, the
        # arrays handed out and saved by reference), x_prev the previous posterior.
        ll = self._values(self._call(
            "log_likelihood", t, _KEEPS_CLOUD, self.model.log_likelihood,
            readonly(x), z, **kw), "log_likelihood", t)
        if ll.shape != (x.shape[0],):
            raise ModelError(
                f"{type(self.model).__name__}.log_likelihood returned shape {ll.shape} for "
                f"{x.shape[0]} particles; expected ({x.shape[0]},) (step {t})")
        return ll

    def transition_log_density(self, x: np.ndarray, x_prev: np.ndarray, t: int) -> np.ndarray:
        """log p(x_t = x | x_{t-1} = x_prev) row by row (n,), checked for shape and values.

        Raises
        ------
        TypeError
            When the model has no ``transition_log_density``.
        ModelError
            For a wrong shape, NaN or +inf.
        """
        density = getattr(self.model, "transition_log_density", None)
        if not callable(density):
            raise TypeError(f"model {type(self.model).__name__} has no "
                            "transition_log_density(x, x_prev), which Metropolis moves need")
        kw = {"t": t} if self.density_takes_t else {}
        out = self._values(self._call("transition_log_density", t,
                                      _KEEPS_CLOUD, density, readonly(x), readonly(x_prev),
                                      **kw), "transition_log_density", t)
        if out.shape != (x.shape[0],):
            raise ModelError(
                f"{type(self.model).__name__}.transition_log_density returned shape "
                f"{out.shape} for {x.shape[0]} particles; expected ({x.shape[0]},) (step {t})")
        if not (out < np.inf).all():
            raise self.invalid_values(out, t, "transition_log_density", "transitions")
        return out

    def _values(self, value: Any, method: str, t: int) -> np.ndarray:
        """``value``, log densities that ``method`` returned at step ``t``, as float64;
        refused unless real numbers: a cast would drop a complex value's imaginary part
        (with numpy's ComplexWarning only), read booleans as 0 and 1 and parse text."""
        if type(value) is np.ndarray and value.dtype == np.float64:
            # the usual answer, taken without building the check's name every step
            return value
        try:
            return real_array(value, f"{type(self.model).__name__}.{method}'s output at "
                                     f"step {t}")
        except InputError as error:
            raise ModelError(str(error)) from None

    def _call(self, method: str, t: int, why: str, function: Callable, /,
              *args: Any, **kw: Any) -> Any:
        """``function(*args, **kw)``, the model's ``method`` at step ``t``, given read-only
        arrays: numpy's error for a write into its input becomes a ModelError saying
        ``why`` they are read-only. Positional-only: ``kw`` may hold a ``t`` of its own."""
        try:
            return function(*args, **kw)
        except (ValueError, TypeError) as error:
            # numpy says "read-only", ctypes and buffer consumers "readonly"
            if not any(word in str(error) for word in ("read-only", "readonly")):
                raise
            # the array written may be another read-only one (a memory-mapped z, the
            # model's own): the message says what else it can be
            raise ModelError(
                f"{type(self.model).__name__}.{method} needs to write into its input at step "
                f"{t} ({error}), which it gets read-only: {why}, or copy x first where "
                "code it calls needs a writable buffer. If the array written is no state it "
                "was given but the observation z or one of the model's own, copy that "
                "instead") from error

    def invalid_values(self, values: np.ndarray, t: int, method: str = "log_likelihood",
                       impossible: str = "states") -> ModelError:
        """The error for NaN or +inf entries of what ``method`` returned (found by the
        caller), which should give -inf for impossible ``impossible``."""
        bad = ~(values < np.inf)
        first = int(np.flatnonzero(bad)[0])
        return ModelError(
            f"{type(self.model).__name__}.{method} returned {int(bad.sum())} NaN or "
            f"+inf value(s) at step {t} (first at particle {first}: {values[first]}); return "
            f"-inf for impossible {impossible} instead")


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

    Raises
    ------
    InputError
        For NaN or +inf entries.
    """
    lw = np.asarray(log_weights, dtype=float)
    top = float(np.max(lw))
    if top == -np.inf:
        return np.full_like(lw, -np.inf), -np.inf
    if not top < np.inf:
        raise InputError(f"log_weights must not hold NaN or +inf, got maximum {top}")
    weights = Weights.from_shifted(lw - top)
    return weights.normalised_log(), top + weights.log_mass


#: Log of the smallest weight ratio kept: 1e-150. Its square is still a normal double.
_LOG_FLOOR = float(np.log(1e-150))
#: Log of the smallest normal double: exp of anything below is subnormal or 0.
_LOG_TINY = float(np.log(np.finfo(float).tiny))


class Weights:
    """Particle weights kept unnormalised, so that a step normalises nothing it need not.

    ``log_w`` (N,) are log-weights up to a constant, ``log_mass`` the log of their total;
    ``w`` (N,) are exp(log_w), except that weights below 1e-150 of the largest are
    exactly 0, and ``mass`` their sum. All four are treated as read-only.

    The cut at 1e-150 keeps every weight and every square of a weight a normal double:
    exp of anything below log(2.2e-308) is subnormal, and arithmetic on subnormals
    (numpy's exp itself, the ESS's sum of squares, BLAS) runs some 30 to 1000 times
    more slowly. It changes nothing a step computes from the weights beyond round-off:
    the dropped weights add less than N * 1e-150 of the largest to a total of at least
    the largest (the log evidence and the ESS are unchanged for N < 10^130), and a
    particle so light would be resampled with probability below N * 1e-150. The
    log-weights stay exact.

    Parameters
    ----------
    log_w : ndarray, shape (N,)
        Log-weights up to a constant.
    log_mass : float
        Log of the total of ``exp(log_w)``.
    w : ndarray, shape (N,)
        ``exp(log_w)`` with ratios below 1e-150 to the largest set to 0.
    mass : float
        Sum of ``w``.
    """

    __slots__ = ("log_w", "log_mass", "w", "mass")

    def __init__(self, log_w: np.ndarray, log_mass: float, w: np.ndarray, mass: float) -> None:
        self.log_w = log_w
        self.log_mass = log_mass
        self.w = w
        self.mass = mass

    @classmethod
    def uniform(cls, n: int) -> "Weights":
        """Equal weights for n particles (shared read-only arrays)."""
        zeros, ones = np.zeros(n), np.ones(n)
        zeros.flags.writeable = False
        ones.flags.writeable = False
        return _UniformWeights(zeros, math.log(n), ones, float(n))

    @classmethod
    def from_shifted(cls, shifted: np.ndarray) -> "Weights":
        """Weights from log-weights whose maximum is 0 (finite) and which hold no NaN."""
        # ufunc methods, not np.min/np.sum: their Python wrappers cost microseconds a step
        lowest = np.minimum.reduce(shifted)
        if lowest >= _LOG_TINY:
            w = np.exp(shifted)
        else:
            # Clamped first, exp stays on its fast path: it is 10 to 20 times slower on
            # vectors with a subnormal or zero result (and np.exp with where= is slower
            # than both passes here together).
            w = np.maximum(shifted, _LOG_FLOOR)
            np.exp(w, out=w)
        if lowest < _LOG_FLOOR:
            w[shifted < _LOG_FLOOR] = 0.0
        mass = float(np.add.reduce(w))
        return cls(shifted, math.log(mass), w, mass)

    @classmethod
    def from_log(cls, log_weights: np.ndarray) -> "Weights":
        """Weights from any log-weights with at least one finite entry."""
        return cls.from_shifted(log_weights - float(np.max(log_weights)))

    def normalised_log(self) -> np.ndarray:
        """Normalised log-weights (N,)."""
        return self.log_w - self.log_mass

    def normalised(self) -> np.ndarray:
        """Normalised weights (N,)."""
        return self.w / self.mass

    def ess(self) -> float:
        """Kish's effective sample size (sum w)^2 / sum w^2."""
        # einsum, not a BLAS dot: OpenBLAS spreads dot products of N > 10^4 over all its
        # threads (unless OPENBLAS_NUM_THREADS=1), which cost up to a millisecond a call
        # on a busy machine.
        return self.mass * self.mass / float(np.einsum("i,i->", self.w, self.w))


class _UniformWeights(Weights):
    """Equal weights, marked as such so that reweighting can skip adding their zeros."""

    __slots__ = ()


def effective_sample_size(log_weights: np.ndarray) -> float:
    """Kish's effective sample size 1 / sum_i w_i^2 of normalised weights.

    Parameters
    ----------
    log_weights : array_like, shape (N,)
        Log-weights, normalised or not.
    """
    lw = np.asarray(log_weights, dtype=float)
    if lw.ndim != 1 or not np.isfinite(np.max(lw, initial=-np.inf)):
        raise InputError(f"log_weights must be a 1-D array with a finite maximum (at least "
                         f"one positive weight), got shape {lw.shape}"
                         + (f" and maximum {np.max(lw)}" if lw.size else ""))
    return Weights.from_log(lw).ess()


def reweight(bound: BoundModel, particles: np.ndarray, weights: Weights, z: Any,
             x_prev: np.ndarray | None, t: int, kw: dict[str, Any]
             ) -> tuple[Weights, float, np.ndarray]:
    """Multiply the weights by the likelihood of ``z``.

    Returns the new weights, the log evidence of the step, log sum_i W_i p(z | x_i)
    with W the incoming normalised weights, and the log-likelihoods (N,) (the model's
    array, not to be written to).

    Raises
    ------
    ModelError
        When the log-likelihood has the wrong shape or contains NaN or +inf.
    DegenerateWeightsError
        When no particle with positive weight has a finite log-likelihood.
    """
    ll = bound.log_likelihood(particles, z, x_prev, t, kw)
    # After resampling the log-weights are all 0: adding them would be a pass for nothing.
    combined = ll if isinstance(weights, _UniformWeights) else weights.log_w + ll
    # The maximum is NaN when any entry is and +inf when any log-likelihood is: the checks
    # for bad values cost no pass of their own.
    top = float(np.maximum.reduce(combined))
    if not top < np.inf:
        raise bound.invalid_values(ll, t)
    if top == -np.inf:
        alive = int(np.count_nonzero(weights.w))
        which = "every particle has" if alive == ll.size else \
            f"every one of the {alive} particles of positive weight has"
        raise DegenerateWeightsError(
            f"{which} log-likelihood -inf at step {t} (N = {ll.size}); the observation is "
            "impossible under every weighted particle: widen the likelihood or the "
            "transition, or use more particles", step=t)
    if combined is ll:
        # the model's array: never written to
        combined = ll - top
    else:
        np.subtract(combined, top, out=combined)
    new = Weights.from_shifted(combined)
    return new, top + new.log_mass - weights.log_mass, ll


# Compared by identity: a user's resampler need not be hashable.
_TRUSTED = tuple(RESAMPLERS.values())
_SYSTEMATIC = RESAMPLERS["systematic"]


def resample_if_needed(weights: Weights, ess_threshold: float, resample: Callable,
                       rng: np.random.Generator, scratch: _Scratch | None = None
                       ) -> tuple[np.ndarray | None, float]:
    """Ancestor indices when ESS < ess_threshold * N (always when ess_threshold >= 1).

    Returns ``(indexes or None, ess)``; the output of a resampler other than the built-in
    ones (which normalise the weights themselves and never pick a weight of 0) is checked,
    also for indexes of impossible particles (log-weight -inf). ``scratch`` holds buffers
    for systematic resampling (see ``resampling._Scratch``).

    Raises
    ------
    InputError
        When such a resampler returns something other than N indexes in [0, N), or an
        index of a particle of log-weight -inf.
    """
    n = weights.w.size
    ess = weights.ess()
    # ess of uniform weights can come out a hair below N: ">= 1" must mean "every step".
    if not (ess_threshold >= 1 or ess < ess_threshold * n):
        return None, ess
    if resample is _SYSTEMATIC:
        return _systematic_trusted(weights.w, weights.mass, rng, scratch), ess
    if any(resample is trusted for trusted in _TRUSTED):
        return resample(weights.w, rng), ess
    name = getattr(resample, "__name__", repr(resample))
    idx = check_indexes(resample(weights.normalised(), rng), n, name)
    # A particle of log-weight -inf has been ruled out (by its log-likelihood or its
    # incoming weight): picked, it would come back with weight 1/N like any other.
    picked = weights.log_w[idx]
    if not np.minimum.reduce(picked) > -np.inf:
        k = int(np.flatnonzero(picked == -np.inf)[0])
        raise InputError(
            f"resampler {name} returned index {int(idx[k])} (at position {k}), a particle "
            "of weight 0 (log-weight -inf: ruled out); a resampler must pick particles of "
            "positive weight only")
    return idx, ess


def check_ess_threshold(ess_threshold: float) -> float:
    """Validate ``ess_threshold`` (a fraction of N in [0, 1])."""
    value = real(ess_threshold)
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

    Pure: the inputs are not modified and the only random source is ``rng`` (but for a
    filterpy-style resampler ``f(weights)``, which draws from its own). Pass one
    ``numpy.random.Generator`` through a loop of steps: an int seeds a new generator on
    every call, which would give every step the same noise.

    Parameters
    ----------
    model : StateSpaceModel
        Provides ``transition`` and ``log_likelihood`` (see
        :class:`~eigenwalk.filters.StateSpaceModel` for the optional ``t`` and ``x_prev``).
    particles : ndarray, shape (N, d)
        The incoming cloud (states at time t - 1).
    log_weights : ndarray, shape (N,)
        Its log-weights (normalised or not: only differences matter).
    z : object
        The observation at time t, passed to ``model.log_likelihood``. None is a missing
        measurement, as for :meth:`ParticleFilter.update`: the step only moves the
        particles (no reweighting or resampling; ``log_likelihood`` 0).
    rng : numpy.random.Generator, int or None
        Random source for the transition and the resampling.
    resample : str or callable
        A name in :data:`~eigenwalk.filters.resampling.RESAMPLERS` or a callable (see
        :func:`~eigenwalk.filters.resampling.as_resampler`).
    ess_threshold : float
        Resample when the effective sample size is below ``ess_threshold * N``.
    t : int
        Time index of the new state, passed to model methods that declare ``t``; a loop
        over a time-varying model must pass it (the default 1 is the first step).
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
    if lw.size == 0:
        # said apart: the maximum of no weights would be reported as NaN
        raise InputError(f"sir_step needs at least one particle (N >= 1), got particles of "
                         f"shape {x_prev.shape}")
    resampler = as_resampler(resample)
    threshold = check_ess_threshold(ess_threshold)
    top = float(np.max(lw))
    if not np.isfinite(top):
        raise InputError(f"log_weights must have a finite maximum, got {top}")
    incoming = Weights.from_shifted(lw - top)
    predicted = bound.transition(x_prev, generator, t, dict(transition_kw or {}))
    if z is None:
        kept = incoming.normalised_log()
        return SIRStep(predicted, kept, np.arange(lw.size), False, 0.0, incoming.ess(),
                       predicted, kept)
    weights, increment, _ = reweight(bound, predicted, incoming, z, x_prev, t,
                                     dict(likelihood_kw or {}))
    idx, ess = resample_if_needed(weights, threshold, resampler, generator)
    new_lw = weights.normalised_log()
    if idx is None:
        return SIRStep(predicted, new_lw, np.arange(lw.size), False, increment, ess,
                       predicted, new_lw)
    return SIRStep(predicted[idx], np.full(lw.size, -np.log(lw.size)), idx, True, increment,
                   ess, predicted, new_lw)
