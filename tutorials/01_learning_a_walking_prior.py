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
# # Learning a walking prior from motion capture
#
# This tutorial learns a statistical model of the human walking cycle from motion
# capture, stage by stage as in section 3 of Ormoneit et al.: the period of each walk,
# the alignment of all walks to one phase, and a functional PCA of the cycles that fills
# in missing values. It ends with the one-call version, `eigenwalk.learn_prior`, and a
# saved `CyclicPrior`.
#
# The walks are the CMU training subjects when the CMU data is found (set `EIGENWALK_CMU`
# to its folder), else synthetic walks from `eigenwalk.datasets`
# (`EIGENWALK_TUTORIAL_SYNTHETIC=1` forces them). Set `EIGENWALK_TUTORIAL_SMALL=1` for a
# quick run on a few walks.

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import eigenwalk
from eigenwalk import CyclicPrior
from eigenwalk.datasets import CMU_TRAINING_SUBJECTS, find_cmu, synthetic_walks
from eigenwalk.io import read_cmu_walks
from eigenwalk.learn import FunctionalPCA, align, estimate_period, fill_missing, fit_model
from eigenwalk.learn.plots import write_plots

SMALL = os.environ.get("EIGENWALK_TUTORIAL_SMALL") == "1"
# Subjects a prior may be fitted on (the evaluation subjects, CMU_EVALUATION_SUBJECTS,
# are held out for measuring only); the small run takes four of them.
TRAINING = ("02", "05", "06", "10") if SMALL else CMU_TRAINING_SUBJECTS

folder = None if os.environ.get("EIGENWALK_TUTORIAL_SYNTHETIC") == "1" else find_cmu()
if folder is not None:
    walks = read_cmu_walks(folder, subjects=TRAINING, quiet=True)
    source = f"CMU subjects {', '.join(TRAINING)}"
    N_COMPONENTS = 5
else:
    walks = synthetic_walks(3 if SMALL else 5, 2 if SMALL else 4, rng=0, include_root=False)
    source = "synthetic walks"
    # A few synthetic subjects vary in fewer ways than real people: more components
    # would fit noise (and make the imputation converge slowly).
    N_COMPONENTS = 3
print(f"{len(walks)} walks from {source}; {walks[0].n_angles} angles, "
      f"{walks[0].fps:g} fps, {min(w.n_frames for w in walks)}-"
      f"{max(w.n_frames for w in walks)} frames")

# %% [markdown]
# ## 1. The period of each walk (the paper's Figure 2)
#
# For each candidate period $p$ the walk is folded onto the phases $t \bmod p$; the ratio
# of the folded mean cycle's power (signal) to the variance left around it (noise),
# summed over angles, peaks at the period. A multiple of the period scores about as
# well; the estimate does not return one (except, rarely, in long recordings of a period
# that is not a whole number of frames: see the user guide). Only candidates with two full
# cycles in the walk are tried.

# %%
estimates = [estimate_period(w) for w in walks]
periods = [e.period for e in estimates]
print("periods (frames):", periods)

fig, ax = plt.subplots(1, 2, figsize=(11, 3.5))
first = estimates[0]
for a in range(first.snr_per_angle.shape[1]):
    ax[0].plot(first.periods, first.snr_per_angle[:, a], lw=0.8)
ax[0].set_title(f"walk {walks[0].subject}_{walks[0].trial}: each angle")
for e, w in list(zip(estimates, walks))[:6]:
    ax[1].plot(e.periods, e.snr, lw=1, label=f"{w.subject}_{w.trial}: {e.period}")
ax[1].set_title("summed over angles")
ax[1].legend(fontsize=7)
for a_ in ax:
    a_.set_xlabel("candidate period (frames)")
    a_.set_ylabel("signal / noise")
fig.tight_layout()
fig.savefig("period.png", dpi=80)

# %% [markdown]
# ## 2. Aligning the walks (Figure 4)
#
# Each walk starts at an arbitrary point of its gait. `align` alternates between fitting
# a periodic cubic spline per angle to all walks and choosing, for each walk, the offset
# that best fits that reference. The error can only go down; the first walk's offset is
# held at 0 to fix the phase origin.

# %%
alignment = align(walks, periods)
print(f"offsets: {alignment.offsets.tolist()}")
print(f"{alignment.n_iter} iterations, converged: {alignment.converged}, error "
      f"{alignment.errors[0]:.1f} -> {alignment.errors[-1]:.1f} rad^2")
assert np.all(np.diff(alignment.errors) <= 1e-9 * alignment.errors[0])

names = walks[0].names
fig, axes = plt.subplots(1, 2, figsize=(11, 3.5), sharey=True)
column = names.index("lfemur.rx")
for i, w in enumerate(walks):
    t = np.arange(w.n_frames)
    axes[0].plot(t / periods[i], np.degrees(w.angles[:, column]), lw=0.6)
    axes[1].plot(alignment.phases(i, w.n_frames), np.degrees(w.angles[:, column]), ".",
                 ms=1)
grid = np.linspace(0, 1, 200)
axes[1].plot(grid, np.degrees(alignment.reference(grid)[:, column]), "k-", lw=2,
             label="periodic reference")
axes[1].legend(fontsize=8)
axes[0].set_xlabel("frames / period (unaligned)")
axes[1].set_xlabel("aligned phase")
axes[0].set_ylabel("lfemur.rx (degrees)")
fig.tight_layout()
fig.savefig("alignment.png", dpi=80)

# %% [markdown]
# ## 3. Functional PCA (Figure 5)
#
# The aligned walks are cut into cycles, each resampled at 100 phases; the cycles form the
# rows of a design matrix. An iterative SVD, with each angle's curve truncated to its 20
# lowest Fourier frequencies, gives the mean cycle and the eigencurves and fills in what
# is missing. The Fourier step keeps the eigencurves smooth and periodic.

# %%
fpca = FunctionalPCA(n_components=N_COMPONENTS).fit(walks, periods, alignment.offsets)
print(f"{fpca.X_.shape[0]} cycles, {fpca.n_iter_} iterations; explained variance "
      f"{np.round(fpca.explained_variance_ratio_, 3).tolist()}")

spread = fpca.scores_.std(axis=0)
phase = np.arange(fpca.mean_.shape[0]) / fpca.mean_.shape[0]
shown = ["lfemur.rx", "ltibia.rx", "lhumerus.rx", "rfemur.rx"]
fig, axes = plt.subplots(len(shown), 3, figsize=(11, 8), sharex=True)
for row, name in enumerate(shown):
    a = fpca.names_.index(name)
    for k in range(3):
        ax = axes[row, k]
        delta = 2 * spread[k] * fpca.components_[k, :, a]
        ax.plot(phase, np.degrees(fpca.mean_[:, a]), "k-", label="mean")
        ax.plot(phase, np.degrees(fpca.mean_[:, a] + delta), "r--", lw=1, label="mean + 2 sd")
        ax.plot(phase, np.degrees(fpca.mean_[:, a] - delta), "b--", lw=1, label="mean - 2 sd")
        if row == 0:
            ax.set_title(f"component {k + 1}: mean +- 2 sd")
        if k == 0:
            ax.set_ylabel(f"{name} (deg)")
for ax in axes[-1]:
    ax.set_xlabel("phase")
axes[0, 0].legend(fontsize=7)
fig.tight_layout()
fig.savefig("components.png", dpi=70)

# %% [markdown]
# The eigencurves are periodic: the first and last samples of each cycle join smoothly.

# %%
wrap_jump = np.abs(fpca.components_[:, 0] - fpca.components_[:, -1]).max()
step = np.abs(np.diff(fpca.components_, axis=1)).max()
print(f"largest jump across the wrap {wrap_jump:.4f}, largest step inside a cycle "
      f"{step:.4f}")

# %% [markdown]
# ## 4. Missing data
#
# Motion capture loses markers. To see how the functional PCA fills them, knock out runs
# of 10-60 frames of a few angles (as an occluded marker would) and compare the filled
# values with the truth and with linear interpolation across each gap.

# %%
rng = np.random.default_rng(1)
damaged, holes = [], []
for w in walks:
    angles = w.angles.copy()
    hole = np.zeros(angles.shape, dtype=bool)
    for _ in range(3):
        a = rng.integers(angles.shape[1])
        start = rng.integers(20, w.n_frames - 80)
        hole[start:start + rng.integers(10, 61), a] = True
    hole &= np.isfinite(angles)  # score only values that were observed
    angles[hole] = np.nan
    damaged.append(w.with_angles(angles))
    holes.append(hole)

filled = fill_missing(damaged, n_components=N_COMPONENTS, quiet=True)


def linear_fill(seq):
    out = seq.angles.copy()
    t = np.arange(seq.n_frames)
    for a in range(out.shape[1]):
        seen = np.isfinite(out[:, a])
        out[~seen, a] = np.interp(t[~seen], t[seen], out[seen, a])
    return out


errors = {"fill_missing": [], "linear interpolation": []}
for w, d, f, hole in zip(walks, damaged, filled, holes):
    errors["fill_missing"].append((f.angles - w.angles)[hole])
    errors["linear interpolation"].append((linear_fill(d) - w.angles)[hole])
for method, values in errors.items():
    rms = np.degrees(np.sqrt(np.mean(np.concatenate(values) ** 2)))
    print(f"{method:22s} RMS error on the knocked-out values: {rms:.2f} degrees")

# %% [markdown]
# With all the training walks the filled values are about three and a half times closer
# to the truth than linear interpolation (2.7 against 9.7 degrees when this was written).
# With the
# few walks of the small run the model has little to learn from and the two are close:
# the functional PCA borrows strength from the other cycles, so it needs many of them.

# %% [markdown]
# ## 5. All in one call, saved
#
# `eigenwalk.learn_prior` chains the three stages and returns a `CyclicPrior`, with a
# report of every stage in its metadata. It is saved as a plain `.npz` with a JSON
# header (see the prior format page of the docs) and loaded without pickle.

# %%
prior = eigenwalk.learn_prior(walks, n_components=N_COMPONENTS, quiet=True)
print(prior)
report = prior.report  # also in prior.metadata["report"], saved with the prior
print("first walk:", {k: report["sequences"][0][k] for k in ("period", "offset")})
prior.save("walking_prior.npz")
loaded = CyclicPrior.load("walking_prior.npz")
assert np.array_equal(loaded.components, prior.components)

# %% [markdown]
# A prior generates walking: draw coefficients from it and evaluate whole cycles, or
# angles at any continuous phase (in prior samples, `[0, T)`, wrapping around).

# %%
phases, coeffs = prior.sample(5, rng=2)
cycles = prior.cycle(coeffs)                        # (5, T, m)
knee = prior.names.index("ltibia.rx")
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(np.arange(prior.n_samples) / prior.n_samples, np.degrees(cycles[:, :, knee]).T)
ax.plot(np.arange(prior.n_samples) / prior.n_samples, np.degrees(prior.mean[:, knee]), "k-",
        lw=2)
ax.set_xlabel("phase")
ax.set_ylabel("ltibia.rx (degrees)")
ax.set_title("five knee cycles drawn from the prior")
fig.tight_layout()
fig.savefig("samples.png", dpi=80)
print("angles at 3 phases:", prior.angles(np.array([0.0, 25.5, 99.9]),
                                           np.zeros((3, prior.n_components))).shape)

# %% [markdown]
# ## 6. The standard figures in one call
#
# `eigenwalk.learn.fit_model` runs the three stages and keeps everything they found (the
# period estimates, the alignment and the functional PCA); `eigenwalk.learn.plots`
# draws the paper-style figures from it, the same ones `eigenwalk learn --plots DIR`
# writes.

# %%
model = fit_model(walks, n_components=N_COMPONENTS, quiet=True)
for path in write_plots(model, prior, "learn_plots"):
    print(path)
