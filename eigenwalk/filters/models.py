"""Two reference state-space models for tests, tutorials and benchmarks.

- :class:`LinearGaussianModel`: x_t = F x_{t-1} + w, z_t = H x_t + v, the model of a
  Kalman filter, so a particle filter on it can be checked against an exact answer.
- :class:`UnivariateGrowthModel`: the nonlinear benchmark of Kitagawa (1996) and Gordon,
  Salmond and Smith (1993),
  x_t = x_{t-1}/2 + 25 x_{t-1}/(1 + x_{t-1}^2) + 8 cos(1.2 t) + v_t,
  z_t = x_t^2 / 20 + w_t, with a bimodal posterior no Kalman filter follows.

Both follow :class:`~eigenwalk.filters.StateSpaceModel` and also provide
``transition_log_density(x, x_prev)`` and ``simulate(n_steps, rng)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.linalg import solve_triangular

from .._numbers import count, positive, real_array
from .._random import as_generator
from ..errors import InputError

__all__ = ["LinearGaussianModel", "UnivariateGrowthModel"]

_LOG_2PI = float(np.log(2.0 * np.pi))


def _matrix(value: Any, name: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    # real numbers only: a bool matrix was taken as 0 and 1, a complex one as its real part
    a = np.array(real_array(value, name), dtype=float, ndmin=2)
    if a.ndim != 2 or any(s is not None and s != got for s, got in zip(shape, a.shape)):
        want = "x".join("?" if s is None else str(s) for s in shape)
        raise InputError(f"{name} must be a {want} matrix, got shape {np.shape(value)}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got {a}")
    return a


def _finite_observation(z: Any) -> np.ndarray:
    """``z`` as floats, refused unless every entry is a finite real number."""
    obs = real_array(z, "observation z")
    if not np.isfinite(obs).all():
        raise InputError(f"observation z must hold finite numbers, got {z!r}; a missing "
                         "measurement is None (ParticleFilter.update(None), sir_step(..., "
                         "None, ...)), which skips the reweighting")
    return obs


def _check_symmetric(a: np.ndarray, name: str) -> None:
    """Refuse a matrix that is not symmetric to round-off, on the scale of its entries
    (np.allclose's absolute 1e-8 alone took any covariance of entries below 1e-8)."""
    if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise InputError(f"{name} must be symmetric, got {a.tolist()}")


def _sqrt_psd(a: np.ndarray, name: str) -> np.ndarray:
    """A factor S with S S' = a for a symmetric positive semi-definite matrix."""
    _check_symmetric(a, name)
    try:
        return np.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        pass
    values, vectors = np.linalg.eigh(a)
    if values.min() < -1e-10 * max(1.0, float(values.max())):
        raise InputError(
            f"{name} must be positive semi-definite; its smallest eigenvalue is {values.min()}")
    return vectors * np.sqrt(np.clip(values, 0.0, None))


def _cholesky_pd(a: np.ndarray, name: str) -> np.ndarray:
    try:
        return np.linalg.cholesky(a)
    except np.linalg.LinAlgError:
        raise InputError(f"{name} must be positive definite, got {a.tolist()}") from None


class _Gaussian:
    """Zero-mean Gaussian log density from a Cholesky factor L of the covariance L L'."""

    def __init__(self, chol: np.ndarray) -> None:
        k = chol.shape[0]
        # One triangular inverse up front: each evaluation is then a plain matrix product,
        # much cheaper than a LAPACK solve per call for the small k of filtering models.
        self._whiten = solve_triangular(chol, np.eye(k), lower=True).T
        self._constant = -float(np.log(np.diag(chol)).sum()) - 0.5 * k * _LOG_2PI

    def log_density(self, residual: np.ndarray) -> np.ndarray:
        """log N(r; 0, L L') for each row r of ``residual`` (n, k); shape (n,)."""
        whitened = residual @ self._whiten
        return -0.5 * np.einsum("ij,ij->i", whitened, whitened) + self._constant


class LinearGaussianModel:
    """Linear-Gaussian state-space model x_t = F x_{t-1} + w_t, z_t = H x_t + v_t.

    w_t ~ N(0, Q), v_t ~ N(0, R), x_0 ~ N(x0, P0): the model filterpy's ``KalmanFilter``
    solves exactly (set its ``x, P, F, Q, H, R`` to the same values).

    Parameters
    ----------
    F : array_like, shape (d, d)
        State transition matrix.
    Q : array_like, shape (d, d)
        Process noise covariance, symmetric positive semi-definite (positive definite for
        ``transition_log_density``).
    H : array_like, shape (k, d)
        Measurement matrix.
    R : array_like, shape (k, k)
        Measurement noise covariance, positive definite.
    x0 : array_like, shape (d,)
        Mean of the initial state.
    P0 : array_like, shape (d, d)
        Covariance of the initial state, positive semi-definite.

    Examples
    --------
    A 1-D constant-velocity tracker observed in position:

    >>> import numpy as np
    >>> dt = 1.0
    >>> model = LinearGaussianModel(
    ...     F=[[1, dt], [0, 1]], Q=0.01 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]),
    ...     H=[[1, 0]], R=[[0.25]], x0=[0, 1], P0=np.eye(2))
    >>> states, zs = model.simulate(10, rng=0)
    >>> states.shape, zs.shape
    ((10, 2), (10, 1))
    """

    def __init__(self, F: Any, Q: Any, H: Any, R: Any, x0: Any, P0: Any) -> None:
        self.F = _matrix(F, "F", (None, None))
        d = self.F.shape[0]
        if self.F.shape != (d, d):
            raise InputError(f"F must be square, got shape {self.F.shape}")
        self.Q = _matrix(Q, "Q", (d, d))
        self.H = _matrix(H, "H", (None, d))
        k = self.H.shape[0]
        self.R = _matrix(R, "R", (k, k))
        # a scalar for a 1-D state, as F, Q, H, R and P0 may be
        x0 = real_array(x0, "x0")
        x0 = x0.reshape(-1) if x0.ndim == 0 else x0
        if x0.shape not in ((d,), (d, 1)):
            raise InputError(f"x0 must have shape ({d},), got {x0.shape}")
        # a NaN mean made every initial state NaN, blamed on log_likelihood at step 1
        if not np.all(np.isfinite(x0)):
            raise InputError(f"x0 must be finite, got {x0.reshape(d).tolist()}")
        self.x0 = x0.reshape(d)
        self.P0 = _matrix(P0, "P0", (d, d))
        self._q_factor = _sqrt_psd(self.Q, "Q")
        self._p0_factor = _sqrt_psd(self.P0, "P0")
        _check_symmetric(self.R, "R")
        self._r_chol = _cholesky_pd(self.R, "R")
        self._observation_noise = _Gaussian(self._r_chol)
        self._transition_noise: _Gaussian | None = None

    def __repr__(self) -> str:
        return f"LinearGaussianModel(dim_x={self.dim_x}, dim_z={self.dim_z})"

    @property
    def dim_x(self) -> int:
        """State dimension d."""
        return self.F.shape[0]

    @property
    def dim_z(self) -> int:
        """Observation dimension k."""
        return self.H.shape[0]

    def initial(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """Draw ``n`` initial states from N(x0, P0); shape (n, d)."""
        noise = as_generator(rng).standard_normal((n, self.dim_x))
        return self.x0 + noise @ self._p0_factor.T

    def transition(self, x: np.ndarray, rng: np.random.Generator | int | None = None
                   ) -> np.ndarray:
        """Draw x_t ~ N(F x_{t-1}, Q) for each row of ``x`` (n, d); shape (n, d)."""
        noise = as_generator(rng).standard_normal(x.shape)
        return x @ self.F.T + noise @ self._q_factor.T

    def _observation(self, z: Any) -> np.ndarray:
        obs = _finite_observation(z)
        if obs.size != self.dim_z or obs.ndim > 2:
            raise InputError(
                f"observation z must have {self.dim_z} element(s) (shape ({self.dim_z},)), "
                f"got shape {obs.shape}")
        return obs.reshape(self.dim_z)

    def log_likelihood(self, x: np.ndarray, z: Any) -> np.ndarray:
        """log N(z; H x, R) for each row of ``x`` (n, d); shape (n,).

        ``z`` may be shaped (k,), (k, 1) or, when k = 1, a scalar.
        """
        return self._observation_noise.log_density(self._observation(z) - x @ self.H.T)

    def transition_log_density(self, x: np.ndarray, x_prev: np.ndarray) -> np.ndarray:
        """log N(x_i; F x_prev_i, Q) row by row for ``x``, ``x_prev`` (n, d); shape (n,).

        Raises
        ------
        eigenwalk.InputError
            When Q is singular (the density does not exist).
        """
        if self._transition_noise is None:
            self._transition_noise = _Gaussian(
                _cholesky_pd(self.Q, "Q (for transition_log_density)"))
        return self._transition_noise.log_density(np.asarray(x) - np.asarray(x_prev) @ self.F.T)

    def simulate(self, n_steps: int, rng: np.random.Generator | int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Draw a trajectory x_1..x_T and its observations z_1..z_T (x_0 is not returned).

        Returns
        -------
        states : ndarray, shape (T, d)
        observations : ndarray, shape (T, k)

        Raises
        ------
        eigenwalk.InputError
            When ``n_steps`` is no whole number >= 0 (3.0 is 3).
        """
        n_steps = count(n_steps, 0, "n_steps of LinearGaussianModel.simulate")
        generator = as_generator(rng)
        x = self.initial(1, generator)
        states = np.empty((n_steps, self.dim_x))
        for t in range(n_steps):
            x = self.transition(x, generator)
            states[t] = x[0]
        noise = generator.standard_normal((n_steps, self.dim_z)) @ self._r_chol.T
        return states, states @ self.H.T + noise


class UnivariateGrowthModel:
    """The univariate nonstationary growth model (Kitagawa 1996; Gordon et al. 1993).

    x_0 ~ N(0, sigma_0^2);
    x_t = x_{t-1}/2 + 25 x_{t-1} / (1 + x_{t-1}^2) + 8 cos(1.2 t) + v_t, v_t ~ N(0, sigma_v^2);
    z_t = x_t^2 / 20 + w_t, w_t ~ N(0, sigma_w^2).
    States are (n, 1) arrays; ``t`` is the time index of the new state (1 for the first
    transition), which :class:`~eigenwalk.filters.ParticleFilter` passes automatically.

    Parameters
    ----------
    sigma_v : float, default sqrt(10)
        Standard deviation of the process noise.
    sigma_w : float, default 1
        Standard deviation of the observation noise.
    sigma_0 : float, default sqrt(5)
        Standard deviation of the initial state.
    """

    dim_x = 1
    dim_z = 1

    def __init__(self, sigma_v: float = float(np.sqrt(10.0)), sigma_w: float = 1.0,
                 sigma_0: float = float(np.sqrt(5.0))) -> None:
        for name, value in (("sigma_v", sigma_v), ("sigma_w", sigma_w), ("sigma_0", sigma_0)):
            # positive(), not np.isfinite: True was taken as 1.0, "3" and None were
            # numpy's TypeError
            if not positive(value):
                raise InputError(f"{name} must be a positive number, got {value!r}")
        self.sigma_v = float(sigma_v)
        self.sigma_w = float(sigma_w)
        self.sigma_0 = float(sigma_0)

    def __repr__(self) -> str:
        return (f"UnivariateGrowthModel(sigma_v={self.sigma_v}, sigma_w={self.sigma_w}, "
                f"sigma_0={self.sigma_0})")

    @staticmethod
    def drift(x: np.ndarray, t: int) -> np.ndarray:
        """Mean of x_t given x_{t-1} = ``x`` (any shape)."""
        return 0.5 * x + 25.0 * x / (1.0 + x * x) + 8.0 * np.cos(1.2 * t)

    def initial(self, n: int, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """Draw ``n`` initial states; shape (n, 1)."""
        return self.sigma_0 * as_generator(rng).standard_normal((n, 1))

    def transition(self, x: np.ndarray, rng: np.random.Generator | int | None = None, *,
                   t: int) -> np.ndarray:
        """Draw x_t given each row of ``x`` (n, 1); shape (n, 1)."""
        return self.drift(x, t) + self.sigma_v * as_generator(rng).standard_normal(x.shape)

    def log_likelihood(self, x: np.ndarray, z: Any) -> np.ndarray:
        """log N(z; x^2/20, sigma_w^2) for each row of ``x`` (n, 1); shape (n,)."""
        obs = _finite_observation(z)
        if obs.size != 1:
            raise InputError(f"observation z must be a scalar, got shape {obs.shape}")
        r = (float(obs.reshape(())) - x[:, 0] ** 2 / 20.0) / self.sigma_w
        return -0.5 * r * r - np.log(self.sigma_w) - 0.5 * _LOG_2PI

    def transition_log_density(self, x: np.ndarray, x_prev: np.ndarray, *, t: int
                               ) -> np.ndarray:
        """log density of row i of ``x`` (n, 1) given row i of ``x_prev`` at time ``t``."""
        r = (np.asarray(x)[:, 0] - self.drift(np.asarray(x_prev)[:, 0], t)) / self.sigma_v
        return -0.5 * r * r - np.log(self.sigma_v) - 0.5 * _LOG_2PI

    def simulate(self, n_steps: int, rng: np.random.Generator | int | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Draw x_1..x_T and z_1..z_T; shapes (T, 1) and (T, 1).

        Raises
        ------
        eigenwalk.InputError
            When ``n_steps`` is no whole number >= 0 (3.0 is 3).
        """
        n_steps = count(n_steps, 0, "n_steps of UnivariateGrowthModel.simulate")
        generator = as_generator(rng)
        x = self.initial(1, generator)
        states = np.empty((n_steps, 1))
        for t in range(1, n_steps + 1):
            x = self.transition(x, generator, t=t)
            states[t - 1] = x[0]
        zs = states ** 2 / 20.0 + self.sigma_w * generator.standard_normal((n_steps, 1))
        return states, zs
