"""``ParticleFilter``: the SIR step of :mod:`eigenwalk.filters.sir` in filterpy's shape."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from .._numbers import count
from .._random import as_generator
from ..errors import InputError
from .errors import ModelError
from .moves import metropolis_move
from .resampling import _Scratch, as_resampler
from .run import run_filter
from .sir import (BoundModel, Weights, check_ess_threshold, readonly, resample_if_needed,
                  reweight)

__all__ = ["ParticleFilter"]


class _Hooks:
    """A filter's ``x_mean_fn`` and ``residual_x`` (either may be None: the plain weighted
    mean, the plain difference), their outputs checked.

    The hooks get read-only views of the particles: one that wrote into them (a phase
    taken modulo its period in place) would change the cloud itself.
    """

    __slots__ = ("x_mean_fn", "residual_x")

    def __init__(self, x_mean_fn: Callable | None, residual_x: Callable | None) -> None:
        for name, hook in (("x_mean_fn", x_mean_fn), ("residual_x", residual_x)):
            if hook is not None and not callable(hook):
                raise TypeError(f"{name} must be a callable or None, not "
                                f"{type(hook).__name__}")
        self.x_mean_fn = x_mean_fn
        self.residual_x = residual_x

    def mean(self, particles: np.ndarray, w: np.ndarray, mass: float) -> np.ndarray:
        """The mean (d,) of rows ``particles`` (n, d) of weights ``w`` (n,) summing to
        ``mass``; a new array."""
        if self.x_mean_fn is None:
            return np.einsum("n,nd->d", w, particles) / mass
        out = self.x_mean_fn(readonly(particles), w / mass)
        return np.array(_hook_output(out, "x_mean_fn", particles.shape[1:], particles),
                        dtype=np.float64)

    def deviations(self, particles: np.ndarray, mean: np.ndarray) -> np.ndarray:
        """The deviations (n, d) of rows ``particles`` (n, d) from ``mean`` (d,)."""
        if self.residual_x is None:
            return particles - mean
        out = self.residual_x(readonly(particles), mean)
        return _hook_output(out, "residual_x", particles.shape, particles).astype(
            np.float64, copy=False)


def _hook_output(value: Any, name: str, shape: tuple[int, ...],
                 particles: np.ndarray) -> np.ndarray:
    """``value`` as an array, refused unless it is finite real numbers of ``shape``."""
    out = np.asarray(value)
    # bools are no states here, as everywhere in eigenwalk (True read as 1.0)
    if out.dtype.kind not in "iuf" or out.shape != shape:
        raise InputError(
            f"{name} returned {'an array' if out.ndim else 'a scalar'} of dtype {out.dtype} "
            f"and shape {out.shape} for particles of shape {particles.shape}; expected "
            f"real numbers of shape {shape}")
    if not np.isfinite(out).all():
        # the hook's own fault: it gets finite states only (_Cloud.mean)
        raise InputError(
            f"{name} returned {int(np.count_nonzero(~np.isfinite(out)))} non-finite "
            f"value(s) for particles of shape {particles.shape}; it must return finite "
            "numbers")
    return out


class _Cloud:
    """A weighted cloud whose mean and covariance are computed on first use only; ``step``
    is the filter step it belongs to (for errors)."""

    __slots__ = ("particles", "weights", "hooks", "step", "prior", "_mean", "_cov", "_rows")

    def __init__(self, particles: np.ndarray, weights: Weights,
                 hooks: _Hooks | None, step: int, prior: bool = False) -> None:
        self.particles = particles
        self.weights = weights
        self.hooks = hooks
        self.step = step
        # Before the update, states a model rules out with NaN still carry weight: the
        # prior's moments are then NaN (undefined), not an error, since Saver reads
        # x_prior and P_prior after every update.
        self.prior = prior
        self._mean: np.ndarray | None = None
        self._cov: np.ndarray | None = None
        # The particles and weights the moments sum over, set by mean(): all of them,
        # unless a particle of weight 0 has a non-finite state (a model may mark states
        # it has ruled out so), which makes 0 * NaN = NaN of the sums.
        self._rows: tuple[np.ndarray, np.ndarray] | None = None

    # The mean by einsum, not BLAS: OpenBLAS splits sums of more than 10^4 terms across
    # its threads, which made x depend on the thread count in the last bits (and with it
    # a tracker whose likelihood reads the mean). P keeps the BLAS product, three times
    # faster than einsum's at N = 10^5. Both are handed out read-only: writing into them
    # could not change the cloud, so it is an error rather than lost silently.
    def mean(self) -> np.ndarray:
        if self._mean is None:
            w = self.weights.w
            if self.hooks is None:
                self._rows = self.particles, w
                mean = np.einsum("n,nd->d", w, self.particles) / self.weights.mass
                # a finite mean means every particle is finite: no pass of its own for that
                if not np.isfinite(mean).all():
                    self._rows = self._weighted_rows()
                    if self._rows is not None:
                        mean = np.einsum("n,nd->d", self._rows[1], self._rows[0]) \
                            / self.weights.mass
            else:
                # A hook's mean need not carry a NaN of the states through (a circular
                # mean of a NaN phase does, a median would not): the pass over the
                # states is the one way to keep the ruled-out ones from the hooks.
                self._rows = self.particles, w
                if not np.isfinite(self.particles).all():
                    self._rows = self._weighted_rows()
                mean = np.full(self.particles.shape[1], np.nan) if self._rows is None \
                    else self.hooks.mean(*self._rows, self.weights.mass)
            mean.flags.writeable = False
            self._mean = mean
        return self._mean

    def _weighted_rows(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The particles of positive weight and their weights, once some state is not
        finite: those of weight 0 are states a model ruled out, any other makes the
        moments undefined (a NaN mean, or a hook blamed for the states' NaN): None for a
        prior cloud (NaN moments), an error after the update."""
        w = self.weights.w
        keep = w > 0
        rows = self.particles[keep]
        bad = ~np.isfinite(rows).all(axis=1)
        if bad.any():
            if self.prior:
                return None
            culprits = np.flatnonzero(keep)[bad]
            first = int(culprits[0])
            raise ModelError(
                f"{culprits.size} particle(s) of positive weight hold non-finite states at "
                f"step {self.step} (first: particle {first}, state "
                f"{self.particles[first].tolist()}), so the cloud's moments are undefined. "
                "A model may mark states it rules out with NaN only where their weight is "
                "0 (log-likelihood -inf); before the update that weighs them, x_prior and "
                "P_prior are NaN")
        return rows, w[keep]

    def cov(self) -> np.ndarray:
        if self._cov is None:
            mean = self.mean()
            if self._rows is None:
                d = self.particles.shape[1]
                self._cov = np.full((d, d), np.nan)
                self._cov.flags.writeable = False
                return self._cov
            particles, w = self._rows
            centred = particles - mean if self.hooks is None \
                else self.hooks.deviations(particles, mean)
            cov = (centred * w[:, None]).T @ centred / self.weights.mass
            self._cov = 0.5 * (cov + cov.T)
            self._cov.flags.writeable = False
        return self._cov


class _ModelAttribute:
    """A filterpy attribute that the filter has not: reading or setting it says why.

    A class-level descriptor rather than a ``__setattr__``: the filter's own slots are
    written several times a step, and a ``__setattr__`` would slow every write.
    """

    def __init__(self, name: str) -> None:
        self.name = name

    def __get__(self, instance: Any, owner: type | None = None) -> Any:
        if instance is None:
            return self
        raise AttributeError(f"ParticleFilter has no {self.name!r}: {self._why}")

    def __set__(self, instance: Any, value: Any) -> None:
        raise AttributeError(f"ParticleFilter has no {self.name!r} to set: {self._why}")

    _why = ("the transition noise and the measurement model are those of its model (e.g. "
            "LinearGaussianModel(F, Q, H, R, x0, P0)); build a new filter around a changed "
            "model instead")


class ParticleFilter:
    """Sequential importance resampling (bootstrap) filter with filterpy's attribute names.

    ``predict()`` moves every particle through ``model.transition``; ``update(z)``
    multiplies the weights by ``exp(model.log_likelihood(particles, z))`` in log space and,
    when the effective sample size falls below ``ess_threshold * N``, resamples at the end
    of the same call. It satisfies :class:`~eigenwalk.filters.Filter`, so
    :func:`~eigenwalk.filters.run_filter` and ``filterpy.common.Saver`` take it as they take
    a filterpy ``KalmanFilter``.

    Parameters
    ----------
    model : StateSpaceModel
        ``initial(n, rng) -> (n, d)``, ``transition(x, rng, **kw) -> (n, d)``,
        ``log_likelihood(x, z, **kw) -> (n,)``. A ``log_likelihood`` that declares a
        keyword parameter ``x_prev`` receives the particles as they were before the last
        ``predict`` (row i is the pre-transition state of particle i); methods that declare
        ``t`` receive the time index (see :class:`~eigenwalk.filters.StateSpaceModel`).
    n_particles : int
        Number of particles N >= 1 (a whole float such as 2000.0 counts too).
    resample : str or callable, default "systematic"
        "systematic", "stratified", "residual", "multinomial", a callable
        ``f(weights, rng) -> indexes`` (or ``f(weights, *, rng=None)``, given the generator
        by keyword) or a filterpy-style ``f(weights) -> indexes`` (which uses its own
        random source, so the filter is then reproducible only through it).
    ess_threshold : float, default 0.5
        Resample when ESS < ess_threshold * N; 0 never resamples, 1 resamples every step.
    rng : numpy.random.Generator, int or None
        The one random source of the filter (initial draw, transitions, resampling).
    x_mean_fn : callable, optional
        ``x_mean_fn(particles, weights) -> (d,)``, the mean of a cloud of particles
        (n, d) with normalised weights (n,), as filterpy's ``UnscentedKalmanFilter``
        takes ``x_mean_fn(sigmas, Wm)`` for its sigma points. For a state with a
        periodic coordinate (a phase, an angle), whose plain mean is wrong for a cloud
        that straddles the wrap, it takes the circular mean of that coordinate. Default:
        the weighted mean.
    residual_x : callable, optional
        ``residual_x(particles, mean) -> (n, d)``, the deviations of particles (n, d)
        from a mean (d,), whose weighted outer products make ``P``: for a periodic
        coordinate of period T the difference taken into [-T/2, T/2]. filterpy's UKF
        hook of this name, ``residual_x(a, b)``, takes one sigma point at a time; this
        one takes the whole cloud. Default: ``particles - mean``.

    Attributes
    ----------
    x, P : ndarray, shapes (d,), (d, d)
        Weighted mean and covariance of the current cloud (through ``x_mean_fn`` and
        ``residual_x`` when given): after ``predict`` they equal
        ``x_prior``/``P_prior``, after ``update`` ``x_post``/``P_post``, which are computed
        with the updated weights *before* resampling (resampling adds noise only).
    x_prior, P_prior : ndarray
        Moments after the last ``predict``.
    x_post, P_post : ndarray
        Moments after the last ``update``.
    particles : ndarray, shape (N, d)
        The current cloud (read-only view).
    weights, log_weights : ndarray, shape (N,)
        Normalised weights and their logarithms (computed on access: the filter keeps
        them unnormalised).
    ancestors : ndarray of intp, shape (N,)
        Resampling indices of the last ``update`` (identity when it did not resample).
    resampled : bool
        Whether the last ``update`` resampled.
    neff : float
        Effective sample size 1 / sum w_i^2 at the last ``update``, before resampling
        (N before the first update).
    log_likelihood : float
        Log of the last update's evidence estimate, log sum_i w_i p(z | x_i) with w the
        weights before that update (0.0 before the first update).
    likelihood : float
        ``exp(log_likelihood)``.
    log_evidence : float
        Sum of ``log_likelihood`` over all updates: the log of an unbiased estimate of
        p(z_1, ..., z_t).
    step : int
        Number of ``predict`` calls so far (the time index passed as ``t``).

    Notes
    -----
    The state lives in slots, outside the instance ``__dict__``, so
    ``filterpy.common.Saver`` (which deep-copies ``__dict__`` every ``save()``) copies
    nothing large; it records every property by reference. Pass
    ``ignore=ParticleFilter.SAVER_IGNORE`` (``particles``, ``weights``, ``log_weights``,
    ``ancestors`` and ``model``) to keep only the moments and scalars; without it the
    saver holds every step's (N, d) cloud (by reference: the filter never writes into an
    array it has handed out), a fresh (N,) array per weight attribute and the model,
    which ``Saver.to_array`` cannot always turn into an array.

    The moments ``x``, ``P`` and their ``_prior`` and ``_post`` forms are read-only
    arrays and cannot be set (filterpy's ``kf.x = ...`` idiom): they are the cloud's
    weighted mean and covariance, and the initial cloud is the model's
    (``model.initial``; ``LinearGaussianModel(..., x0, P0)``).

    ``x_mean_fn`` and ``residual_x`` make every moment (``x``, ``P`` and their
    ``_prior`` and ``_post`` forms, so also what :func:`~eigenwalk.filters.run_filter`,
    ``batch_filter`` and ``Saver`` record): P is sum_i w_i r_i r_i' with r the rows of
    ``residual_x(particles, x)``. The hooks get read-only arrays, and only the rows of
    positive weight when some particle holds a non-finite state (as the plain moments
    skip them; a non-finite state of positive weight makes any moment a
    :class:`~eigenwalk.filters.ModelError` naming the step and the first such particle,
    with hooks or without). Their outputs must be finite real numbers of shapes (d,) and
    (n, d), n the rows passed: anything else is an :class:`~eigenwalk.errors.InputError`
    naming the hook, raised where the moment is read; a hook that is not callable is a
    ``TypeError`` at construction.

    filterpy's model attributes (``F``, ``Q``, ``H``, ``R``, ... :attr:`MODEL_ATTRIBUTES`)
    cannot be set on the filter, where they would be ignored: they belong to the model.

    ``update`` may be called before the first ``predict`` (to condition the initial cloud
    on an observation of x_0, as ``particles`` does) and more than once per ``predict``;
    ``x_prev`` is then the initial cloud, or stays aligned through every resampling.

    Examples
    --------
    >>> import numpy as np
    >>> from eigenwalk.filters import LinearGaussianModel, ParticleFilter
    >>> model = LinearGaussianModel(F=[[1.0]], Q=[[0.1]], H=[[1.0]], R=[[0.5]],
    ...                             x0=[0.0], P0=[[1.0]])
    >>> pf = ParticleFilter(model, 1000, rng=0)
    >>> pf.predict(); pf.update(np.array([0.3]))
    >>> pf.x.shape, pf.P.shape
    ((1,), (1, 1))
    """

    #: Properties holding (N, ...) arrays.
    CLOUD_ATTRIBUTES = ("particles", "weights", "log_weights", "ancestors")

    #: What ``filterpy.common.Saver(pf, ignore=...)`` should skip: the cloud, and the
    #: model (an object, which ``Saver.to_array`` may fail to turn into an array).
    SAVER_IGNORE = CLOUD_ATTRIBUTES + ("model",)

    #: The moments, which follow from the cloud: they cannot be set.
    MOMENTS = ("x", "P", "x_prior", "P_prior", "x_post", "P_post")

    #: filterpy's model and gain attributes, which a ParticleFilter takes from its model
    #: or has none of: setting one would change nothing, so it is refused.
    MODEL_ATTRIBUTES = ("F", "B", "H", "Q", "R", "M", "u", "z", "K", "y", "S", "SI",
                        "alpha", "fx", "hx", "dim_z", "inv")

    __slots__ = ("_bound", "_resample", "_ess_threshold", "_hooks", "_rng", "_n", "_particles",
                 "_ancestors", "_resampled", "_neff",
                 "_log_likelihood", "_log_evidence", "_step", "_prior", "_post", "_current",
                 "_identity", "_uniform", "_weights", "_scratch", "_before", "_before_index",
                 "_updates", "_last_ll", "__dict__")

    def __init__(self, model: Any, n_particles: int, resample: str | Callable = "systematic",
                 ess_threshold: float = 0.5,
                 rng: np.random.Generator | int | None = None, *,
                 x_mean_fn: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                 residual_x: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
                 ) -> None:
        # the package's one rule for counts (as the tracker's n_particles and move's
        # n_steps): whole numbers, 2000.0 is 2000; a bool, text or 2.5 is refused
        n = count(n_particles, 1, "n_particles")
        self._bound = BoundModel(model)
        self._resample = as_resampler(resample)
        self._ess_threshold = check_ess_threshold(ess_threshold)
        # None without hooks: the moments keep their fast path
        self._hooks = None if x_mean_fn is None and residual_x is None \
            else _Hooks(x_mean_fn, residual_x)
        self._rng = as_generator(rng)
        self._n = n
        particles = self._bound.initial(n, self._rng)
        # Shared, read-only: assigned (never written to) after every update that keeps
        # or resets the weights, so no step allocates them anew.
        self._identity = readonly(np.arange(n))
        self._uniform = Weights.uniform(n)
        self._scratch = _Scratch(n)
        self._particles = particles
        self._weights = self._uniform
        self._ancestors = self._identity
        self._resampled = False
        self._neff = float(n)
        self._log_likelihood = 0.0
        self._log_evidence = 0.0
        self._step = 0
        cloud = _Cloud(particles, self._weights, self._hooks, 0)
        self._prior = self._post = self._current = cloud
        # The states before the last predict (the initial cloud before any), by
        # reference: row _before_index[i] belongs to particle i (all the resamplings
        # since, composed; None for the identity), aligned only when someone asks
        # (_previous). Then the number of updates since that predict and the last
        # update's log-likelihoods, rows of the cloud before its resampling.
        self._before = particles
        self._before_index: np.ndarray | None = None
        self._updates = 0
        self._last_ll: np.ndarray | None = None

    def __repr__(self) -> str:
        return (f"ParticleFilter(model={type(self._bound.model).__name__}, "
                f"n_particles={self._n}, "
                f"resample={getattr(self._resample, '__name__', self._resample)!r}, "
                f"ess_threshold={self._ess_threshold}, step={self._step})")

    def predict(self, **kw: Any) -> None:
        """Draw each particle's successor from ``model.transition``.

        Parameters
        ----------
        **kw
            Passed to ``model.transition`` (as is ``t`` when the method declares it).
        """
        t = self._step + 1
        new = self._bound.transition(self._particles, self._rng, t, kw)
        self._step = t
        self._before = self._particles
        self._before_index = None
        self._updates = 0
        self._particles = new
        self._prior = self._current = _Cloud(new, self._weights, self._hooks, t, prior=True)

    def update(self, z: Any, **kw: Any) -> None:
        """Reweight by the likelihood of ``z``; resample when ESS < ess_threshold * N.

        Parameters
        ----------
        z : object
            The observation, passed to ``model.log_likelihood``. None, as in filterpy,
            is a missing measurement: nothing is reweighted or resampled, ``x_post`` and
            ``P_post`` are the prior's, ``log_likelihood`` is 0 and ``log_evidence``
            stays as it was.
        **kw
            Passed to ``model.log_likelihood`` (with ``x_prev`` and ``t`` when declared).

        Raises
        ------
        ModelError
            When the log-likelihood has the wrong shape, is no array of real numbers or
            contains NaN or +inf, or when the model writes into the states it is given
            (read-only); the message names the step.
        InputError
            When a custom resampler returns bad indexes or picks a particle of weight 0.
        DegenerateWeightsError
            When every particle has log-likelihood -inf; the filter is left unchanged.
        """
        if z is None:
            self._post = self._current
            self._neff = self._weights.ess()
            self._log_likelihood = 0.0
            self._resampled = False
            self._ancestors = self._identity
            self._last_ll = None
            return
        x_prev = self._previous() if self._bound.likelihood_takes_x_prev else None
        weights, increment, ll = reweight(self._bound, self._particles, self._weights, z,
                                          x_prev, self._step, kw)
        idx, ess = resample_if_needed(weights, self._ess_threshold, self._resample, self._rng,
                                      self._scratch)
        self._post = self._current = _Cloud(self._particles, weights, self._hooks,
                                             self._step)
        self._neff = ess
        self._log_likelihood = increment
        self._log_evidence += increment
        self._resampled = idx is not None
        self._updates += 1
        self._last_ll = ll
        if idx is None:
            self._weights = weights
            self._ancestors = self._identity
        else:
            # take: several times faster than fancy indexing for (N, d) arrays
            self._particles = self._particles.take(idx, axis=0)
            self._before_index = idx if self._before_index is None \
                else self._before_index.take(idx)
            self._weights = self._uniform
            self._ancestors = idx

    def _previous(self) -> np.ndarray:
        """The states before the last predict, row i that of particle i."""
        if self._before_index is not None:
            self._before = self._before.take(self._before_index, axis=0)
            self._before_index = None
        return self._before

    def move(self, z: Any, n_steps: int = 1, step_std: Any = None,
             wrap: Callable[[np.ndarray], np.ndarray] | None = None, **kw: Any) -> float:
        """Rejuvenate the cloud with Metropolis moves after ``update(z)`` (resample-move).

        Each particle takes ``n_steps`` random-walk Metropolis steps (see
        :func:`~eigenwalk.filters.moves.metropolis_move`) whose target is its own
        filtering density, p(x_t | x_{t-1}) p(z | x_t) with its own pre-transition state
        x_{t-1}, so that the weighted cloud still estimates the same posterior while the
        copies that resampling made move apart. The weights, ``log_likelihood``,
        ``log_evidence``, ``x_post`` and ``P_post`` are unchanged; ``particles``, ``x`` and
        ``P`` describe the moved cloud. It may follow any update, resampled or not (the
        kernel leaves each particle's target invariant, whatever the weights). Costs
        ``n_steps`` likelihood evaluations, one more when ``move`` is called again
        before the next ``predict``.

        Parameters
        ----------
        z : object
            The observation of the last ``update`` (the target's likelihood).
        n_steps : int
            Metropolis steps per particle, >= 1.
        step_std : float or array_like, shape (d,)
            Proposal standard deviation per coordinate (required; a fraction of the
            transition noise is a good start).
        wrap : callable, optional
            Maps proposals (N, d) onto the state space by periodicity, e.g. a phase modulo
            its period (a clipping map would bias the moves).
        **kw
            Passed to ``model.log_likelihood``, as in ``update``.

        Returns
        -------
        float
            The fraction of proposals accepted.

        Raises
        ------
        TypeError
            When the model has no ``transition_log_density``.
        InputError
            Unless exactly one ``update`` followed the last ``predict``, and for a bad
            ``n_steps`` or ``step_std``.
        """
        if step_std is None:
            raise InputError("move needs step_std, the proposal standard deviation per "
                             "coordinate")
        if self._step == 0 or self._updates != 1:
            raise InputError(
                f"move targets p(x_t | x_(t-1)) p(z | x_t): it needs one predict() and then "
                f"exactly one update(z) (got {self._updates} update(s) since the last "
                f"predict{'' if self._step else ', and no predict'})")
        bound, t = self._bound, self._step
        # After one update the pending alignment is that update's resampling, which the
        # likelihoods need too (once: later moves start from aligned arrays).
        index = self._before_index
        x_prev = self._previous()
        if index is not None and self._last_ll is not None:
            self._last_ll = self._last_ll.take(index)

        def log_target(x: np.ndarray) -> np.ndarray:
            loglik = bound.log_likelihood(x, z, x_prev, t, kw)
            if not (loglik < np.inf).all():
                raise bound.invalid_values(loglik, t)
            return bound.transition_log_density(x, x_prev, t) + loglik

        current = None
        if self._last_ll is not None:
            current = bound.transition_log_density(self._particles, x_prev, t) + self._last_ll
        result = metropolis_move(self._particles, log_target, step_std, self._rng,
                                 n_steps, wrap, current)
        self._particles = result.particles
        self._last_ll = None
        self._current = _Cloud(self._particles, self._weights, self._hooks, t)
        return result.acceptance

    def batch_filter(self, zs: Iterable[Any], saver: Any = None, *,
                     predict_kw: dict[str, Any] | None = None,
                     update_kw: dict[str, Any] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Run ``predict(**predict_kw); update(z, **update_kw)`` over ``zs``; see
        :func:`~eigenwalk.filters.run_filter`.

        Returns
        -------
        means : ndarray, shape (T, d)
            ``x_post`` of each step.
        covs : ndarray, shape (T, d, d)
            ``P_post`` of each step.
        """
        return run_filter(self, zs, saver=saver, predict_kw=predict_kw, update_kw=update_kw)

    @property
    def model(self) -> Any:
        """The model the filter was built with."""
        return self._bound.model

    @property
    def n_particles(self) -> int:
        """Number of particles N."""
        return self._n

    @property
    def dim_x(self) -> int:
        """State dimension d."""
        return self._particles.shape[1]

    @property
    def step(self) -> int:
        """Number of ``predict`` calls so far."""
        return self._step

    @property
    def x(self) -> np.ndarray:
        """Weighted mean (``x_mean_fn`` when given), shape (d,): of the predicted cloud
        after ``predict``, of the reweighted cloud before any resampling after ``update``
        (``x_post``), of the moved cloud after ``move``."""
        return self._current.mean()

    @property
    def P(self) -> np.ndarray:
        """Weighted covariance (of ``residual_x`` when given), shape (d, d), of the cloud
        :attr:`x` describes."""
        return self._current.cov()

    @property
    def x_prior(self) -> np.ndarray:
        """Weighted mean after the last ``predict``, shape (d,)."""
        return self._prior.mean()

    @property
    def P_prior(self) -> np.ndarray:
        """Weighted covariance after the last ``predict``, shape (d, d)."""
        return self._prior.cov()

    @property
    def x_post(self) -> np.ndarray:
        """Weighted mean after the last ``update`` (before resampling), shape (d,)."""
        return self._post.mean()

    @property
    def P_post(self) -> np.ndarray:
        """Weighted covariance after the last ``update`` (before resampling), shape (d, d)."""
        return self._post.cov()

    @property
    def particles(self) -> np.ndarray:
        """The current cloud, shape (N, d), read-only."""
        return readonly(self._particles)

    @property
    def log_weights(self) -> np.ndarray:
        """Normalised log-weights of ``particles``, shape (N,)."""
        return self._weights.normalised_log()

    @property
    def weights(self) -> np.ndarray:
        """Normalised weights of ``particles``, shape (N,).

        ``exp(log_weights)``, except that weights below 1e-150 of the largest are 0.
        """
        return self._weights.normalised()

    @property
    def ancestors(self) -> np.ndarray:
        """Resampling indices of the last ``update``, shape (N,), read-only."""
        return readonly(self._ancestors)

    @property
    def resampled(self) -> bool:
        """Whether the last ``update`` resampled."""
        return self._resampled

    @property
    def neff(self) -> float:
        """Effective sample size at the last ``update``, before resampling."""
        return self._neff

    @property
    def log_likelihood(self) -> float:
        """Log evidence estimate of the last ``update``: log sum_i w_i p(z | x_i)."""
        return self._log_likelihood

    @property
    def likelihood(self) -> float:
        """``exp(log_likelihood)`` (0.0 on underflow)."""
        with np.errstate(over="ignore", under="ignore"):
            return float(np.exp(self._log_likelihood))

    @property
    def log_evidence(self) -> float:
        """Running sum of ``log_likelihood``: log of the estimate of p(z_1..z_t)."""
        return self._log_evidence


def _moment_setter(name: str) -> Callable[[ParticleFilter, Any], None]:
    def refuse(self: ParticleFilter, value: Any) -> None:
        raise AttributeError(
            f"ParticleFilter.{name} cannot be set: it is a moment of the particle cloud. "
            "The initial cloud comes from model.initial (LinearGaussianModel's x0 and P0): "
            "build the filter around a model with the state you want")
    return refuse


for _name in ParticleFilter.MODEL_ATTRIBUTES:
    setattr(ParticleFilter, _name, _ModelAttribute(_name))
for _name in ParticleFilter.MOMENTS:
    setattr(ParticleFilter, _name, ParticleFilter.__dict__[_name].setter(_moment_setter(_name)))
del _name
