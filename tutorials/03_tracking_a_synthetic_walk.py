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
# # Tracking a synthetic walking video
#
# To measure a tracker honestly we need video whose true pose is known. This tutorial
# renders a walk by a person the prior has never seen into a grey video of textured
# cylinders over a cluttered background, tracks it with `CyclicTracker` (the learned
# prior, the limb-mixture likelihood and the particle filter), evaluates the result
# against the ground truth, compares it with the random-walk baseline and draws the
# tracked limbs over the video.
#
# With the CMU data the prior is learned from the training subjects and the rendered
# walk is a trial of an evaluation subject (35); without it both come from synthetic
# walks of different subjects (`EIGENWALK_TUTORIAL_SYNTHETIC=1` forces them). Set
# `EIGENWALK_TUTORIAL_SMALL=1` for a quick run (12 frames at 320x240, 200 particles: a few
# seconds). The full settings (100 frames at 640x480, 1000 particles, three trackers)
# take under a minute on two cores; seeded as below, they give a mean 3D marker error of
# 105 mm with the paper's likelihood, 70 mm anchored and 954 mm for the random-walk
# baseline (other seeds differ by tens of millimetres: see the user guide's tracking
# page).
# With a static camera, the trackers' `background="median"` option adds a term that scores
# samples against the scene without the person (the per-pixel median of the frames); it
# helps the paper's likelihood and the baseline most (see the user guide's tracking page).

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import eigenwalk
from eigenwalk.body import Body
from eigenwalk.datasets import CMU_TRAINING_SUBJECTS, find_cmu, synthetic_walks
from eigenwalk.evaluate import evaluate
from eigenwalk.io import read_amc, read_cmu_walks
from eigenwalk.render import camera_for_walk, render_walk, write_video
from eigenwalk.tracking import CyclicTracker, LikelihoodParams, RandomWalkTracker
from eigenwalk.tracking.overlay import draw_overlay

SMALL = os.environ.get("EIGENWALK_TUTORIAL_SMALL") == "1"
N_FRAMES = 12 if SMALL else 100
SIZE = (320, 240) if SMALL else (640, 480)
N_PARTICLES = 200 if SMALL else 1000
STEP = 4  # render every 4th mocap frame: 120 fps motion capture -> 30 fps video

# %% [markdown]
# ## A prior and a held-out walk

# %%
folder = None if os.environ.get("EIGENWALK_TUTORIAL_SYNTHETIC") == "1" else find_cmu()
if folder is not None:
    training = ("02", "05", "06", "10") if SMALL else CMU_TRAINING_SUBJECTS
    prior = eigenwalk.learn_prior(read_cmu_walks(folder, subjects=training, columns=None,
                                                 quiet=True), quiet=True)
    walk = read_amc(folder / "35" / "35_05.amc")          # evaluation subject 35
    body = Body.from_asf(folder / "35" / "35.asf")
else:
    # Few synthetic subjects vary in few ways: three components are enough.
    prior = eigenwalk.learn_prior(synthetic_walks(4, 2, rng=0), n_components=3, quiet=True)
    # A new subject, without sensor noise or occlusions: the walk is the ground truth.
    walk = synthetic_walks(1, 1, rng=99, n_frames=N_FRAMES * STEP + 10, noise_std=0.0,
                           missing_fraction=0.0)[0]
    body = Body.default()
print(prior)
print(f"walk to track: {walk.describe()}, {walk.n_frames} frames at {walk.fps:g} fps")

# %% [markdown]
# ## Rendering it, with the ground truth
#
# `camera_for_walk` places a fixed camera that sees the whole path from the side;
# `render_walk` returns the frames `(T, H, W)` and the true state and markers of every
# frame.

# %%
n_frames = min(N_FRAMES, (walk.n_frames - 1) // STEP + 1)
root = walk.select(["root.tx", "root.ty", "root.tz"]).angles[::STEP][:n_frames]
camera = camera_for_walk(root, size=SIZE)
rendering = render_walk(walk, body, camera, rng=1, frames=n_frames, step=STEP, quiet=True)
truth = rendering.truth
print(f"{rendering.frames.shape} frames at {rendering.fps:g} fps")
plt.imsave("frame0.png", rendering.frames[0], cmap="gray")

# %% [markdown]
# ## Tracking
#
# The tracker starts from a pose at frame 0: here the true one with a little noise (as
# the paper starts from a Gaussian around a given state; a user would click or estimate
# it). `initial_state` finds the phase and coefficients of the prior that best explain
# those angles. The video is 30 frames/s and the prior was learned at 120, so the
# tracker is told the video's rate.

# %%
noise = np.random.default_rng(3)
start_pose = (truth.angles[0] + noise.normal(0, 0.03, 19),       # radians
              truth.translation[0] + noise.normal(0, 0.02, 3),   # metres
              truth.rotation[0] + noise.normal(0, 0.02, 3))      # radians

tracker = CyclicTracker(prior, body, camera, n_particles=N_PARTICLES, fps=rendering.fps,
                        rng=2)
result = tracker.track(rendering.frames, tracker.initial_state(*start_pose), quiet=True)
print(f"{result.n_frames} frames at {result.frames_per_second:.2f} frames/s, "
      f"mean ESS {result.ess[1:].mean():.0f} of {N_PARTICLES}")

# %% [markdown]
# ## Evaluation
#
# The mean 3D error of the 15 virtual markers (in millimetres, HumanEva style), the 2D
# error of their projections in pixels and the joint-angle RMS error in degrees.

# %%
def errors_of(track):
    return evaluate(track.markers, truth.markers, angles=track.angles,
                    true_angles=truth.angles, markers_2d=camera.project(track.markers),
                    true_markers_2d=truth.markers_2d)


cyclic = errors_of(result)
print(f"mean 3D marker error {cyclic.mean_marker_mm:.0f} mm, 2D "
      f"{np.nanmean(cyclic.marker_px):.1f} px, joint angles "
      f"{np.nanmean(cyclic.angle_deg):.1f} degrees RMS")

# %% [markdown]
# The paper's likelihood compares each frame with the previous one only, so small errors
# can accumulate (the drift ratio compares the last frames' error with the first ones').
# `LikelihoodParams(anchor=w)`, an option beyond the paper, blends a per-limb appearance
# template from the first frame into the comparison. The baseline has the same body,
# camera, likelihood and number of particles but no learned prior: every angle and the
# global pose are independent random walks.

# %%
anchored_tracker = CyclicTracker(prior, body, camera, n_particles=N_PARTICLES,
                                 fps=rendering.fps, likelihood=LikelihoodParams(anchor=0.8),
                                 rng=2)
anchored = errors_of(anchored_tracker.track(
    rendering.frames, anchored_tracker.initial_state(*start_pose), quiet=True))
baseline_tracker = RandomWalkTracker(body, camera, n_particles=N_PARTICLES, fps=rendering.fps,
                                   rng=2)
baseline = errors_of(baseline_tracker.track(
    rendering.frames, baseline_tracker.initial_state(*start_pose), quiet=True))
for name, run in [("cyclic prior", cyclic), ("cyclic prior, anchored", anchored),
                  ("random walk", baseline)]:
    summary = run.summary()
    print(f"{name:24s} mean 3D error {summary['mean_marker_mm']:6.0f} mm, "
          f"2D {summary['mean_marker_px']:5.1f} px, angles {summary['mean_angle_rms_deg']:5.1f}"
          f" deg, drift ratio {summary['drift_ratio']:.2f}")
# The learned prior is what makes tracking work: far better than the random walk.
assert cyclic.mean_marker_mm < baseline.mean_marker_mm

# %%
fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
ax[0].plot(cyclic.marker_mm, label="cyclic prior")
ax[0].plot(anchored.marker_mm, label="cyclic prior, anchored")
ax[0].plot(baseline.marker_mm, label="random walk")
ax[0].set_xlabel("frame")
ax[0].set_ylabel("mean marker error (mm)")
ax[0].legend()
ax[1].plot(result.ess, label="cyclic prior")
ax[1].set_yscale("log")   # frame 0's ESS of N would squash the rest
ax[1].set_xlabel("frame")
ax[1].set_ylabel("effective sample size (particles)")
ax[1].legend()
fig.tight_layout()
fig.savefig("tracking_errors.png", dpi=80)

# %% [markdown]
# ## The overlay
#
# The limbs of the posterior mean, projected and drawn on the video: the quickest way to
# see where a track goes wrong.

# %%
transforms = body.limb_transforms(result.angles, result.translation, result.rotation)
overlay = draw_overlay(rendering.frames, transforms, body.limb_lengths, body.limb_radii,
                       camera)
write_video("overlay.avi", overlay, fps=rendering.fps)
plt.imsave("overlay_last_frame.png", overlay[-1][..., ::-1])  # BGR -> RGB
