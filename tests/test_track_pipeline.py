"""run_tracking_demo end to end on synthetic data (small), checking every output file."""

import json

import numpy as np

from eigenwalk.pipeline import run_tracking_demo
from eigenwalk.tracking import TrackResult


def test_tracking_demo_writes_everything(tmp_path):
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
