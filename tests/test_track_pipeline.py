"""run_tracking_demo end to end on synthetic data (small), checking every output file."""

import json

import numpy as np

from eigenwalk.pipeline import run_tracking_demo
from eigenwalk.tracking import TrackResult
from test_cli_learn import record_figures


def test_tracking_demo_writes_everything(tmp_path, monkeypatch):
    saved = record_figures(monkeypatch)
    metrics = run_tracking_demo(tmp_path, n_frames=8, n_particles=40, size=(96, 72),
                                use_cmu=False, rng=0, quiet=True)
    for name in ("prior.npz", "video.avi", "truth.json", "camera.json", "track.json",
                 "track_random_walk.json", "overlay.avi", "error.png", "ess.png",
                 "metrics.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert json.loads((tmp_path / "metrics.json").read_text()) == json.loads(
        json.dumps(metrics))
    assert metrics["source"]["data"] == "synthetic"
    assert metrics["files"][0] == "prior.npz"
    track = TrackResult.load(tmp_path / "track.json")
    assert track.n_frames == 8 and np.isfinite(track.markers).all()
    assert np.isfinite(metrics["models"]["cyclic"]["mean_marker_mm"])
    for name in ("error.png", "ess.png"):
        (axes,) = saved[name].axes
        assert metrics["source"]["walk"] in axes.get_title(), name
        assert [t.get_text() for t in axes.get_legend().get_texts()] == \
            ["cyclic prior", "random walk (baseline)"], name
    # frame 0's ESS is N, tens of times the later ones
    assert saved["ess.png"].axes[0].get_yscale() == "log"
    assert saved["ess.png"].axes[0].get_ylabel() == "effective sample size (particles)"


def test_the_synthetic_demo_walker_is_not_a_training_walker():
    # The demo learns on synthetic_walks(5, 4, rng=seed) and then draws its walk from the
    # same seed: the walk had been training walk s01_01 (cut shorter), with or without
    # the training set drawn first.
    from eigenwalk._random import as_generator
    from eigenwalk.datasets import synthetic_walks
    from eigenwalk.pipeline import _data

    for seed in (0, 5):
        training = synthetic_walks(5, 4, rng=seed)
        for need_training in (False, True):
            drawn, walk, *_ = _data(as_generator(seed), False, need_training)
            if need_training:
                assert [w.angles.tobytes() for w in drawn] == \
                    [w.angles.tobytes() for w in training]
            angles = walk.select(training[0].names[:19]).angles[:200]
            for other in training:
                gap = np.nanmax(np.abs(other.select(training[0].names[:19]).angles[:200]
                                       - angles))
                assert gap > 0.1, (seed, other.subject, other.trial)
