"""Posterior checks on a linear-Gaussian model, against closed forms and a Kalman filter.

Reference. The check samples the exact filtering density at step K *given the particle
filter's cloud at K-1*, sum_j w_j N(x; F x_j, Q) N(z; H x, R). For a linear-Gaussian
model that is a Gaussian mixture whose moments have a closed form (one Kalman update
per ancestor j, weights w_j N(z; H F x_j, H Q H' + R)), so the MCMC moments are compared
with it directly. The Kalman filter run from the cloud's Gaussian moments (filterpy's
KalmanFilter with x, P = the cloud's weighted mean and covariance) is the second
reference: it is the exact posterior if the cloud were Gaussian, and it differs from the
mixture only by the cloud's non-Gaussianity (measured below; far smaller than the Monte
Carlo error here). Tolerances are 4 Monte Carlo standard errors of the MCMC side with the
effective sample size from emcee's autocorrelation time.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from filterpy.kalman import KalmanFilter

from eigenwalk.diagnostics import posterior_check, weighted_mean_std
from eigenwalk.filters import LinearGaussianModel, ParticleFilter

F = np.array([[1.0, 0.5], [0.0, 0.9]])
Q = np.diag([0.05, 0.1])
H = np.array([[1.0, 0.0]])


def make_model(r: float) -> LinearGaussianModel:
    return LinearGaussianModel(F=F, Q=Q, H=H, R=[[r]], x0=[0.0, 0.0], P0=np.eye(2))


def run_to_step(model, n_particles, zs, seed, filter_model=None):
    """Particle filter over zs; returns the clouds after the last two updates."""
    pf = ParticleFilter(filter_model or model, n_particles, rng=seed)
    for z in zs[:-1]:
        pf.predict()
        pf.update(z)
    prev = pf.particles.copy(), pf.weights.copy()
    pf.predict()
    pf.update(zs[-1])
    return prev, (pf.particles.copy(), pf.weights.copy())


def mixture_moments(prev, weights, z, r):
    """Exact mean and covariance of sum_j w_j N(x; F x_j, Q) N(z; H x, R), normalised."""
    S = H @ Q @ H.T + r
    K = Q @ H.T / S
    predicted = prev @ F.T
    innovation = z - predicted @ H.T
    log_w = np.log(weights) - 0.5 * innovation[:, 0] ** 2 / S[0, 0]
    w = np.exp(log_w - log_w.max())
    w /= w.sum()
    means = predicted + innovation @ K.T
    mean = w @ means
    spread = means - mean
    cov = (np.eye(2) - K @ H) @ Q + (spread.T * w) @ spread
    return mean, cov


def kalman_from_cloud_moments(prev, weights, z, r):
    mean, _ = weighted_mean_std(prev, weights)
    centred = prev - mean
    kf = KalmanFilter(dim_x=2, dim_z=1)
    kf.x, kf.P = mean.reshape(2, 1), (centred.T * weights) @ centred
    kf.F, kf.Q, kf.H, kf.R = F, Q, H, np.array([[r]])
    kf.predict()
    kf.update(np.asarray(z).reshape(1, 1))
    return kf.x.ravel(), kf.P


@pytest.fixture(scope="module")
def healthy():
    r = 0.1
    model = make_model(r)
    _, zs = model.simulate(3, rng=20)
    prev, cur = run_to_step(model, 5000, zs, seed=21)
    check = posterior_check(model, *prev, zs[-1], *cur, n_steps=1000, rng=22)
    return check, prev, zs[-1], r


def test_mcmc_moments_match_the_exact_one_step_posterior(healthy):
    check, (prev, prev_w), z, r = healthy
    mean, cov = mixture_moments(prev, prev_w, z, r)
    sd = np.sqrt(np.diag(cov))
    ess = check.mcmc_ess.min()
    assert ess > 500, check.summary()
    # Means: 4 standard errors sd / sqrt(ESS).
    np.testing.assert_array_less(np.abs(check.mcmc_mean - mean), 4 * sd / np.sqrt(ess))
    # Covariance entries: SE of a sample covariance, sqrt((s_ii s_jj + s_ij^2) / ESS).
    sample_cov = np.cov(check.mcmc_samples.T)
    se = np.sqrt((np.outer(np.diag(cov), np.diag(cov)) + cov ** 2) / ess)
    np.testing.assert_array_less(np.abs(sample_cov - cov), 4 * se)


def test_mcmc_moments_match_the_kalman_filter_from_the_cloud_moments(healthy):
    check, (prev, prev_w), z, r = healthy
    kf_mean, kf_cov = kalman_from_cloud_moments(prev, prev_w, z, r)
    mix_mean, mix_cov = mixture_moments(prev, prev_w, z, r)
    sd = np.sqrt(np.diag(kf_cov))
    ess = check.mcmc_ess.min()
    # The two references differ by the cloud's non-Gaussianity only: < 0.5 SE here.
    np.testing.assert_array_less(np.abs(kf_mean - mix_mean), 0.5 * sd / np.sqrt(ess))
    np.testing.assert_array_less(np.abs(check.mcmc_mean - kf_mean), 4 * sd / np.sqrt(ess))
    sample_cov = np.cov(check.mcmc_samples.T)
    se = np.sqrt((np.outer(np.diag(kf_cov), np.diag(kf_cov)) + kf_cov ** 2) / ess)
    np.testing.assert_array_less(np.abs(sample_cov - kf_cov), 4 * se)


def test_healthy_filter_agrees(healthy):
    check = healthy[0]
    assert check.agrees, check.summary()
    assert check.disagreeing_dims == ()
    assert 0.2 < check.acceptance_fraction.mean() < 0.9
    assert check.pf_ess > 500


def test_collapsed_filter_on_a_peaked_likelihood_disagrees():
    """N = 20 particles, observation noise sd 0.01 against a predictive sd ~ 0.5."""
    r = 1e-4
    model = make_model(r)
    verdicts, flagged = [], []
    for seed in range(8):
        _, zs = model.simulate(3, rng=100 + seed)
        prev, cur = run_to_step(model, 20, zs, seed=200 + seed)
        check = posterior_check(model, *prev, zs[-1], *cur, n_steps=400, rng=300 + seed)
        verdicts.append(check.agrees)
        flagged.append(check.disagreeing_dims)
        # A failing check says why: named dimensions, or a degenerate cloud.
        assert check.agrees or check.disagreeing_dims or check.pf_degenerate
    assert sum(verdicts) <= 1, verdicts
    # Most checks name the dimensions they find wrong (26 of 30 seeds in a longer run).
    assert sum(bool(dims) for dims in flagged) >= 5, flagged


def test_filter_with_a_mis_scaled_likelihood_disagrees():
    """The filter uses R 6 times too large (its log-likelihood scaled by 1/6)."""
    r = 0.05
    model = make_model(r)
    wrong = make_model(6 * r)
    verdicts, flagged = [], []
    for seed in range(5):
        _, zs = model.simulate(3, rng=400 + seed)
        prev, cur = run_to_step(model, 1000, zs, seed=500 + seed, filter_model=wrong)
        check = posterior_check(model, *prev, zs[-1], *cur, n_steps=500, rng=600 + seed)
        verdicts.append(check.agrees)
        flagged.append(check.disagreeing_dims)
    assert sum(verdicts) <= 1, verdicts
    assert sum("x0" in dims for dims in flagged) >= 4, flagged


def test_fixed_other_dims_samples_the_conditional():
    """fix_other_dims: x1 held at the filter's mean, the MCMC samples p(x0 | x1, z) exactly."""
    r = 0.1
    model = make_model(r)
    _, zs = model.simulate(2, rng=30)
    (prev, prev_w), (cur, cur_w) = run_to_step(model, 500, zs, seed=31)
    check = posterior_check(model, prev, prev_w, zs[-1], cur, cur_w, n_steps=1000, rng=32,
                            dims=[0], fix_other_dims=True)
    assert check.info["sampled_dims"] == [0]
    c = weighted_mean_std(cur, cur_w)[0][1]
    predicted = prev @ F.T
    q0, q1 = Q[0, 0], Q[1, 1]
    log_w = (np.log(prev_w) - 0.5 * (c - predicted[:, 1]) ** 2 / q1
             - 0.5 * (zs[-1][0] - predicted[:, 0]) ** 2 / (q0 + r))
    w = np.exp(log_w - log_w.max())
    w /= w.sum()
    means = predicted[:, 0] + q0 / (q0 + r) * (zs[-1][0] - predicted[:, 0])
    mean = w @ means
    sd = np.sqrt(q0 * r / (q0 + r) + w @ (means - mean) ** 2)
    ess = check.mcmc_ess[0]
    assert abs(check.mcmc_mean[0] - mean) < 4 * sd / np.sqrt(ess)
    assert abs(check.mcmc_std[0] / sd - 1) < 4 / np.sqrt(2 * ess)


def test_bimodal_growth_model_against_quadrature():
    """The univariate growth model (time-dependent transition, ``t=``; z = x^2/20 gives
    two modes): MCMC moments against numerical integration of the exact target on a grid."""
    from eigenwalk.filters import UnivariateGrowthModel

    model = UnivariateGrowthModel()
    _, zs = model.simulate(4, rng=50)
    pf = ParticleFilter(model, 2000, rng=51)
    for t, z in enumerate(zs[:-1], start=1):
        pf.predict()
        pf.update(z)
    prev, prev_w = pf.particles.copy(), pf.weights.copy()
    pf.predict()
    pf.update(zs[-1])
    t = len(zs)
    check = posterior_check(model, prev, prev_w, zs[-1], pf.particles, pf.weights,
                            n_steps=1000, rng=52, t=t)
    grid = np.linspace(-40, 40, 8001)
    drift = model.drift(prev[:, 0], t)
    log_prior = np.logaddexp.reduce(
        np.log(prev_w)[None, :] - 0.5 * ((grid[:, None] - drift[None, :]) / model.sigma_v) ** 2,
        axis=1)
    log_post = log_prior - 0.5 * ((zs[-1][0] - grid ** 2 / 20) / model.sigma_w) ** 2
    density = np.exp(log_post - log_post.max())
    density /= density.sum()
    mean = density @ grid
    sd = np.sqrt(density @ (grid - mean) ** 2)
    ess = check.mcmc_ess[0]
    assert abs(check.mcmc_mean[0] - mean) < 4 * sd / np.sqrt(ess), (mean, check.summary())
    assert abs(check.mcmc_std[0] / sd - 1) < 0.1, (sd, check.summary())
    # Both modes are there, in the right proportion (binomial error with the chain's ESS).
    p_negative = density[grid < 0].sum()
    assert 0.2 < p_negative < 0.8
    fraction = np.mean(check.mcmc_samples[:, 0] < 0)
    assert abs(fraction - p_negative) < 4 * np.sqrt(p_negative * (1 - p_negative) / ess)


def test_a_subset_previous_cloud_adds_its_noise_to_the_bound():
    """A healthy filter (N = 3000, r = 0.01) whose cloud at K-1 is checked through a random
    subset of 20 particles: the target is then another one than the filter sampled, by
    the subset's noise. Without that noise in the bound these seeds disagreed (9 of 40
    seeds in all); with it, none of them (1 of 40 in all)."""
    model = make_model(0.01)
    for seed in (0, 2, 13, 31, 39):
        _, zs = model.simulate(5, rng=1000 + seed)
        (prev, prev_w), (cur, cur_w) = run_to_step(model, 3000, zs, seed=2000 + seed)
        pick = np.random.default_rng(seed)
        i = np.sort(pick.choice(3000, 20, replace=False))
        j = np.sort(pick.choice(3000, 1000, replace=False))
        args = (model, prev[i], prev_w[i] / prev_w[i].sum(), zs[-1], cur[j],
                cur_w[j] / cur_w[j].sum())
        with pytest.warns(RuntimeWarning, match="previous cloud is a subset"):
            subset = posterior_check(*args, n_steps=1000, rng=seed, quiet=True,
                                     prev_subset=True)
        # the same chain judged without the subset's noise (its run is the same but for
        # prev_ess, which enters the bound only)
        plain = dataclasses.replace(subset, prev_ess=None)
        assert not plain.agrees, plain.summary()
        assert 1 < subset.prev_ess <= 20 and subset.info["prev_subset"]
        assert subset.agrees, subset.summary()
