# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Interchangeable filters: Kalman, unscented and particle
#
# eigenwalk's `ParticleFilter` has the shape of filterpy's filters: `predict()`,
# `update(z)`, the posterior mean `x` and covariance `P`, the per-step `log_likelihood`.
# So one loop, `eigenwalk.filters.run_filter`, runs filterpy's `KalmanFilter`, its
# `UnscentedKalmanFilter` and eigenwalk's `ParticleFilter` on the same model, and
# `filterpy.common.Saver` records any of them.
#
# On a linear-Gaussian model the Kalman filter is exact, so it is the reference: the
# particle filter's mean, covariance and evidence should agree with it up to Monte Carlo
# error. Set `EIGENWALK_TUTORIAL_SMALL=1` for a quick run.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np
from filterpy.common import Saver
from filterpy.kalman import KalmanFilter, MerweScaledSigmaPoints, UnscentedKalmanFilter
from filterpy.monte_carlo import residual_resample

from eigenwalk.filters import LinearGaussianModel, ParticleFilter, run_filter
from eigenwalk.filters.resampling import residual

SMALL = os.environ.get("EIGENWALK_TUTORIAL_SMALL") == "1"
N_STEPS = 40 if SMALL else 100
N_PARTICLES = 1000 if SMALL else 5000

# %% [markdown]
# ## One model
#
# A target moving in the plane with nearly constant velocity, state
# $x = (p_x, v_x, p_y, v_y)$, observed in position with noise of standard deviation 0.5
# (one time unit per step). `LinearGaussianModel` holds the matrices a `KalmanFilter`
# takes and evaluates the model over a whole particle cloud at once.

# %%
dt = 1.0
block = np.array([[1.0, dt], [0.0, 1.0]])
F = np.kron(np.eye(2), block)
q = 0.05 * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
Q = np.kron(np.eye(2), q)
H = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
R = 0.25 * np.eye(2)
x0 = np.array([0.0, 1.0, 0.0, 0.5])
P0 = np.eye(4)

model = LinearGaussianModel(F=F, Q=Q, H=H, R=R, x0=x0, P0=P0)
truth, zs = model.simulate(N_STEPS, rng=1)
print("states", truth.shape, "observations", zs.shape)

# %% [markdown]
# ## Three filters
#
# filterpy's filters are set up with the same matrices. The unscented filter takes the
# transition and measurement as functions; for a linear model it is exact too.
# The particle filter takes the model object, a number of particles and a seed.

# %%
kf = KalmanFilter(dim_x=4, dim_z=2)
kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = x0.reshape(4, 1), P0.copy(), F, Q, H, R

points = MerweScaledSigmaPoints(4, alpha=0.1, beta=2.0, kappa=-1.0)
ukf = UnscentedKalmanFilter(dim_x=4, dim_z=2, dt=dt, hx=lambda x: H @ x,
                            fx=lambda x, dt: F @ x, points=points)
ukf.x, ukf.P, ukf.Q, ukf.R = x0.copy(), P0.copy(), Q, R

pf = ParticleFilter(model, N_PARTICLES, resample="systematic", ess_threshold=0.5, rng=2)

# %% [markdown]
# ## One loop
#
# `run_filter(f, zs, saver)` calls `f.predict(); f.update(z)` for each observation and
# returns the posterior means `(T, d)` and covariances `(T, d, d)`; filterpy's
# `KalmanFilter` keeps `x` as a column vector, which `run_filter` flattens.
#
# `Saver` deep-copies the filter's `__dict__` at every `save()` and records its
# properties. The particle filter keeps its state in slots, outside `__dict__`, so the
# copy is cheap; `ignore=ParticleFilter.SAVER_IGNORE` (particles, weights, log-weights,
# ancestors and the model) keeps the saver from holding every step's `(N, d)` cloud.

# %%
results = {}
for name, f in [("KalmanFilter", kf), ("UnscentedKalmanFilter", ukf),
                ("ParticleFilter", pf)]:
    ignore = ParticleFilter.SAVER_IGNORE if isinstance(f, ParticleFilter) else ()
    saver = Saver(f, ignore=ignore)
    means, covs = run_filter(f, zs, saver=saver)
    log_evidence = float(np.sum(saver.log_likelihood))
    rmse = float(np.sqrt(np.mean((means[:, [0, 2]] - truth[:, [0, 2]]) ** 2)))
    results[name] = dict(means=means, covs=covs, log_evidence=log_evidence, rmse=rmse)
    print(f"{name:22s} log evidence {log_evidence:9.2f}   position RMSE {rmse:.3f}")

# %% [markdown]
# ## Compared with the exact answer
#
# The particle filter's mean differs from the Kalman filter's by a small fraction of the
# posterior standard deviation, its variances by a few percent, and its evidence
# (the sum of the per-step `log_likelihood`, which `pf.log_evidence` also keeps) by a
# fraction of a nat here (0.3 when this was written), less with more particles: the
# particle filter's estimate of $p(z_{1:T})$ is unbiased, so its logarithm is slightly
# low on average.

# %%
exact = results["KalmanFilter"]
particle = results["ParticleFilter"]
sd = np.sqrt(np.diagonal(exact["covs"], axis1=1, axis2=2))
mean_gap = np.mean(np.abs(particle["means"] - exact["means"]) / sd)
var_ratio = np.diagonal(particle["covs"], axis1=1, axis2=2) / sd**2
print(f"mean difference: {mean_gap:.3f} posterior standard deviations on average")
print(f"variance ratio PF/KF: median {np.median(var_ratio):.3f}")
print(f"log evidence: KF {exact['log_evidence']:.2f}, PF {pf.log_evidence:.2f}")
assert mean_gap < 0.25 and abs(pf.log_evidence - exact["log_evidence"]) < 5

# %%
fig, ax = plt.subplots(1, 2, figsize=(10, 4))
ax[0].plot(truth[:, 0], truth[:, 2], "k-", label="truth")
ax[0].plot(zs[:, 0], zs[:, 1], "k.", alpha=0.3, label="observations")
for name, style in [("KalmanFilter", "b-"), ("UnscentedKalmanFilter", "g--"),
                    ("ParticleFilter", "r:")]:
    ax[0].plot(results[name]["means"][:, 0], results[name]["means"][:, 2], style,
               label=name)
ax[0].set_xlabel("x position")
ax[0].set_ylabel("y position")
ax[0].legend(fontsize=8)
ax[1].plot(sd[:, 0], "b-", label="KF posterior sd of x")
ax[1].plot(np.sqrt(particle["covs"][:, 0, 0]), "r:", label="PF posterior sd of x")
ax[1].set_xlabel("step")
ax[1].set_ylabel("posterior standard deviation of x")
ax[1].legend(fontsize=8)
fig.tight_layout()
fig.savefig("interchangeable_filters.png", dpi=80)

# %% [markdown]
# ## Choosing a resampler
#
# `ParticleFilter(resample=...)` takes "systematic" (the default: lowest variance, one
# uniform draw), "stratified", "residual" or "multinomial", each `f(weights, rng)` drawing
# from the filter's own generator, or any filterpy-style `f(weights) -> indexes`.
# filterpy's `residual_resample` is biased (rlabbe/filterpy issue 290): it takes the
# residuals as `w - floor(N w)` instead of `N w - floor(N w)`, so the particles of small
# weight are never drawn. Counting the copies over many draws shows it.

# %%
weights = np.array([0.5, 0.3, 0.15, 0.05])
draws = 500 if SMALL else 5000
rng = np.random.default_rng(3)
np.random.seed(3)  # filterpy's resamplers use numpy's global random state
ours = np.mean([np.bincount(residual(weights, rng), minlength=4) for _ in range(draws)],
               axis=0) / len(weights)
theirs = np.mean([np.bincount(residual_resample(weights), minlength=4)
                  for _ in range(draws)], axis=0) / len(weights)
print("weights                ", weights)
print("eigenwalk residual     ", ours.round(3))
print("filterpy residual      ", theirs.round(3))

# %% [markdown]
# The evidence estimate is a random variable; its spread over seeds is one way to compare
# resamplers on a model (smaller is better). The evidence itself is unbiased under every
# scheme here, not its logarithm: the log of an estimate that varies more is lower on
# average (by about half its variance), so a scheme that varies more tends to a lower
# mean log evidence (multinomial, the widest, is lowest here; over a few seeds the
# others' means lie within their Monte Carlo error of each other).

# %%
seeds = range(3 if SMALL else 10)
for scheme in ["systematic", "stratified", "residual", "multinomial"]:
    values = []
    for seed in seeds:
        f = ParticleFilter(model, N_PARTICLES // 2, resample=scheme, rng=seed)
        f.batch_filter(zs[:20])
        values.append(f.log_evidence)
    print(f"{scheme:12s} log evidence over 20 steps: mean {np.mean(values):8.3f}, "
          f"sd {np.std(values):.3f}")
