"""CyclicTracker / RandomWalkTracker pieces: initial state, pose, model protocol, results."""

import json
import re
import warnings

import numpy as np
import pytest

from eigenwalk import InputError, ParseError
from eigenwalk.body import Body, Camera
from eigenwalk.io import CMU_BODY_ANGLES
from eigenwalk.prior import CyclicPrior
from eigenwalk.tracking import (CyclicParams, CyclicTracker, LikelihoodParams,
                                RandomWalkParams, RandomWalkTracker, TrackResult)


def small_prior(seed=0, T=24, q=3):
    """A hand-made prior over the 19 body angles, in a shuffled column order."""
    rng = np.random.default_rng(seed)
    names = list(CMU_BODY_ANGLES)
    rng.shuffle(names)
    phase = 2 * np.pi * np.arange(T) / T
    amplitude = rng.uniform(0.05, 0.4, 19)
    mean = amplitude * np.sin(phase[:, None] + rng.uniform(0, 2 * np.pi, 19))
    # smooth orthonormal components: low harmonics, Gram-Schmidt
    raw = np.stack([np.cos((k + 1) * phase[:, None] + rng.uniform(0, 6, 19)) for k in range(q)])
    flat, _ = np.linalg.qr(raw.reshape(q, -1).T)
    components = flat.T.reshape(q, T, 19)
    return CyclicPrior(mean, components, [3.0, 2.0, 1.0][:q], [0.8, 0.5, 0.3][:q], names,
                       fps=120, mean_period=120, stride_length=1.3)


@pytest.fixture(scope="module")
def world():
    body = Body.default()
    camera = Camera.look_at(eye=(0.0, 1.0, 5.0), target=(0.0, 0.9, 0.0), size=(160, 120),
                            focal=200)
    return body, camera


def test_pose_uses_prior_angles_by_name(world):
    prior = small_prior()
    tracker = CyclicTracker(prior, *world, n_particles=10, fps=30, rng=0)
    x = tracker.layout.pack([[0.2, -0.1, 0.3]], [7.3], [2.0], [[0, 0.9, 0]], [[0, 0.5, 0]])
    angles, translation, rotation = tracker.pose(x)
    raw = prior.angles(7.3, [0.2, -0.1, 0.3])
    want = [raw[list(prior.names).index(name)] for name in CMU_BODY_ANGLES]
    np.testing.assert_allclose(angles[0], want, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(translation[0], [0, 0.9, 0])
    # speed at the mean period: T samples per cycle of 120 frames at 120 fps = 30 frames here
    assert tracker.mean_speed == pytest.approx(24 / 30)


def test_initial_state_recovers_planted_phase_and_coefficients(world):
    prior = small_prior()
    tracker = CyclicTracker(prior, *world, n_particles=10, fps=30, rng=0)
    c = np.array([0.3, -0.2, 0.1])
    for phase in (0.0, 5.25, 17.5, 23.75):
        x = tracker.layout.pack(c, phase, 0.8, [0, 0.9, 0], [0, 0, 0])
        angles, translation, rotation = (a[0] for a in tracker.pose(x[None]))
        init = tracker.initial_state(angles, translation, rotation, angle_noise=1e-4)
        L = tracker.layout
        assert init[L.phase] == pytest.approx(phase, abs=1e-9)
        np.testing.assert_allclose(init[L.coeffs], c, atol=1e-5)
        assert init[L.speed] == pytest.approx(0.8)
    with pytest.raises(InputError, match="angles"):
        tracker.initial_state(np.zeros(18), np.zeros(3), np.zeros(3))


def test_prior_missing_angles_is_rejected(world):
    prior = small_prior()
    names = list(prior.names)
    names[names.index("ltibia.rx")] = "other.rx"
    renamed = CyclicPrior(prior.mean, prior.components, prior.singular_values, prior.coef_std,
                          names, fps=120, mean_period=120, stride_length=1.0)
    with pytest.raises(InputError, match="ltibia.rx"):
        CyclicTracker(renamed, *world, n_particles=10)


def test_likelihood_projection_matches_camera(world):
    body, camera = world
    prior = small_prior()
    tracker = CyclicTracker(prior, body, camera, n_particles=10, fps=30, rng=0)
    like = tracker.likelihood
    x = tracker.layout.pack([0.1, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 0.3, 0])
    T = body.limb_transforms(*tracker.pose(x[None]))
    u, v, depth, world_points = like._project(T)
    world_direct = np.einsum("lab,lsb->lsa", T[0, :, :3, :3], like.points) + T[0, :, None, :3, 3]
    pixels = camera.project(world_direct)
    np.testing.assert_allclose(u[0], pixels[..., 0], atol=1e-9)
    np.testing.assert_allclose(v[0], pixels[..., 1], atol=1e-9)
    np.testing.assert_allclose(depth[0], camera.depth(world_direct), atol=1e-12)


def test_model_protocol_and_particle_sets_round_trip(world, tmp_path):
    body, camera = world
    prior = small_prior()
    tracker = CyclicTracker(prior, body, camera, n_particles=50, fps=30, rng=3,
                            likelihood=LikelihoodParams(anchor=0.5),
                            keep_particles=(1, 2), n_keep=20)
    x0 = tracker.layout.pack([0.0, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(3, 120, 160), dtype=np.uint8)
    result = tracker.track(frames, x0, quiet=True)
    assert result.n_frames == 3 and result.markers.shape == (3, 15, 3)
    assert set(result.particle_sets) == {1, 2}
    kept = result.particle_sets[2]
    assert kept.particles.shape == (20, tracker.layout.dim) and kept.x_prev.shape == (20, 11)
    assert np.logaddexp.reduce(kept.log_weights) == pytest.approx(0.0)
    # The kept x_prev rows are the previous states: their transition density is finite and
    # the model's likelihood can be re-evaluated from them.
    model = tracker.model
    density = model.transition_log_density(kept.particles, kept.x_prev)
    assert np.isfinite(density).all()
    loglik = model.log_likelihood(kept.particles, frames[2], x_prev=kept.x_prev,
                                  z_prev=frames[1])
    assert loglik.shape == (20,) and np.isfinite(loglik).all()
    path = tmp_path / "track.json"
    result.save(path)
    back = TrackResult.load(path)
    for key in ("states", "angles", "translation", "rotation", "markers", "ess",
                "log_likelihood", "seconds"):
        np.testing.assert_array_equal(getattr(back, key), getattr(result, key))
    np.testing.assert_array_equal(back.particle_sets[2].x_prev, kept.x_prev)
    assert back.model == "cyclic" and back.state_names == result.state_names
    template = np.array(back.metadata["template"], dtype=float)
    np.testing.assert_array_equal(template, tracker.likelihood.template)
    data = json.loads(path.read_text())
    data["format_version"] = 99
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match="format_version"):
        TrackResult.load(path)


def test_random_walk_tracker_runs_and_checks_frames(world):
    body, camera = world
    tracker = RandomWalkTracker(body, camera, n_particles=30, rng=1)
    init = tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0])
    frames = np.zeros((2, 120, 160), dtype=np.uint8)
    result = tracker.track(frames, init, quiet=True)
    assert result.model == "random_walk" and result.states.shape == (2, 25)
    with pytest.raises(InputError, match="camera expects"):
        tracker.step(np.zeros((100, 160), dtype=np.uint8))
    with pytest.raises(InputError, match="dtype"):
        tracker.step(np.zeros((120, 160), dtype=np.int32))
    # a rejected frame leaves the tracker where it was
    assert tracker.filter.step == 1
    tracker.step(np.zeros((120, 160), dtype=np.uint8))
    assert tracker.result().n_frames == 3


def test_mean_reference_places_previous_samples_with_the_posterior_mean(world):
    body, camera = world
    prior = small_prior()
    tracker = CyclicTracker(prior, body, camera, n_particles=40, fps=30, rng=5,
                            reference="mean")
    x0 = tracker.layout.pack([0.0, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 256, size=(3, 120, 160), dtype=np.uint8)
    result = tracker.track(frames, x0, quiet=True)
    assert result.metadata["reference"] == "mean"
    model = tracker.model
    np.testing.assert_array_equal(model.previous_state, result.states[-1])
    x = tracker.filter.particles[:7]
    x_prev = model.last_x_prev[:7]
    got = model.log_likelihood(x, frames[2], x_prev=x_prev, z_prev=frames[1])
    # Independent route: every particle's t-1 pose is the posterior mean's.
    same = np.repeat(result.states[-1][None], 7, axis=0)
    want = tracker.likelihood(body.limb_transforms(*tracker.pose(x)),
                              body.limb_transforms(*tracker.pose(same)), frames[2], frames[1])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    ancestor = tracker.likelihood(body.limb_transforms(*tracker.pose(x)),
                                  body.limb_transforms(*tracker.pose(x_prev)), frames[2],
                                  frames[1])
    assert not np.allclose(got, ancestor)
    with pytest.raises(InputError, match="reference"):
        CyclicTracker(prior, body, camera, fps=120, n_particles=10, reference="previous")


@pytest.mark.parametrize("reference", ["ancestor", "mean"])
def test_prepared_previous_states_give_the_model_likelihood(world, reference):
    body, camera = world
    tracker = CyclicTracker(small_prior(), body, camera, n_particles=40, fps=30, rng=2,
                            likelihood=LikelihoodParams(anchor=0.5), reference=reference,
                            keep_particles=(1, 2), n_keep=15)
    x0 = tracker.layout.pack([0.0, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    frames = np.random.default_rng(2).integers(0, 256, size=(3, 120, 160), dtype=np.uint8)
    result = tracker.track(frames, x0, quiet=True)
    model = tracker.model
    x_prev = result.particle_sets[1].particles
    x = result.particle_sets[2].particles[:9]
    index = np.random.default_rng(3).integers(0, len(x_prev), size=(len(x), 4))
    previous = model.prepare_previous(x_prev, z_prev=frames[1])
    got = model.log_likelihood_prepared(x, frames[2], previous, index)
    for column in range(index.shape[1]):
        want = model.log_likelihood(x, frames[2], x_prev=x_prev[index[:, column]],
                                    z_prev=frames[1])
        np.testing.assert_array_equal(got[:, column], want)
    with pytest.raises(InputError, match="x_prev must have shape"):
        model.prepare_previous(x_prev[:, :3], z_prev=frames[1])


def test_initial_state_minimises_the_documented_penalised_objective(world):
    # Brute force over the same phase grid: for each phase the MAP coefficients by an
    # augmented least-squares solve, then the objective
    # |theta(psi, c) - angles|^2 / angle_noise^2 + |c / lambda|^2 evaluated directly.
    prior = small_prior(seed=0)
    tracker = CyclicTracker(prior, *world, n_particles=10, fps=30, rng=0)
    L = tracker.layout
    rng = np.random.default_rng(0)
    columns = [list(prior.names).index(name) for name in CMU_BODY_ANGLES]
    lam = np.asarray(prior.coef_std)
    q = lam.size
    for trial in range(10):
        x = L.pack(rng.normal(0, 3.0, q) * lam, rng.uniform(0, prior.n_samples), 0.8,
                   [0, 0.9, 0], [0, 0, 0])
        angles = tracker.pose(x[None])[0][0] + rng.normal(0, 0.2, 19)
        noise = 0.3
        best = (np.inf, None, None)
        for psi in np.arange(prior.n_samples * 2) / 2:
            base = prior.angles(psi, np.zeros(q))[columns]
            A = np.stack([prior.angles(psi, np.eye(q)[k])[columns] - base for k in range(q)],
                         axis=1)
            design = np.vstack([A / noise, np.diag(1.0 / lam)])
            target = np.concatenate([(angles - base) / noise, np.zeros(q)])
            c = np.linalg.lstsq(design, target, rcond=None)[0]
            value = (np.sum((prior.angles(psi, c)[columns] - angles) ** 2) / noise ** 2
                     + np.sum((c / lam) ** 2))
            if value < best[0]:
                best = (value, psi, c)
        init = tracker.initial_state(angles, [0, 0.9, 0], [0, 0, 0], angle_noise=noise,
                                     oversample=2)
        got = (np.sum((prior.angles(init[L.phase], init[L.coeffs])[columns] - angles) ** 2)
               / noise ** 2 + np.sum((init[L.coeffs] / lam) ** 2))
        assert got == pytest.approx(best[0], rel=1e-9), trial
        assert init[L.phase] == pytest.approx(best[1], abs=1e-12)
        np.testing.assert_allclose(init[L.coeffs], best[2], atol=1e-8)


def test_median_background_for_track_and_streaming(world):
    body, camera = world
    rng = np.random.default_rng(7)
    frames = rng.integers(0, 256, size=(5, 120, 160), dtype=np.uint8)
    # the per-pixel median of 5 frames is their middle value, sorted independently
    want = np.sort(frames, axis=0)[2].astype(np.float64)
    runs = {}
    for background in ("median", want):
        tracker = RandomWalkTracker(body, camera, n_particles=20, rng=1, background=background)
        init = tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0])
        runs[type(background).__name__] = tracker.track(frames, init, quiet=True)
        np.testing.assert_array_equal(tracker.likelihood.background, want)
    np.testing.assert_array_equal(runs["str"].states, runs["ndarray"].states)
    assert runs["str"].metadata["background"] == "median"
    assert runs["ndarray"].metadata["background"] == "image"
    # the term changes the weights: without it the run differs
    plain = RandomWalkTracker(body, camera, n_particles=20, rng=1)
    plain_result = plain.track(frames, init, quiet=True)
    assert plain_result.metadata["background"] is None
    assert plain.likelihood.background is None
    assert not np.array_equal(plain_result.log_likelihood, runs["str"].log_likelihood)
    # streaming needs the image itself
    tracker = RandomWalkTracker(body, camera, n_particles=20, rng=1, background="median")
    with pytest.raises(InputError, match="whole sequence"):
        tracker.start(init, frames[0])


def test_bad_background_argument_is_rejected(world):
    body, camera = world
    with pytest.raises(InputError, match="background must be"):
        RandomWalkTracker(body, camera, n_particles=5, background="mean")
    with pytest.raises(InputError, match="background"):
        RandomWalkTracker(body, camera, n_particles=5, background=np.zeros((10, 10)))


def test_moves_rejuvenate_the_cloud_reproducibly(world):
    body, camera = world
    prior = small_prior()
    rng = np.random.default_rng(8)
    frames = rng.integers(0, 256, size=(4, 120, 160), dtype=np.uint8)
    results, trackers = [], []
    for _ in range(2):
        tracker = CyclicTracker(prior, body, camera, fps=120, n_particles=40, rng=3, moves=2,
                                keep_particles=(2,))
        init = tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0])
        results.append(tracker.track(frames, init, quiet=True))
        trackers.append(tracker)
    np.testing.assert_array_equal(results[0].states, results[1].states)
    meta = results[0].metadata
    assert meta["moves"] == 2 and meta["move_scale"] == 0.25
    assert len(meta["move_acceptance"]) == 3
    assert all(0.0 <= a <= 1.0 for a in meta["move_acceptance"])
    # each kept particle still sits within the transition noise of its recorded state at
    # t-1 (a plausibility check of what the tracker records; the moves' own alignment is
    # tested bit for bit in test_filters_moves)
    dynamics = trackers[0].dynamics
    kept = results[0].particle_sets[2]
    std = dynamics.transition_std
    residual = kept.particles - dynamics.transition_mean(kept.x_prev)
    phase = dynamics.layout.phase
    T = dynamics.n_samples
    residual[:, phase] = (residual[:, phase] + T / 2) % T - T / 2
    assert np.abs(residual[:, std > 0] / std[std > 0]).max() < 8
    assert ((kept.particles[:, phase] >= 0) & (kept.particles[:, phase] < T)).all()
    # without moves the run differs; the step summary reports the acceptance
    plain = CyclicTracker(prior, body, camera, fps=120, n_particles=40, rng=3)
    assert not np.array_equal(plain.track(frames, init, quiet=True).states, results[0].states)
    assert 0.0 <= trackers[0].step(frames[0])["acceptance"] <= 1.0


@pytest.mark.parametrize("kwargs, message", [({"moves": -1}, "moves"),
                                             ({"moves": 1.5}, "moves"),
                                             ({"moves": float("nan")}, "moves"),
                                             ({"moves": None}, "moves"),
                                             ({"move_scale": 0.0}, "move_scale"),
                                             ({"move_scale": True}, "move_scale")])
def test_bad_move_arguments_are_rejected(world, kwargs, message):
    body, camera = world
    with pytest.raises(InputError, match=message):
        RandomWalkTracker(body, camera, n_particles=5, **kwargs)


def test_a_missing_fps_is_warned_about(world):
    prior = small_prior()                          # 120 frames/s, motion capture's rate
    with pytest.warns(UserWarning, match="no fps given"):
        tracker = CyclicTracker(prior, *world, n_particles=10)
    assert tracker.fps == 120.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        CyclicTracker(prior, *world, n_particles=10, fps=30)
    # a prior of 60 frames/s capture is no video's rate either (it went unwarned)
    slower = CyclicPrior(prior.mean, prior.components, prior.singular_values,
                         prior.coef_std, prior.names, fps=60, mean_period=60,
                         stride_length=1.3)
    with pytest.warns(UserWarning, match="no fps given"):
        CyclicTracker(slower, *world, n_particles=10)


def test_the_trackers_convert_their_noise_to_the_video_rate(world):
    """Per-frame noise is for 30 frames/s; a 120 frames/s video gets the same per second,
    and what a track file records rebuilds the same dynamics (as check-posterior does)."""
    prior = small_prior()
    slow = CyclicTracker(prior, *world, n_particles=10, fps=30)
    fast = CyclicTracker(prior, *world, n_particles=10, fps=120)
    assert slow.dynamics.params == CyclicParams()
    assert fast.dynamics.params == CyclicParams().at_frame_rate(120)
    # the speed column is in samples per frame: its per-second variance in samples/s
    speed = fast.layout.speed
    per_second = {t: t.dynamics.transition_std ** 2 * t.fps for t in (slow, fast)}
    per_second = {t: np.where(np.arange(v.size) == speed, v * t.fps ** 2, v)
                  for t, v in per_second.items()}
    np.testing.assert_allclose(per_second[fast], per_second[slow], rtol=1e-12)
    assert fast.mean_speed == pytest.approx(slow.mean_speed / 4)
    recorded = fast._metadata()
    again = CyclicTracker(prior, *world, n_particles=10, fps=recorded["fps"],
                          params=CyclicParams(**recorded["dynamics"]))
    np.testing.assert_array_equal(again.dynamics.transition_std,
                                  fast.dynamics.transition_std)
    walk = RandomWalkTracker(*world, n_particles=10, fps=120)
    np.testing.assert_allclose(walk.dynamics.transition_std,
                               RandomWalkTracker(*world, n_particles=10).dynamics.transition_std
                               / 2, rtol=1e-12)
    assert walk._metadata()["fps"] == 120.0
    assert RandomWalkTracker(*world, n_particles=10).fps == 30.0


def _tracker(world, **kwargs):
    body, camera = world
    return CyclicTracker(small_prior(), body, camera, **{"n_particles": 50, "fps": 30,
                                                          "rng": 0, **kwargs})


def _walk_frames(n=4):
    return np.random.default_rng(0).integers(0, 256, size=(n, 120, 160), dtype=np.uint8)


def test_keeping_clouds_leaves_the_track_unchanged(world):
    # The thinned subset had been drawn from the filter's own generator.
    frames = _walk_frames()
    plain = _tracker(world)
    x0 = plain.layout.pack([0.0, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    kept = _tracker(world, keep_particles=(1, 2), n_keep=10)
    a, b = plain.track(frames, x0, quiet=True), kept.track(frames, x0, quiet=True)
    np.testing.assert_array_equal(a.states, b.states)
    assert b.particle_sets[1].particles.shape == (10, 11)
    again = _tracker(world, keep_particles=(1, 2), n_keep=10).track(frames, x0, quiet=True)
    np.testing.assert_array_equal(again.particle_sets[2].particles,
                                  b.particle_sets[2].particles)


def test_a_failed_start_leaves_the_run_in_progress(world):
    frames = _walk_frames()
    tracker = _tracker(world)
    x0 = tracker.layout.pack([0.0, 0.0, 0.0], 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    twin = _tracker(world)
    tracker.start(x0, frames[0])
    twin.start(x0, frames[0])
    tracker.step(frames[1])
    twin.step(frames[1])
    bad = x0.copy()
    bad[4] = np.nan
    for init, frame, message in ((x0, frames[0][:, :10], "shape"),
                                 (bad, frames[0], "init must be a finite state"),
                                 (x0[:-1], frames[0], r"init must be .* shape \(11,\)")):
        with pytest.raises(InputError, match=message):
            tracker.start(init, frame)
    # the run goes on as if nothing had happened
    np.testing.assert_array_equal(tracker.step(frames[2])["state"], twin.step(frames[2])["state"])
    assert tracker.result().n_frames == 3


def test_step_returns_a_copy_of_the_state(world):
    frames = _walk_frames(3)
    tracker = _tracker(world, reference="mean")
    tracker.start(tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0]),
                  frames[0])
    summary = tracker.step(frames[1])
    summary["state"][:] = 0.0
    assert np.all(tracker.result().states[1] != 0.0)


def test_moves_with_a_degenerate_transition_density_fail_at_construction(world):
    # forward noise with a zero translation std has a singular translation covariance,
    # which the moves' density needs: this failed in step, after predict and update
    degenerate = CyclicParams(forward_std=0.01, translation_std=0.0)
    with pytest.raises(InputError, match=r"moves = 1 need the transition density.*"
                                         r"CyclicParams.forward_std = 0.01 > 0 it needs at "
                                         r"most one CyclicParams.translation_std of 0"):
        _tracker(world, params=degenerate, moves=1)
    # one zero std off the vertical is made up for by the forward noise: that density is
    # regular and was evaluated before the check at construction came
    regular = CyclicParams(forward_std=0.02, translation_std=(0.0, 0.005, 0.01))
    assert _tracker(world, params=regular, moves=1).moves == 1
    # without moves the density is never evaluated: sampling needs no inverse
    frames = _walk_frames(3)
    tracker = _tracker(world, params=degenerate)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    assert tracker.track(frames, x0, quiet=True).n_frames == 3


def test_pose_refuses_states_of_another_width(world):
    # a state one column short was read as a rotation of shape (1, 2)
    cyclic = _tracker(world)
    x0 = cyclic.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    for bad in (x0[:-1], np.zeros((2, 12)), np.zeros((2, 3, 11))):
        with pytest.raises(InputError, match=r"shape \(11,\) or states of shape \(n, 11\)"):
            cyclic.pose(bad)
    walk = RandomWalkTracker(*world, n_particles=5, rng=0)
    with pytest.raises(InputError, match=r"\(n, 25\) \(random_walk model\), got shape \(24,\)"):
        walk.pose(np.zeros(24))
    angles, translation, rotation = walk.pose(np.arange(25.0))
    assert angles.shape == (1, 19) and rotation.tolist() == [[22.0, 23.0, 24.0]]


def test_track_names_the_frame_that_is_wrong(world):
    tracker = _tracker(world)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    frames = _walk_frames(4).astype(np.float64)
    frames[2, 3, 3] = np.nan
    with pytest.raises(InputError, match="^frame 2 contains NaN"):
        tracker.track(frames, x0, quiet=True)
    short = list(_walk_frames(4))
    short[3] = short[3][:100]
    with pytest.raises(InputError, match=r"^frame 3 has shape \(100, 160\)"):
        tracker.track(iter(short), x0, quiet=True)
    with pytest.raises(InputError, match=r"^frame 0 has shape \(100, 160\)"):
        tracker.track(short[3:], x0, quiet=True)
    # a single frame is no sequence of frames (its rows would be taken for frames)
    with pytest.raises(InputError, match=r"frames must be a sequence of \(H, W\) frames.*"
                                         r"got an array of shape \(120, 160\); wrap a single "
                                         r"frame: frames\[None\]"):
        tracker.track(_walk_frames(1)[0], x0, quiet=True)
    # a single-channel frame is grey already: the message says so, not "colour"
    with pytest.raises(InputError, match=r"^frame 0 has shape \(120, 160, 1\), a "
                                         r"single-channel image: drop its channel axis"):
        tracker.track(_walk_frames(2)[..., None], x0, quiet=True)


def test_initial_state_and_spaced_frames_name_bad_arguments(world):
    from eigenwalk.tracking.tracker import spaced_frames

    pose = [np.zeros(19), [0, 0.9, 0], [0, 1.5, 0]]
    for tracker in (_tracker(world), RandomWalkTracker(*world, n_particles=5, rng=0)):
        # numpy's "could not convert string to float"
        with pytest.raises(InputError, match="angles must hold real numbers, got dtype <U1"):
            tracker.initial_state(["a"] * 19, *pose[1:])
        with pytest.raises(InputError, match="rotation must hold real numbers"):
            tracker.initial_state(*pose[:2], [True, False, True])
    frames = [np.full((2, 2), i) for i in range(10)]
    # most=0 divided by zero with a count, and -1 or 2.5 were taken
    for most in (0, -1, 2.5, "3", True):
        with pytest.raises(InputError, match=f"most must be a whole number of frames >= 1, "
                                             f"got {re.escape(repr(most))}"):
            spaced_frames(iter(frames), most=most, count=10)
    with pytest.raises(InputError, match="count must be a whole number of frames >= 0 or "
                                         "None, got -5"):
        spaced_frames(iter(frames), most=3, count=-5)
    # every fourth frame of ten, at most three: 0, 4, 8
    assert [int(f[0, 0]) for f in spaced_frames(iter(frames), most=3, count=10.0)] == [0, 4, 8]


def test_kept_frame_beyond_a_stream_is_refused_after_it_with_the_run_kept(world):
    # a generator has no count: the index beyond it is known only at its end
    tracker = _tracker(world, keep_particles=(0, 7))
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    with pytest.raises(InputError, match=r"keep_particles \[7\] are beyond the 4 frames read "
                                         r"\(the stream had no count .*result\(\) returns it"):
        tracker.track((frame for frame in _walk_frames(4)), x0, quiet=True)
    kept = tracker.result().particle_sets[0]
    assert tracker.result().n_frames == 4
    # frame 0 has no t-1: its x_prev is the particles themselves (as documented)
    np.testing.assert_array_equal(kept.x_prev, kept.particles)


def test_whole_float_counts_are_counts(world):
    tracker = _tracker(world, n_particles=60.0, keep_particles=np.array([1.0, 2.0]))
    assert tracker.n_particles == 60 and tracker.keep_particles == {1, 2}
    # one rule for every count: moves=2.0 was refused while n_keep=2.0 was taken
    tracker = _tracker(world, moves=2.0, n_keep=2.0, n_samples=8.0)
    assert (tracker.moves, tracker.n_keep, tracker.likelihood.n_samples) == (2, 2, 8)
    assert type(tracker.moves) is int and _tracker(world, moves=np.int64(1)).moves == 1
    x0 = tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0], oversample=2.0)
    np.testing.assert_array_equal(
        x0, tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0], oversample=2))
    for name in ("moves", "n_keep", "n_samples", "n_particles"):
        for bad in (2.5, True, "2"):
            with pytest.raises(InputError, match=f"{name} must be an integer"):
                _tracker(world, **{name: bad})


@pytest.mark.parametrize("kwargs, message", [
    ({"keep_particles": (-1,)}, "keep_particles must be frame indices"),
    ({"keep_particles": (1.5,)}, "keep_particles must be frame indices"),
    ({"keep_particles": 5}, "keep_particles must be frame indices"),
    ({"keep_particles": (True,)}, "keep_particles must be frame indices"),
    ({"n_particles": True}, "n_particles must be an integer"),
    ({"n_particles": float("nan")}, "n_particles must be an integer"),
    ({"n_particles": None}, "n_particles must be an integer"),
    ({"ess_threshold": 2.0}, "ess_threshold must be in"),
    ({"resample": "bogus"}, "bogus"),
])
def test_tracker_arguments_are_checked_at_construction(world, kwargs, message):
    with pytest.raises(InputError, match=message):
        _tracker(world, **kwargs)


def test_kept_frames_beyond_the_video_and_bad_initial_state_arguments(world):
    tracker = _tracker(world, keep_particles=(1, 7))
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    with pytest.raises(InputError, match=r"keep_particles \[7\] are beyond the 4 frames"):
        tracker.track(_walk_frames(), x0, quiet=True)
    pose = (np.zeros(19), [0, 0.9, 0], [0, 1.5, 0])
    for kwargs, message in (({"speed": np.nan}, "speed must be a finite number >= 0"),
                            ({"speed": -3.0}, "speed must be a finite number >= 0"),
                            ({"angle_noise": np.inf}, "angle_noise must be a finite number")):
        with pytest.raises(InputError, match=message):
            tracker.initial_state(*pose, **kwargs)


def test_initial_state_of_a_prior_without_components(world):
    # The phase alone then explains the pose: the grid point nearest the planted phase.
    body, camera = world
    prior = small_prior()
    flat = CyclicPrior(prior.mean, np.zeros((0,) + prior.mean.shape), np.zeros(0), np.zeros(0),
                       prior.names, fps=120, mean_period=120, stride_length=1.3)
    tracker = CyclicTracker(flat, body, camera, n_particles=20, fps=30, rng=0)
    columns = [flat.names.index(n) for n in CMU_BODY_ANGLES]
    angles = flat.angles(np.array([7.25]), np.zeros((1, 0)))[0, columns]
    state = tracker.initial_state(angles, [0, 0.9, 0], [0, 1.5, 0])
    assert state.shape == (8,) and state[tracker.layout.phase] == pytest.approx(7.25)


def test_results_with_numpy_scalar_settings_save(world, tmp_path):
    tracker = _tracker(world, ess_threshold=np.float32(0.5),
                       likelihood=LikelihoodParams(anchor=np.float32(0.5), chunk=np.int64(64)))
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    result = tracker.track(_walk_frames(2), x0, quiet=True)
    result.save(tmp_path / "t.json")
    back = TrackResult.load(tmp_path / "t.json")
    assert back.metadata["likelihood"]["chunk"] == 64 and back.metadata["ess_threshold"] == 0.5


@pytest.mark.parametrize("edit, message", [
    (lambda d: d.update(angles=[row[:18] for row in d["angles"]]), "'angles' has shape"),
    (lambda d: d.update(markers=[[m[:2] for m in f] for f in d["markers"]]), "'markers'"),
    (lambda d: d.update(states=[row[:-1] for row in d["states"]]), "'states' has shape"),
    (lambda d: d.pop("model"), "'model' must be"),
    (lambda d: d.update(n_particles=2.7), "'n_particles' must be an integer"),
    (lambda d: d.update(state_names="abc"), "'state_names' must be a list"),
    (lambda d: d.update(metadata=[1, 2]), "'metadata' must be a JSON object"),
    (lambda d: d["particle_sets"][0].update(log_weights=[0.0]), "particle set of frame 1"),
    (lambda d: d["particle_sets"][0].update(particles=[1.0, 2.0]), "particle set of frame 1"),
    (lambda d: d.update(states=[[] for _ in d["states"]]), "'states' has shape"),
    (lambda d: d.update(angles=[[] for _ in d["angles"]]), "'angles' has shape"),
    (lambda d: d.update(particle_sets=None), "'particle_sets' must be a list"),
    (lambda d: d.update(particle_sets=5), "'particle_sets' must be a list"),
    (lambda d: d.update(particle_sets=[7]), "'frame' must be a frame number"),
    (lambda d: d["particle_sets"][0].update(frame=float("inf")), "'frame' must be"),
    (lambda d: d["particle_sets"][0].update(frame=1.0), "'frame' must be"),
    (lambda d: d["particle_sets"][0].update(frame="1"), "'frame' must be"),
    (lambda d: d["particle_sets"][0].update(frame=2), r"in \[0, 2\)"),
    (lambda d: d["particle_sets"][0].update(frame=-1), "'frame' must be"),
    (lambda d: d["particle_sets"].append(dict(d["particle_sets"][0])), "two particle sets"),
    (lambda d: d["particle_sets"][0].update(log_weights=[0.0] * 5), "must be normalised"),
    (lambda d: d["particle_sets"][0].update(log_weights=[float("nan")] * 5), "normalised"),
    (lambda d: d.update(n_particles=3), "n_particles = 3"),
    # true and 1.0 equal 1 in Python
    (lambda d: d.update(format_version=True), "t.json: unsupported format_version True"),
    (lambda d: d.update(format_version=1.0), "t.json: unsupported format_version 1.0"),
    (lambda d: d["particle_sets"][0]["particles"][0].__setitem__(0, float("nan")),
     "states must be finite"),
    # numpy parsed "1.5" and took true as 1
    (lambda d: d["angles"][0].__setitem__(0, "1.5"), "'angles' must be numbers .or null"),
    (lambda d: d["ess"].__setitem__(0, True), "'ess' must be numbers .or null"),
    (lambda d: d["particle_sets"][0]["particles"][0].__setitem__(0, "0.5"),
     "frame 1: field 'particles' must be numbers"),
    (lambda d: d["particle_sets"][0]["x_prev"][0].__setitem__(0, False),
     "frame 1: field 'x_prev' must be numbers"),
    # one wording for a missing field in every reader (this one said "lacks")
    (lambda d: d["particle_sets"][0].pop("x_prev"),
     "the particle set of frame 1 is missing field.s. 'x_prev'$"),
    (lambda d: d.pop("states"), "track file is missing field.s. 'states'$"),
    (lambda d: d["ess"].__setitem__(0, 10**400), "at ess.0. is beyond the range of a float"),
    # a misspelt field read as nothing: no particle sets at all, without a word
    (lambda d: d.__setitem__("particle_set", d.pop("particle_sets")),
     "t.json: track file has unknown field.s. 'particle_set': it holds format_version, "
     ".*; did you mean 'particle_sets'.$"),
    (lambda d: d["particle_sets"][0].__setitem__("weights", [0.2] * 5),
     "the particle set of frame 1 has unknown field.s. 'weights': it holds frame, "
     "particles, log_weights, x_prev; did you mean 'log_weights'.$"),
    # which save refuses: only -inf in the log fields and NaN elsewhere are what a null
    # (or an earlier version's -Infinity and NaN tokens) stands for
    (lambda d: d["states"][1].__setitem__(0, float("inf")), "field 'states' holds inf"),
    (lambda d: d["ess"].__setitem__(1, -float("inf")), "field 'ess' holds -inf"),
    (lambda d: d["log_likelihood"].__setitem__(1, float("nan")),
     "field 'log_likelihood' holds nan"),
    (lambda d: d["log_likelihood"].__setitem__(1, float("inf")),
     "field 'log_likelihood' holds inf"),
])
def test_track_file_fields_are_checked(world, tmp_path, edit, message):
    tracker = _tracker(world, keep_particles=(1,), n_keep=5)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    path = tmp_path / "t.json"
    tracker.track(_walk_frames(2), x0, quiet=True).save(path)
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ParseError, match=message):
        TrackResult.load(path)


def test_track_file_with_a_key_twice_is_refused(world, tmp_path):
    # in a particle set too: its second 'frame' moved the cloud to another frame
    tracker = _tracker(world, keep_particles=(1,), n_keep=5)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    path = tmp_path / "t.json"
    tracker.track(_walk_frames(2), x0, quiet=True).save(path)
    text = path.read_text()
    assert text.count('{"frame": 1, ') == 1
    path.write_text(text.replace('{"frame": 1, ', '{"frame": 1, "frame": 0, '))
    with pytest.raises(ParseError, match="t.json: not valid JSON: key 'frame' appears twice"):
        TrackResult.load(path)


@pytest.mark.parametrize("field", ["states", "log_likelihood"])
def test_track_file_numbers_beyond_range_are_refused(world, tmp_path, field):
    # 1e400 was read as inf, -1e400 in a log field as the -inf of an earlier -Infinity
    tracker = _tracker(world)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    path = tmp_path / "t.json"
    tracker.track(_walk_frames(2), x0, quiet=True).save(path)
    data = json.loads(path.read_text())
    row = data[field] if field == "log_likelihood" else data[field][1]
    row[-1] = "@"
    path.write_text(json.dumps(data).replace('"@"', "-1e400"))
    place = f"{field}[1]" + ("" if field == "log_likelihood" else f"[{len(row) - 1}]")
    with pytest.raises(ParseError, match=re.escape(
            f"t.json: not valid JSON: the number -1e400 at {place} is beyond the range of a "
            f"float")):
        TrackResult.load(path)


def test_spaced_frames_for_the_median_of_a_stream():
    from eigenwalk.tracking.tracker import median_background, spaced_frames

    frames = np.random.default_rng(4).integers(0, 256, (500, 3, 4), dtype=np.uint8)
    short = spaced_frames(iter(frames[:200]), most=200)
    np.testing.assert_array_equal(median_background(short), median_background(frames[:200]))
    kept = spaced_frames(iter(frames), most=200)        # every 4th: 125 frames
    np.testing.assert_array_equal(np.stack(kept), frames[::4])
    assert len(spaced_frames(iter(frames[:201]), most=200)) == 101
    # with the count known, as close to the most as the spacing allows (101 and 125 were
    # kept of 201 and 500 frames)
    np.testing.assert_array_equal(np.stack(spaced_frames(iter(frames[:201]), 200, 201)),
                                  frames[:201:2])
    np.testing.assert_array_equal(np.stack(spaced_frames(iter(frames), 200, 500)),
                                  frames[::3])
    # a stream longer than its stated count still keeps at most most + 1 frames
    assert len(spaced_frames(iter(frames), 200, 100)) <= 201


def test_the_median_does_not_sort_an_array_like_it_was_given():
    from eigenwalk.tracking.tracker import median_background

    class Frames:
        """An array-like whose __array__ hands over its own buffer (as xarray's may)."""

        def __init__(self, data):
            self.data = data

        def __array__(self, dtype=None, copy=None):
            return self.data

        def __len__(self):
            return len(self.data)

        def __iter__(self):
            return iter(self.data)

    data = np.random.default_rng(5).integers(0, 256, (9, 3, 4)).astype(np.float64)
    before = data.copy()
    np.testing.assert_array_equal(median_background(Frames(data)), np.median(before, axis=0))
    np.testing.assert_array_equal(data, before)


def _no_constant(name):
    raise ValueError(f"{name} is not strict JSON")


def test_track_files_are_strict_json_and_read_back(world, tmp_path):
    # Weight-0 particles of a kept cloud have log-weight -inf, which json.dumps wrote as
    # -Infinity: no strict parser (JavaScript, jq) reads that.
    from dataclasses import replace

    from eigenwalk.tracking import ParticleSet

    tracker = _tracker(world, keep_particles=(1,), n_keep=5)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    result = tracker.track(_walk_frames(2), x0, quiet=True)
    kept = result.particle_sets[1]
    zero = ParticleSet(1, kept.particles, np.array([0.0] + [-np.inf] * 4), kept.x_prev)
    result = replace(result, log_likelihood=np.array([0.0, -np.inf]),
                     ess=np.array([np.nan, 3.0]), particle_sets={1: zero})
    path = tmp_path / "t.json"
    result.save(path)
    data = json.loads(path.read_text(), parse_constant=_no_constant)
    assert data["particle_sets"][0]["log_weights"][1:] == [None] * 4
    back = TrackResult.load(path)
    for key in ("log_likelihood", "ess", "states", "markers"):
        np.testing.assert_array_equal(getattr(back, key), getattr(result, key))
    np.testing.assert_array_equal(back.particle_sets[1].log_weights, zero.log_weights)
    # files of earlier versions, with -Infinity and NaN tokens, still load
    path.write_text(json.dumps(result.to_dict()))
    old = TrackResult.load(path)
    np.testing.assert_array_equal(old.particle_sets[1].log_weights, zero.log_weights)
    np.testing.assert_array_equal(old.ess, result.ess)
    # a value whose null would read back as another is refused, naming the field
    for key, values in (("log_likelihood", [0.0, np.nan]), ("ess", [np.inf, 3.0])):
        with pytest.raises(InputError, match=f"t.json: field '{key}' holds"):
            replace(result, **{key: np.array(values)}).save(path)
    # as are files that load would refuse (a format review found both written)
    broken = ParticleSet(1, np.full_like(kept.particles, np.nan), kept.log_weights,
                         kept.x_prev)
    with pytest.raises(InputError, match="frame 1 holds non-finite particles"):
        replace(result, particle_sets={1: broken}).save(path)
    empty = replace(result, **{key: getattr(result, key)[:0] for key in (
        "states", "angles", "translation", "rotation", "markers", "ess", "log_likelihood",
        "seconds")}, particle_sets={})
    with pytest.raises(InputError, match="a result of no frames is not a track file"):
        empty.save(path)


def _moved_set(result, frame):
    from eigenwalk.tracking import ParticleSet

    kept = result.particle_sets[1]
    return {frame: ParticleSet(frame, kept.particles, kept.log_weights, kept.x_prev)}


@pytest.mark.parametrize("change, message", [
    (lambda r: {"ess": r.ess[:2]}, "fields cover different numbers of frames"),
    (lambda r: {"state_names": ("a",)}, r"field 'states' has shape \(3, 11\), expected "
                                        r"\(T, 1\)"),
    (lambda r: {"state_names": r.state_names[:-1] + (3,)}, "'state_names' must be a list of "
                                                           "strings"),
    (lambda r: {"model": "foo"}, "field 'model' must be 'cyclic' or 'random_walk', got 'foo'"),
    (lambda r: {"n_particles": 2}, r"n_particles = 2"),
    (lambda r: {"n_particles": 50.0}, "'n_particles' must be an integer >= 1, got 50.0"),
    (lambda r: {"metadata": [1]}, "'metadata' must be a JSON object"),
    (lambda r: {"particle_sets": _moved_set(r, 5)},
     r"'frame' must be a frame number in \[0, 3\), got 5"),
])
def test_save_refuses_what_load_refuses(world, tmp_path, change, message):
    # save wrote such files, which load then refused; the rules are one set now
    from dataclasses import replace

    from eigenwalk import _json

    tracker = _tracker(world, keep_particles=(1,), n_keep=5)
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    result = tracker.track(_walk_frames(3), x0, quiet=True)
    bad = replace(result, **change(result))
    path = tmp_path / "t.json"
    with pytest.raises(InputError, match=f"t.json: .*{message}.*, which load would refuse"):
        bad.save(path)
    assert not path.exists()
    # the file save would have written, and load's verdict on it
    path.write_text(_json.dumps(bad.to_dict()))
    with pytest.raises(ParseError, match=message):
        TrackResult.load(path)


def test_overlay_skips_limbs_behind_the_camera(world):
    from eigenwalk.tracking.overlay import draw_overlay, iter_overlay, limb_outlines

    body, camera = world                    # at z = 5, looking towards -z
    behind = body.limb_transforms(np.zeros(19), [0, 0.9, 8.0], [0, 1.5, 0])
    quads = limb_outlines(behind, body.limb_lengths, body.limb_radii, camera)
    assert np.isnan(quads).all()
    frames = np.zeros((1, 120, 160), dtype=np.uint8)
    assert draw_overlay(frames, behind[None], body.limb_lengths, body.limb_radii,
                        camera).max() == 0
    ahead = body.limb_transforms(np.zeros(19), [0, 0.9, 0.0], [0, 1.5, 0])
    drawn = draw_overlay(frames, ahead[None], body.limb_lengths, body.limb_radii, camera)
    assert drawn.max() > 0
    # one frame at a time, the same frames; bad arguments are refused before any is drawn
    np.testing.assert_array_equal(
        np.stack(list(iter_overlay(frames, ahead[None], body.limb_lengths, body.limb_radii,
                                   camera))), drawn)
    with pytest.raises(InputError, match="one transform set per frame"):
        iter_overlay(frames, np.stack([ahead, ahead]), body.limb_lengths, body.limb_radii,
                     camera)
    # a label says what is drawn (the demo's overlay showed a model without naming it),
    # in the top-left corner only
    labelled = draw_overlay(frames, ahead[None], body.limb_lengths, body.limb_radii, camera,
                            label="cyclic prior, posterior mean")
    corner = (slice(0, 24), slice(None))
    assert drawn[0][corner].max() == 0 and labelled[0][corner].max() > 200
    outside = np.ones(drawn.shape[1:3], dtype=bool)
    outside[corner] = False
    np.testing.assert_array_equal(labelled[0][outside], drawn[0][outside])


def test_overlay_refuses_frames_of_another_size_and_stacked_transforms(world):
    # outlines at the camera's pixels were drawn on frames of any size
    from eigenwalk.tracking.overlay import draw_overlay, iter_overlay, limb_outlines

    body, camera = world                    # 160 x 120
    ahead = body.limb_transforms(np.zeros(19), [0, 0.9, 0.0], [0, 1.5, 0])
    with pytest.raises(InputError, match=r"the frames: \(H, W\) = \(60, 80\), but the "
                                         r"camera's images are \(H, W\) = \(120, 160\)"):
        draw_overlay(np.zeros((1, 60, 80), np.uint8), ahead[None], body.limb_lengths,
                     body.limb_radii, camera)
    frames = (f for f in [np.zeros((120, 160), np.uint8), np.zeros((120, 161), np.uint8)])
    drawn = iter_overlay(frames, np.stack([ahead, ahead]), body.limb_lengths,
                         body.limb_radii, camera)
    assert next(drawn).shape == (120, 160, 3)
    with pytest.raises(InputError, match=r"frame 1 of the overlay: \(H, W\) = \(120, 161\)"):
        next(drawn)
    # the transforms of every frame at once: numpy's broadcasting error before
    with pytest.raises(InputError, match=r"\(L, 4, 4\).*got \(2, 10, 4, 4\).*transforms\[t\]"):
        limb_outlines(np.stack([ahead, ahead]), body.limb_lengths, body.limb_radii, camera)
    with pytest.raises(InputError, match=r"got \(10, 4, 4\), \(10,\) and \(9, 2\)"):
        limb_outlines(ahead, body.limb_lengths, body.limb_radii[:9], camera)


def test_overlay_refuses_non_finite_grey_levels(world):
    # a NaN pixel was cast to uint8 (drawn black) with numpy's RuntimeWarning
    from eigenwalk.tracking.overlay import draw_overlay

    body, camera = world
    ahead = body.limb_transforms(np.zeros(19), [0, 0.9, 0.0], [0, 1.5, 0])
    frames = np.full((2, 120, 160), 100.0)
    frames[1, 5, 7] = np.nan
    with pytest.raises(InputError, match="frame 1 of the overlay holds non-finite grey"):
        draw_overlay(frames, np.stack([ahead, ahead]), body.limb_lengths, body.limb_radii,
                     camera)


def test_mean_state_takes_the_phase_as_a_circular_mean(world):
    # A cloud straddling the wrap T -> 0 (once per gait cycle) has its mean phase near 0,
    # not near T / 2 as a plain weighted mean would give.
    tracker = _tracker(world)
    T = tracker.prior.n_samples
    L = tracker.layout
    x = np.zeros((4, L.dim))
    x[:, L.phase] = [0.2, 0.4, T - 0.2, T - 0.6]
    x[:, L.speed] = [1.0, 2.0, 3.0, 4.0]
    w = np.array([0.1, 0.2, 0.3, 0.4])
    mean = tracker.mean_state(x, w)
    # for a spread this small on a circle of 24 samples the circular mean is the weighted
    # mean of the signed offsets from 0: 0.02 + 0.08 - 0.06 - 0.24 = -0.2
    assert mean[L.phase] == pytest.approx(T - 0.2, abs=1e-3)
    assert mean[L.speed] == pytest.approx(3.0)
    # a mean a hair below 0 is 0, never T itself (the documented range is [0, T))
    # (phases found by a search for pairs whose circular mean rounds to just below 0)
    for pair in ([23.96815191563393, 0.03184808436607259],
                 [23.99795132380319, 0.0020486761968098394]):
        x[:2, L.phase] = pair
        assert 0.0 <= tracker.mean_state(x[:2], np.array([0.5, 0.5]))[L.phase] < T


def _wrap_distance(a, b, T):
    return abs((a - b + T / 2) % T - T / 2)


def test_the_filter_moments_take_the_phase_on_its_circle(world):
    # The review's reproducer: a cloud started at phase 0.05 straddles the wrap T -> 0.
    # filterpy-style readers of tracker.filter.x and .P (Saver, run_filter) got the plain
    # moments, phase 2.77 and variance 36.9 samples^2, where the summary said 0.94.
    frames = np.random.default_rng(0).integers(0, 256, size=(2, 120, 160), dtype=np.uint8)
    tracker = _tracker(world, n_particles=200)
    L, T = tracker.layout, tracker.prior.n_samples
    init = tracker.initial_state(np.zeros(19), [0, 0.9, 0], [0, 1.5, 0])
    init[L.phase] = 0.05
    summary = tracker.track(frames, init, quiet=True).states[-1]
    assert tracker.filter.resampled
    # x is of the cloud before resampling, the summary of the resampled one: they differ
    # by resampling noise, about sd / sqrt(N) = 0.05 samples for this cloud of sd 0.7
    assert _wrap_distance(tracker.filter.x[L.phase], summary[L.phase], T) < 0.15
    assert tracker.filter.P[L.phase, L.phase] < 1.0

    # Without resampling the cloud x and P describe is the filter's particles and weights:
    # against a brute-force circular mean (the grid point maximising sum_i w_i cos of the
    # angle to it) and a variance of the shortest of d, d - T, d + T per particle.
    tracker = _tracker(world, n_particles=200, ess_threshold=0.0)
    summary = tracker.track(frames, init, quiet=True).states[-1]
    phase, w = tracker.filter.particles[:, L.phase], tracker.filter.weights
    assert (phase > T / 2).any() and (phase < T / 2).any()
    grid = np.linspace(0.0, T, 2 ** 16, endpoint=False)
    score = np.cos(2 * np.pi * (phase[None, :] - grid[:, None]) / T) @ w
    x, P = tracker.filter.x, tracker.filter.P
    assert _wrap_distance(x[L.phase], grid[np.argmax(score)], T) <= T / 2 ** 16
    assert _wrap_distance(x[L.phase], summary[L.phase], T) < 1e-12
    d = (phase - x[L.phase])[:, None] + np.array([-T, 0.0, T])
    shortest = d[np.arange(d.shape[0]), np.argmin(np.abs(d), axis=1)]
    assert P[L.phase, L.phase] == pytest.approx(np.sum(w * shortest ** 2), rel=1e-10)
    speed = tracker.filter.particles[:, L.speed]
    assert P[L.phase, L.speed] == pytest.approx(
        np.sum(w * shortest * (speed - np.sum(w * speed))), rel=1e-9, abs=1e-12)
    assert P[L.phase, L.phase] < 1.0


def test_kept_previous_states_are_rows_of_the_cloud_before(world):
    # Every kept x_prev row at t is the pre-transition state of a particle: a row of the
    # (resampled) cloud kept at t-1, not the particle's own state at t.
    tracker = _tracker(world, keep_particles=(1, 2, 3))
    x0 = tracker.layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    result = tracker.track(_walk_frames(4), x0, quiet=True)
    for t in (2, 3):
        before = result.particle_sets[t - 1].particles
        now = result.particle_sets[t]
        match = (now.x_prev[:, None, :] == before[None, :, :]).all(axis=2)
        assert match.any(axis=1).all(), t
        assert not (now.particles[:, None, :] == before[None, :, :]).all(axis=2).any()


def test_an_initial_pose_the_camera_cannot_see_is_refused(world):
    """A camera in the camera-to-world convention, or a translation in centimetres, left
    every limb unseen: the filter then followed the prior alone (ESS = N every frame)."""
    body = world[0]
    camera = Camera.look_at(eye=(3.0, 1.0, 4.0), target=(0.0, 0.9, 0.0), size=(160, 120),
                            focal=200)
    tracker = CyclicTracker(small_prior(), body, camera, n_particles=20, fps=30, rng=0)
    pose = (np.zeros(19), np.array([0.0, 0.9, 0.0]), np.zeros(3))
    frames = _walk_frames(2)
    tracker.track(frames, tracker.initial_state(*pose), quiet=True)
    inverted = Camera(camera.K, camera.R.T, camera.center, camera.size)
    # the pelvis at pixel (229, 64) of a 160x120 image; in centimetres 90 m up, off the top
    for bad_camera, bad_pose, where in ((inverted, pose, r"at pixel \(229, 64\)"),
                                        (camera, (pose[0], 100 * pose[1], pose[2]),
                                         r"at pixel \(80, -5475\)")):
        other = CyclicTracker(small_prior(), body, bad_camera, n_particles=20, fps=30,
                              rng=0)
        with pytest.raises(InputError, match=f"sees no limb of the initial pose.*{where}"):
            other.track(frames, other.initial_state(*bad_pose), quiet=True)


def test_an_initial_pose_in_degrees_is_refused(world):
    tracker = CyclicTracker(small_prior(), *world, n_particles=10, fps=30, rng=0)
    angles = np.zeros(19)
    angles[CMU_BODY_ANGLES.index("lfemur.rx")] = -25.0
    for make in (tracker.initial_state,
                 RandomWalkTracker(*world, n_particles=10).initial_state):
        with pytest.raises(InputError, match="lfemur.rx is -25, more than a full turn"):
            make(angles, [0.0, 0.9, 0.0], np.zeros(3))


def test_a_seeded_tracker_repeats_its_run_and_a_generator_continues():
    """track() twice on a tracker seeded with an int gave 83.0 and 55.7 mm (a review)."""
    body = Body.default()
    camera = Camera.look_at(eye=(0.0, 1.0, 5.0), target=(0.0, 0.9, 0.0), size=(160, 120),
                            focal=200)
    frames = _walk_frames(4)
    pose = (np.zeros(19), np.array([0.0, 0.9, 0.0]), np.zeros(3))
    for make in (lambda rng: CyclicTracker(small_prior(), body, camera, n_particles=40,
                                           fps=30, rng=rng, keep_particles=(2,), n_keep=10),
                 lambda rng: RandomWalkTracker(body, camera, n_particles=40, rng=rng)):
        seeded = make(7)
        first = seeded.track(frames, seeded.initial_state(*pose), quiet=True)
        second = seeded.track(frames, seeded.initial_state(*pose), quiet=True)
        fresh = make(7)
        third = fresh.track(frames, fresh.initial_state(*pose), quiet=True)
        for other in (second, third):
            np.testing.assert_array_equal(other.states, first.states)
            np.testing.assert_array_equal(other.ess, first.ess)
        for frame, kept in first.particle_sets.items():
            np.testing.assert_array_equal(second.particle_sets[frame].particles,
                                          kept.particles)
        streamed = make(np.random.default_rng(7))
        once = streamed.track(frames, streamed.initial_state(*pose), quiet=True)
        np.testing.assert_array_equal(once.states, first.states)
        again = streamed.track(frames, streamed.initial_state(*pose), quiet=True)
        assert not np.array_equal(again.states, first.states)


def test_a_dark_uint8_frame_is_tracked(world):
    """A frame of 0s and 1s (a dark or dropped frame) is grey levels: the trackers convert
    frames to floats, and the check for intensities in [0, 1] refused it there."""
    tracker = CyclicTracker(small_prior(), *world, n_particles=20, fps=30, rng=0,
                            likelihood=LikelihoodParams(anchor=0.5))
    frames = _walk_frames(4)
    frames[2] = frames[2] > 128
    pose = (np.zeros(19), np.array([0.0, 0.9, 0.0]), np.zeros(3))
    result = tracker.track(frames, tracker.initial_state(*pose), quiet=True)
    assert np.isfinite(result.log_likelihood).all()
    with pytest.raises(InputError, match="0-255 scale"):
        tracker.track(frames / 255.0, tracker.initial_state(*pose), quiet=True)


@pytest.mark.parametrize("make, message", [
    # the 5th positional argument is params, not likelihood
    (lambda prior, body, camera: CyclicTracker(prior, body, camera, 30,
                                               LikelihoodParams(anchor=0.5), fps=30),
     "params must be a CyclicParams .or None., got LikelihoodParams"),
    (lambda prior, body, camera: RandomWalkTracker(body, camera, 30,
                                                   LikelihoodParams(anchor=0.5)),
     "params must be a RandomWalkParams .or None., got LikelihoodParams"),
    (lambda prior, body, camera: CyclicTracker(prior, body, camera, 30,
                                               params=RandomWalkParams(), fps=30),
     "params must be a CyclicParams"),
    (lambda prior, body, camera: CyclicTracker(prior, body, camera, 30, fps=30,
                                               likelihood={"anchor": 0.5}),
     "likelihood must be a LikelihoodParams .or None., got dict"),
    (lambda prior, body, camera: CyclicTracker(prior, body, camera, 30, fps=True),
     "fps must be a positive number of frames/s, got True"),
    (lambda prior, body, camera: CyclicTracker(prior, body, camera, 30, fps="30"),
     "fps must be a positive number of frames/s, got '30'"),
])
def test_tracker_settings_of_the_wrong_kind_are_refused_at_once(world, make, message):
    # an AttributeError came from deep inside, at construction or only at track()
    body, camera = world
    with pytest.raises(InputError, match=message):
        make(small_prior(), body, camera)


@pytest.mark.parametrize("make, message", [
    (lambda: LikelihoodParams(sigma=None), "LikelihoodParams.sigma must be a number, got None"),
    (lambda: LikelihoodParams(anchor=None), "LikelihoodParams.anchor must be a number"),
    (lambda: LikelihoodParams(normalise="no"), "normalise must be True or False, got 'no'"),
    (lambda: CyclicParams(eps=None), "CyclicParams.eps must be a number, got None"),
    (lambda: CyclicParams(eps="0.1"), "CyclicParams.eps must be a number, got '0.1'"),
    (lambda: CyclicParams(rotation_std=(1, 2)), "rotation_std must be one number or 3"),
    (lambda: CyclicParams(translation_std="0.01"), "translation_std must hold real numbers"),
    (lambda: RandomWalkParams(angle_std=True), "RandomWalkParams.angle_std must be a number"),
])
def test_settings_that_are_not_numbers_are_refused_by_name(make, message):
    # TypeErrors of the checks themselves (None <= 1), or "no" taken as True
    with pytest.raises(InputError, match=message):
        make()
    assert LikelihoodParams(sigma=10).sigma == 10.0 and CyclicParams(eps=1).eps == 1.0


def test_track_takes_a_video_reader_and_a_stream(world, tmp_path):
    from eigenwalk.render import VideoFrames
    from eigenwalk.tracking.tracker import median_background

    frames = _walk_frames(5)
    np.save(tmp_path / "v.npy", frames)
    x0 = _tracker(world).layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    whole = _tracker(world, background="median", keep_particles=(3,)).track(frames, x0,
                                                                            quiet=True)
    for source in (VideoFrames(tmp_path / "v.npy"), [f for f in frames]):
        again = _tracker(world, background="median", keep_particles=(3,)).track(
            source, x0, quiet=True)
        np.testing.assert_array_equal(again.states, whole.states)
    stream = _tracker(world).track((f for f in frames), x0, quiet=True)
    np.testing.assert_array_equal(stream.states, _tracker(world).track(frames, x0,
                                                                       quiet=True).states)
    with pytest.raises(InputError, match="reads the frames twice"):
        _tracker(world, background="median").track((f for f in frames), x0)
    with pytest.raises(InputError, match=r"keep_particles \[7\] are beyond the 5 frames read"):
        _tracker(world, keep_particles=(7,)).track((f for f in frames), x0, quiet=True)
    # a stream's median is that of its spaced frames (all of them, up to 200)
    np.testing.assert_array_equal(median_background(f for f in frames),
                                  median_background(frames))


def test_the_median_background_is_of_spaced_frames_for_arrays_and_streams(tmp_path):
    # track(array) took every frame's median and track(VideoFrames) 200 spaced ones, so
    # check-posterior (frames in memory) rebuilt another background than the command used
    from eigenwalk.render import VideoFrames
    from eigenwalk.tracking.tracker import median_background

    frames = np.random.default_rng(6).integers(0, 256, (450, 6, 8), dtype=np.uint8)
    np.save(tmp_path / "v.npy", frames)
    expected = np.median(frames[::3], axis=0)             # ceil(450 / 200) = 3
    np.testing.assert_array_equal(median_background(frames), expected)
    np.testing.assert_array_equal(median_background(list(frames)), expected)
    np.testing.assert_array_equal(median_background(VideoFrames(tmp_path / "v.npy")), expected)
    np.testing.assert_array_equal(median_background(frames[:200]),
                                  np.median(frames[:200], axis=0))


def test_track_reads_a_sequence_by_its_length(world):
    # iter() stops only at an IndexError, which a reader past its end need not raise
    frames = _walk_frames(4)

    class Reader:
        def __len__(self):
            return len(frames)

        def __getitem__(self, index):
            if not 0 <= index < len(frames):
                raise KeyError(index)
            return frames[index]

    x0 = _tracker(world).layout.pack([0.0] * 3, 3.0, 0.8, [0, 0.9, 0], [0, 1.5, 0])
    np.testing.assert_array_equal(_tracker(world).track(Reader(), x0, quiet=True).states,
                                  _tracker(world).track(frames, x0, quiet=True).states)


def test_prior_without_every_body_angle_is_refused_naming_the_missing(world):
    from eigenwalk.render import walk_from_prior

    full = small_prior()
    keep = [j for j, name in enumerate(full.names) if name not in ("ltibia.rx", "rradius.rx")]
    q = full.n_components
    flat, _ = np.linalg.qr(full.components[:, :, keep].reshape(q, -1).T)
    partial = CyclicPrior(full.mean[:, keep], flat.T.reshape(q, full.n_samples, len(keep)),
                          full.singular_values, full.coef_std,
                          [full.names[j] for j in keep], fps=120, mean_period=120,
                          stride_length=1.3)
    for make in (lambda: CyclicTracker(partial, *world, n_particles=10, fps=30, rng=0),
                 lambda: walk_from_prior(partial, world[0], 5, rng=0)):
        with pytest.raises(InputError, match=r"lacks 2 of the 19 body angles "
                                             r"\(rradius.rx, ltibia.rx\)"):
            make()
