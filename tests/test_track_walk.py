"""End to end on real motion: learn on training subjects, track a held-out walk, check errors.

A short, small version of benchmarks/track_accuracy.py (the full measurement): 25 frames
at 160x120 of evaluation walk 35_01 over a photograph, 300 particles. A tracker that
followed nothing (the initial pose held still) has a mean 3D marker error of several
hundred millimetres here, as the walker crosses about a metre; the tolerances below
(mean 3D error under 150 mm and under a third of the held-still error, mean 2D error
under 3 pixels; at this image size depth is the least certain part, so the 3D bound is
loose and the 2D one tight) fail for such a tracker. The prior's dynamics alone (the
same run with a likelihood of 0) stay within them too, so the tracker must also beat
that blind run by a quarter in 3D and in 2D.
"""

import numpy as np
import pytest

from conftest import EVALUATION_SUBJECTS, TRAINING_SUBJECTS
from eigenwalk.body import Body, Camera
from eigenwalk.evaluate import evaluate
from eigenwalk.io import read_amc, read_cmu_walks
from eigenwalk.learn import learn_prior
from eigenwalk.render import render_walk
from eigenwalk.tracking import CyclicTracker, LikelihoodParams, TrackingModel

N_FRAMES = 25


@pytest.fixture(scope="module")
def scene(cmu_dir, backgrounds_dir):
    assert "35" in EVALUATION_SUBJECTS
    prior = learn_prior(read_cmu_walks(cmu_dir, subjects=TRAINING_SUBJECTS, columns=None,
                                       quiet=True), quiet=True)
    motion = read_amc(cmu_dir / "35" / "35_01.amc")
    body = Body.from_asf(cmu_dir / "35" / "35.asf")
    root = motion.select(["root.tx", "root.ty", "root.tz"]).angles[:4 * N_FRAMES:4]
    direction = root[-1] - root[0]
    direction[1] = 0
    direction /= np.linalg.norm(direction)
    middle = 0.5 * (root[0] + root[-1])
    eye = middle + 5.0 * np.cross(direction, [0.0, 1.0, 0.0])
    eye[1] = 1.0
    camera = Camera.look_at(eye=eye, target=middle * [1, 0, 1] + [0, 0.9, 0],
                            size=(160, 120))
    rendering = render_walk(motion, body, camera, background=backgrounds_dir / "coffee.png",
                            rng=0, frames=N_FRAMES, step=4, supersample=2, quiet=True)
    return prior, body, camera, rendering


def test_cyclic_tracker_follows_a_held_out_walk(scene):
    prior, body, camera, rendering = scene
    truth = rendering.truth
    rng = np.random.default_rng(5)
    tracker = CyclicTracker(prior, body, camera, n_particles=300, fps=rendering.fps,
                            likelihood=LikelihoodParams(anchor=0.8), rng=0)
    init = tracker.initial_state(truth.angles[0] + rng.normal(0, 0.03, 19),
                                 truth.translation[0] + rng.normal(0, 0.02, 3),
                                 truth.rotation[0] + rng.normal(0, 0.02, 3))
    result = tracker.track(rendering.frames, init, quiet=True)
    errors = evaluate(result.markers, truth.markers, markers_2d=camera.project(result.markers),
                      true_markers_2d=truth.markers_2d)
    still = np.repeat(result.markers[:1], N_FRAMES, axis=0)
    held_still = evaluate(still, truth.markers)
    assert errors.mean_marker_mm < 150.0
    assert errors.mean_marker_mm < held_still.mean_marker_mm / 3
    assert np.nanmean(errors.marker_px) < 3.0
    # The same run blind (a likelihood of 0 everywhere: the prior's dynamics alone) comes
    # within the bounds above too; the image must buy a clear part of the error.
    blind_tracker = CyclicTracker(prior, body, camera, n_particles=300, fps=rendering.fps,
                                  likelihood=LikelihoodParams(anchor=0.8), rng=0)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(TrackingModel, "log_likelihood", _blind_log_likelihood)
        blind = blind_tracker.track(rendering.frames, init, quiet=True)
    blind_errors = evaluate(blind.markers, truth.markers,
                            markers_2d=camera.project(blind.markers),
                            true_markers_2d=truth.markers_2d)
    assert errors.mean_marker_mm < 0.75 * blind_errors.mean_marker_mm
    assert np.nanmean(errors.marker_px) < 0.75 * np.nanmean(blind_errors.marker_px)


def _blind_log_likelihood(self, x, z, x_prev=None, z_prev=None):
    """What a camera that sees nothing gives: log p = 0 for every particle (the states at
    t-1 recorded as TrackingModel.log_likelihood records them)."""
    self.last_x_prev = x if x_prev is None else x_prev
    return np.zeros(len(x))
