"""ParticleFilter's x_mean_fn and residual_x: moments of a state with a periodic coordinate.

The references are computed here without the hooks: a closed-form circular mean of a cloud
built symmetric about a known phase, circular means as atan2 of weighted sines and cosines,
wrapped residuals chosen by brute force among the differences d, d - T and d + T, and
numpy's np.average / np.cov for the default moments.
"""

from __future__ import annotations

import numpy as np
import pytest
from filterpy.common import Saver

from eigenwalk.errors import InputError
from eigenwalk.filters import ModelError, ParticleFilter, run_filter

#: Period of the toy model's first coordinate.
T = 10.0


def circular_mean(particles, weights):
    """The hook under test: column 0 as a circular mean modulo T, column 1 plain."""
    out = weights @ particles
    out[0] = np.angle(weights @ np.exp(2j * np.pi * particles[:, 0] / T)) * T / (2 * np.pi) % T
    return out


def wrapped_residual(particles, mean):
    """The hook under test: column 0's difference taken into [-T/2, T/2)."""
    out = particles - mean
    out[:, 0] = (out[:, 0] + T / 2) % T - T / 2
    return out


HOOKS = {"x_mean_fn": circular_mean, "residual_x": wrapped_residual}


class Ring:
    """State (phase on a circle of length T, position y), observed through y alone, so
    that the weights after an update are exp(-(y - z)^2 / 2), normalised.

    ``start`` (n, 2) is the initial cloud, returned as it is.
    """

    def __init__(self, start):
        self.start = np.asarray(start, dtype=float)

    def initial(self, n, rng):
        assert n == self.start.shape[0]
        return self.start.copy()

    def transition(self, x, rng):
        out = x + rng.normal(scale=[0.3, 0.5], size=x.shape)
        out[:, 0] %= T
        return out

    def log_likelihood(self, x, z):
        return -0.5 * (x[:, 1] - z) ** 2


def reference_weights(y, z):
    w = np.exp(-0.5 * (y - z) ** 2)
    return w / w.sum()


def reference_circular_mean(phase, w):
    angle = 2 * np.pi * phase / T
    return np.arctan2(np.sum(w * np.sin(angle)), np.sum(w * np.cos(angle))) * T / (2 * np.pi) % T


def brute_force_residuals(x, mean):
    """x - mean with column 0 the one of d - T, d, d + T nearest 0."""
    d = x - mean
    options = d[:, :1] + np.array([-T, 0.0, T])
    d[:, 0] = options[np.arange(len(d)), np.argmin(np.abs(options), axis=1)]
    return d


def reference_moments(particles, w):
    mean = np.array([reference_circular_mean(particles[:, 0], w), np.sum(w * particles[:, 1])])
    r = brute_force_residuals(particles, mean)
    return mean, np.einsum("n,ni,nj->ij", w, r, r)


def wrap_distance(a, b):
    return abs((a - b + T / 2) % T - T / 2)


def straddling_cloud(seed=0, n=400):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.normal(0.2, 0.8, n) % T, rng.normal(0.0, 1.0, n)])


def test_the_hooks_give_the_closed_form_circular_mean_and_wrapped_covariance() -> None:
    # Pairs of particles at c - a_k and c + a_k (taken modulo T), sharing their y_k and
    # so their weight: the circular mean is c exactly, the wrapped variance
    # sum_k w_k a_k^2, and the pairs' residuals cancel in the phase-y covariance.
    c, a = 0.1, np.array([0.2, 0.35, 0.5, 0.05, 1.5])
    y = np.array([0.0, 1.0, -1.0, 2.0, 0.3])
    start = np.column_stack([np.concatenate([(c - a) % T, c + a]), np.tile(y, 2)])
    pf = ParticleFilter(Ring(start), len(start), ess_threshold=0.0, rng=0, **HOOKS)
    pf.update(0.5)
    w = reference_weights(y, 0.5)              # one pair's weight, the pairs summing to 1
    np.testing.assert_allclose(pf.weights, np.tile(w, 2) / 2, rtol=1e-12)
    assert wrap_distance(pf.x[0], c) < 1e-12
    assert pf.x[1] == pytest.approx(np.sum(w * y), abs=1e-12)
    np.testing.assert_allclose(pf.P, [[np.sum(w * a ** 2), 0.0],
                                      [0.0, np.sum(w * (y - np.sum(w * y)) ** 2)]],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(pf.x_post, pf.x)
    np.testing.assert_array_equal(pf.P_post, pf.P)
    # the plain moments of the same cloud: a mean half a period away, a variance of ~T^2/4
    plain = ParticleFilter(Ring(start), len(start), ess_threshold=0.0, rng=0)
    plain.update(0.5)
    assert wrap_distance(plain.x[0], c) > 2.0 and plain.P[0, 0] > 10.0


def test_every_moment_goes_through_the_hooks() -> None:
    start = straddling_cloud()
    pf = ParticleFilter(Ring(start), len(start), ess_threshold=0.0, rng=1, **HOOKS)
    mean, cov = reference_moments(start, np.full(len(start), 1 / len(start)))
    np.testing.assert_allclose(pf.x, mean, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pf.P, cov, rtol=1e-10, atol=1e-12)
    pf.predict()
    mean, cov = reference_moments(np.asarray(pf.particles), pf.weights)
    np.testing.assert_allclose(pf.x_prior, mean, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pf.P_prior, cov, rtol=1e-10, atol=1e-12)
    pf.update(0.7)
    w = reference_weights(pf.particles[:, 1], 0.7)
    mean, cov = reference_moments(np.asarray(pf.particles), w)
    np.testing.assert_allclose(pf.x_post, mean, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pf.P_post, cov, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(pf.x, pf.x_post)
    np.testing.assert_array_equal(pf.P, pf.P_post)


class Reference:
    """A saver whose save() takes the reference moments of the filter's cloud (which is
    the posterior's: the filter never resamples)."""

    def __init__(self, pf):
        self.pf, self.means, self.covs = pf, [], []

    def save(self):
        mean, cov = reference_moments(np.asarray(self.pf.particles), self.pf.weights)
        self.means.append(mean)
        self.covs.append(cov)


@pytest.mark.parametrize("loop", ["run_filter", "batch_filter"])
def test_run_filter_batch_filter_and_saver_record_the_hooked_moments(loop) -> None:
    zs = np.array([0.3, -0.2, 0.5, 0.1, 0.0])
    pf = ParticleFilter(Ring(straddling_cloud(2)), 400, ess_threshold=0.0, rng=2, **HOOKS)
    reference = Reference(pf)
    means, covs = (run_filter(pf, zs, saver=reference) if loop == "run_filter"
                   else pf.batch_filter(zs, saver=reference))
    np.testing.assert_allclose(means, reference.means, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(covs, reference.covs, rtol=1e-10, atol=1e-12)
    pf = ParticleFilter(Ring(straddling_cloud(2)), 400, ess_threshold=0.0, rng=2, **HOOKS)
    saver = Saver(pf, ignore=ParticleFilter.SAVER_IGNORE)
    run_filter(pf, zs, saver=saver)
    saver.to_array()
    np.testing.assert_array_equal(saver.x, means)
    np.testing.assert_array_equal(saver.P, covs)


def test_the_default_moments_are_the_plain_weighted_mean_and_covariance() -> None:
    start = straddling_cloud(3)
    pf = ParticleFilter(Ring(start), len(start), ess_threshold=0.0, rng=3)
    pf.predict()
    pf.update(0.4)
    x, w = np.asarray(pf.particles), reference_weights(pf.particles[:, 1], 0.4)
    np.testing.assert_allclose(pf.x, np.average(x, axis=0, weights=w), rtol=1e-12)
    np.testing.assert_allclose(pf.P, np.cov(x.T, aweights=w, bias=True), rtol=1e-10)


def test_each_hook_alone_keeps_the_default_of_the_other() -> None:
    start = straddling_cloud(4)
    w = np.full(len(start), 1 / len(start))
    # residual_x alone: the plain mean, the covariance of the wrapped residuals about it
    pf = ParticleFilter(Ring(start), len(start), rng=0, residual_x=wrapped_residual)
    plain = np.average(start, axis=0, weights=w)
    np.testing.assert_allclose(pf.x, plain, rtol=1e-12)
    r = brute_force_residuals(start, plain)
    np.testing.assert_allclose(pf.P, np.einsum("n,ni,nj->ij", w, r, r), rtol=1e-10)
    # x_mean_fn alone: the hook's mean, plain differences from it
    pf = ParticleFilter(Ring(start), len(start), rng=0, x_mean_fn=circular_mean)
    mean = np.array([reference_circular_mean(start[:, 0], w), np.mean(start[:, 1])])
    np.testing.assert_allclose(pf.x, mean, rtol=1e-12, atol=1e-12)
    d = start - mean
    np.testing.assert_allclose(pf.P, np.einsum("n,ni,nj->ij", w, d, d), rtol=1e-10)


class RuledOut(Ring):
    """Ring whose transition marks states with y > 1 as NaN, of log-likelihood -inf."""

    def transition(self, x, rng):
        out = super().transition(x, rng)
        out[out[:, 1] > 1.0] = np.nan
        return out

    def log_likelihood(self, x, z):
        return np.where(np.isnan(x[:, 1]), -np.inf, super().log_likelihood(x, z))


def test_the_hooks_see_no_ruled_out_state() -> None:
    seen = []

    def mean_fn(particles, weights):
        seen.append(np.isfinite(particles).all())
        return circular_mean(particles, weights)

    def residual_fn(particles, mean):
        seen.append(np.isfinite(particles).all())
        return wrapped_residual(particles, mean)

    pf = ParticleFilter(RuledOut(straddling_cloud(5)), 400, ess_threshold=0.0, rng=5,
                        x_mean_fn=mean_fn, residual_x=residual_fn)
    pf.predict()
    pf.update(0.0)
    x, w = np.asarray(pf.particles), pf.weights
    keep = w > 0
    assert np.isnan(x).any() and keep.sum() > 100
    mean, cov = reference_moments(x[keep], w[keep] / w[keep].sum())
    np.testing.assert_allclose(pf.x, mean, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pf.P, cov, rtol=1e-10, atol=1e-12)
    assert seen == [True, True]


@pytest.mark.parametrize("hook, output, message", [
    ("x_mean_fn", lambda p, w: np.zeros(3), r"x_mean_fn returned an array .* shape \(3,\)"),
    ("x_mean_fn", lambda p, w: np.zeros((2, 1)), r"x_mean_fn .* shape \(2, 1\)"),
    ("x_mean_fn", lambda p, w: 0.0, r"x_mean_fn returned a scalar"),
    ("x_mean_fn", lambda p, w: np.zeros(2, dtype=complex), r"x_mean_fn .* dtype complex"),
    ("x_mean_fn", lambda p, w: np.array([np.nan, 0.0]),
     r"x_mean_fn returned 1 non-finite value\(s\)"),
    ("residual_x", lambda p, m: (p - m)[:, 0], r"residual_x .* shape \(10,\)"),
    ("residual_x", lambda p, m: (p - m)[1:], r"residual_x .* shape \(9, 2\)"),
    ("residual_x", lambda p, m: np.full(p.shape, np.inf),
     r"residual_x returned 20 non-finite value\(s\)"),
])
def test_bad_hook_outputs_are_errors_naming_the_hook(hook, output, message) -> None:
    pf = ParticleFilter(Ring(straddling_cloud(6, n=10)), 10, rng=0, **{hook: output})
    read = (lambda: pf.x) if hook == "x_mean_fn" else (lambda: pf.P)
    with pytest.raises(InputError, match=message):
        read()


def test_hooks_that_are_not_callable_or_write_into_the_cloud_are_refused() -> None:
    with pytest.raises(TypeError, match="x_mean_fn must be a callable or None, not str"):
        ParticleFilter(Ring(straddling_cloud(n=10)), 10, x_mean_fn="circular")
    with pytest.raises(TypeError, match="residual_x must be a callable or None, not ndarray"):
        ParticleFilter(Ring(straddling_cloud(n=10)), 10, residual_x=np.zeros(2))

    def wraps_in_place(particles, weights):
        particles[:, 0] %= T
        return weights @ particles

    start = straddling_cloud(n=10)
    pf = ParticleFilter(Ring(start), 10, x_mean_fn=wraps_in_place)
    with pytest.raises(ValueError, match="read-only"):
        pf.x
    np.testing.assert_array_equal(pf.particles, start)


def test_a_non_finite_mean_of_states_that_carry_weight_says_so() -> None:
    class Blind(Ring):
        def log_likelihood(self, x, z):
            return np.zeros(len(x))

    start = straddling_cloud(n=10)
    start[3] = np.nan
    pf = ParticleFilter(Blind(start), 10, **HOOKS)
    # the states are named, not the hook that got them (it was blamed for their NaN)
    with pytest.raises(ModelError, match=r"1 particle\(s\) of positive weight hold "
                                         r"non-finite states at step 0 \(first: particle 3, "
                                         r"state \[nan, nan\]\)"):
        pf.x
