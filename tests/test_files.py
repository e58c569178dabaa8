"""Replacing a file in one step (eigenwalk._files.replace_atomically)."""

from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from eigenwalk._files import replace_atomically


def _write(text):
    def write(temporary):
        with open(temporary, "x") as stream:
            stream.write(text)
    return write


def test_the_file_is_replaced_and_no_temporary_is_left(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    assert replace_atomically(target, _write("new")) == target
    assert target.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_the_temporary_is_beside_the_target_hidden_and_with_its_suffix(tmp_path):
    seen = []
    replace_atomically(tmp_path / "walk.mp4", lambda temporary: (seen.append(temporary),
                                                                 temporary.write_bytes(b"")))
    assert seen[0].parent == tmp_path and seen[0].name.startswith(".walk.")
    assert seen[0].suffix == ".mp4" and not seen[0].exists()


def test_a_failed_write_leaves_the_old_file_and_removes_the_partial_one(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")

    def broken(temporary):
        temporary.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        replace_atomically(target, broken)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_symbolic_link_is_kept_and_the_file_it_points_to_replaced(tmp_path):
    (tmp_path / "data").mkdir()
    target = tmp_path / "data" / "out.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    assert replace_atomically(link, _write("new")) == target
    assert link.is_symlink() and link.read_text() == "new"
    assert [p.name for p in (tmp_path / "data").iterdir()] == ["out.txt"]


def test_the_new_file_gets_the_mode_the_umask_gives(tmp_path):
    old = os.umask(0o027)
    try:
        replace_atomically(tmp_path / "out.txt", _write("new"))
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "out.txt").stat().st_mode) == 0o640


def _small_rendering():
    from eigenwalk.body import Body, Camera
    from eigenwalk.render import render_walk, walk_from_prior
    from test_track import small_prior

    prior, body = small_prior(), Body.default()
    camera = Camera.look_at(eye=(0.2, 1.0, 4.0), target=(0.2, 0.9, 0.0), size=(48, 36),
                            focal=60)
    motion = walk_from_prior(prior, body, 3, rng=1, heading=np.pi / 2, fps=30)
    return prior, body, camera, render_walk(motion, body, camera, rng=2, supersample=1,
                                            quiet=True)


@pytest.fixture(scope="module")
def savers():
    """{name: save(path)} for the library's writers of JSON, CSV and .npz files."""
    from eigenwalk.io import save_npz, write_csv
    from eigenwalk.motion import MotionSequence
    from eigenwalk.render import write_truth
    from eigenwalk.tracking import RandomWalkTracker

    prior, body, camera, rendering = _small_rendering()
    seq = MotionSequence(np.zeros((3, 2)), ["a", "b"], fps=30.0)
    tracker = RandomWalkTracker(body, camera, n_particles=10, fps=30, rng=0)
    init = tracker.initial_state(np.zeros(19), [0.2, 0.9, 0.0], [0.0, np.pi / 2, 0.0])
    result = tracker.track(rendering.frames, init, quiet=True)
    return {"Camera.save": camera.save,
            "write_truth": lambda path: write_truth(path, rendering.truth, camera),
            "TrackResult.save": result.save,
            "write_csv": lambda path: write_csv(path, seq),
            "save_npz": lambda path: save_npz(path, seq)}


@pytest.mark.parametrize("name", ["Camera.save", "write_truth", "TrackResult.save",
                                  "write_csv", "save_npz"])
def test_the_savers_replace_their_file_in_one_step(tmp_path, monkeypatch, savers, name):
    save = savers[name]
    target = tmp_path / ("out.npz" if name == "save_npz" else
                         "out.csv" if name == "write_csv" else "out.json")
    target.write_text("old")

    def interrupted(source, destination):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save(target)
    # an interruption before the rename keeps the earlier file whole, and no partial file
    assert target.read_text() == "old", name
    assert [p.name for p in tmp_path.iterdir()] == ["out" + target.suffix], name
    monkeypatch.undo()
    save(target)
    assert target.read_bytes() != b"old"
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
