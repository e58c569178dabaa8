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
# # Checking a posterior with emcee
#
# A particle filter can be wrong without raising anything: too few particles, a cloud
# that collapsed, a likelihood scaled by the wrong factor.
# `eigenwalk.diagnostics.posterior_check` tests one frame offline. Given the filter's
# weighted cloud at frame $t-1$, one step of the filter targets, at frame $t$,
#
# $$\pi(x) \propto p(z_t \mid x) \sum_j w_j\, p(x \mid x_j),$$
#
# which emcee's ensemble sampler can draw from as long as the model can evaluate its
# transition density (`transition_log_density`). The check compares that sample with the
# filter's own cloud at frame $t$: standardized mean differences, ratios of standard
# deviations and weighted Kolmogorov-Smirnov statistics per dimension, and a verdict,
# `agrees`.
#
# $\pi$ is the filtering density $p(x_t \mid z_{1..t})$ only as far as the cloud at
# $t-1$ is right: the check tests the filter's last step, and an error made before
# $t-1$ is in that cloud, hence in $\pi$, where it agrees with itself. The Kalman
# filter below is the end-to-end reference.
#
# Here a healthy filter and two broken ones run on the same linear-Gaussian model, where
# the Kalman filter also gives the exact answer. Set `EIGENWALK_TUTORIAL_SMALL=1` for a
# quick run.

# %%
import os

import numpy as np
from filterpy.kalman import KalmanFilter

from eigenwalk.diagnostics import posterior_check, plot_check
from eigenwalk.filters import LinearGaussianModel, ParticleFilter

SMALL = os.environ.get("EIGENWALK_TUTORIAL_SMALL") == "1"
N_HEALTHY = 2000 if SMALL else 5000
MCMC_STEPS = 400 if SMALL else 2000
CHECKED_FRAME = 15

# %% [markdown]
# ## The model
#
# A 1-D constant-velocity target (position and velocity) observed in position with a
# small noise (standard deviation 0.2), so the likelihood is peaked compared with the
# prediction: the situation in which too few particles fail.

# %%
F = np.array([[1.0, 1.0], [0.0, 1.0]])
Q = 0.1 * np.array([[1 / 3, 1 / 2], [1 / 2, 1.0]])
H = np.array([[1.0, 0.0]])
R = np.array([[0.04]])
x0, P0 = np.array([0.0, 1.0]), np.eye(2)
model = LinearGaussianModel(F=F, Q=Q, H=H, R=R, x0=x0, P0=P0)
truth, zs = model.simulate(CHECKED_FRAME + 1, rng=4)

kf = KalmanFilter(dim_x=2, dim_z=1)
kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = x0.reshape(2, 1), P0.copy(), F, Q, H, R
for z in zs:
    kf.predict()
    kf.update(z)
print("exact posterior mean", kf.x.ravel().round(3),
      "sd", np.sqrt(np.diag(kf.P)).round(3))


# %% [markdown]
# ## Running a filter up to the checked frame
#
# The check needs the filter's cloud after the update at frame $t-1$ and after the
# update at frame $t$. A broken filter of the second kind uses a likelihood tempered by a
# wrong factor (as if the image noise had been over-estimated), which the check, given the
# true model, must notice.

# %%
class TemperedModel(LinearGaussianModel):
    """The same model with its log-likelihood multiplied by a wrong factor."""

    factor = 0.2

    def log_likelihood(self, x, z):
        return self.factor * super().log_likelihood(x, z)


def run_until(filter_model, n_particles, seed):
    pf = ParticleFilter(filter_model, n_particles, rng=seed)
    for z in zs[:CHECKED_FRAME]:
        pf.predict()
        pf.update(z)
    previous = (pf.particles.copy(), pf.weights.copy())
    pf.predict()
    pf.update(zs[CHECKED_FRAME])
    return previous, (pf.particles.copy(), pf.weights.copy())


filters = {
    f"healthy (N = {N_HEALTHY})": run_until(model, N_HEALTHY, seed=5),
    "too few particles (N = 20)": run_until(model, 20, seed=5),
    "mis-scaled likelihood": run_until(
        TemperedModel(F=F, Q=Q, H=H, R=R, x0=x0, P0=P0), N_HEALTHY, seed=5),
}

# %% [markdown]
# ## The checks
#
# Each check gets the true `model`, whatever the filter used. The walkers start from
# an importance-sampling step of the check's own (the cloud at frame $t-1$ pushed
# through `model.transition`, each draw weighted by its likelihood), not from the cloud
# under test: walkers started there could keep its mistakes (a wrong split between two
# modes that no walker crosses). The split R-hat over walkers,
# `check.rhat`, says whether they have mixed with each other; above 1.1,
# `walkers_mixed` is False and `check.untrusted_reasons()` says so.

# %%
checks = {}
for name, ((prev, prev_w), (parts, w)) in filters.items():
    check = posterior_check(model, prev, prev_w, zs[CHECKED_FRAME], parts, w,
                            n_steps=MCMC_STEPS, rng=6, names=["position", "velocity"],
                            quiet=True)
    checks[name] = check
    print(f"{name:28s} agrees: {check.agrees}")
    print(f"{'':28s} MCMC mean {check.mcmc_mean.round(3)}  PF mean {check.pf_mean.round(3)}")
    print(f"{'':28s} MCMC sd   {check.mcmc_std.round(3)}  PF sd   {check.pf_std.round(3)}")
    for dim, reasons in check.disagreements.items():
        print(f"{'':28s} {dim}: {'; '.join(reasons)}")
    if check.pf_degenerate:
        print(f"{'':28s} cloud degenerate: ESS {check.pf_ess:.1f}")

# %% [markdown]
# The healthy filter agrees, and the MCMC sample matches the Kalman filter's exact
# posterior. The filter with 20 particles has a cloud of a handful of distinct states
# and its moments are off; the tempered one is about twice too wide. Both are caught,
# and the report names the dimensions and the bounds they break.

# %%
healthy = checks[f"healthy (N = {N_HEALTHY})"]
# What the text above says, checked: the healthy filter agrees, the broken ones do not.
assert healthy.agrees and not any(c.agrees for c in checks.values() if c is not healthy)
print("Kalman mean", kf.x.ravel().round(3), " MCMC mean", healthy.mcmc_mean.round(3))
print("Kalman sd  ", np.sqrt(np.diag(kf.P)).round(3), " MCMC sd  ", healthy.mcmc_std.round(3))
print("autocorrelation time", healthy.autocorr_time.round(1),
      "split R-hat", healthy.rhat.round(3),
      "acceptance", healthy.acceptance_fraction.mean().round(2),
      "chain too short:", healthy.chain_too_short, "walkers mixed:", healthy.walkers_mixed)

# %% [markdown]
# ## The figure
#
# `plot_check` draws each dimension's marginal from both sides and the pairs below the
# diagonal; `check.to_dict()` gives the same numbers for a JSON report.

# %%
for index, (name, check) in enumerate(checks.items()):
    plot_check(check, f"posterior_check_{index}.png", dpi=70)
print(sorted(checks[f"healthy (N = {N_HEALTHY})"].to_dict())[:8])
