"""``eigenwalk track`` and ``eigenwalk evaluate`` on a small synthetic render."""

import json
import re

import numpy as np
import pytest

from eigenwalk.body import Body, Camera
from eigenwalk.cli import main
from eigenwalk.errors import InputError, ParseError
from eigenwalk.prior import CyclicPrior
from eigenwalk.render import read_video, render_walk, walk_from_prior, write_truth, write_video
from eigenwalk.tracking import TrackResult
from test_track import small_prior


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("track_cli")
    prior = small_prior()
    body = Body.default()
    motion = walk_from_prior(prior, body, 12, rng=1, heading=np.pi / 2, fps=30)
    camera = Camera.look_at(eye=(0.2, 1.0, 4.0), target=(0.2, 0.9, 0.0), size=(96, 72),
                            focal=110)
    rendering = render_walk(motion, body, camera, rng=2, supersample=1, quiet=True)
    np.save(folder / "video.npy", rendering.frames)
    camera.save(folder / "cam.json")
    prior.save(folder / "prior.npz")
    write_truth(folder / "truth.json", rendering.truth, camera)
    return folder, rendering


def test_track_then_evaluate(files, capsys):
    folder, rendering = files
    out = folder / "track.json"
    status = main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                   "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                   "--particles", "40", "--seed", "3", "--fps", "30", "--out", str(out),
                   "--keep-particles", "4", "5", "--n-keep", "10", "--quiet",
                   "--overlay", str(folder / "overlay.avi")])
    assert status == 0
    result = TrackResult.load(out)
    assert result.n_frames == 12 and set(result.particle_sets) == {4, 5}
    assert result.particle_sets[5].particles.shape == (10, result.states.shape[1])
    assert (folder / "overlay.avi").stat().st_size > 0
    # the last line names the overlay too, not only the track
    assert capsys.readouterr().out.strip().endswith(
        f"wrote {out} and {folder / 'overlay.avi'}")
    assert main(["evaluate", str(out), str(folder / "truth.json"), "--camera",
                 str(folder / "cam.json"), "--out", str(folder / "metrics.json")]) == 0
    printed = capsys.readouterr().out
    assert "mean_marker_mm" in printed and "mean_marker_px" in printed
    metrics = json.loads((folder / "metrics.json").read_text())
    assert len(metrics["per_frame"]["marker_mm"]) == 12
    # the figures, from the files, by hand: 3D distances in mm and the camera's pixels
    truth = json.loads((folder / "truth.json").read_text())
    true_3d = np.array(truth["markers"])
    mm = 1000 * np.linalg.norm(result.markers - true_3d, axis=-1).mean(axis=1)
    np.testing.assert_allclose(metrics["per_frame"]["marker_mm"], mm, rtol=1e-9)
    camera = Camera.load(folder / "cam.json")
    px = np.linalg.norm(camera.project(result.markers) - np.array(truth["markers_2d"]), axis=-1)
    assert metrics["mean_marker_px"] == pytest.approx(px.mean(), rel=1e-9)


def test_track_errors_are_one_line(files, capsys):
    folder, _ = files
    (folder / "bad_init.json").write_text(json.dumps({"angles": [0.0] * 18,
                                                      "translation": [0, 0, 0],
                                                      "rotation": [0, 0, 0]}))
    status = main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                   "--camera", str(folder / "cam.json"), "--init",
                   str(folder / "bad_init.json"), "--out", str(folder / "x.json"), "--quiet"])
    assert status == 2
    err = capsys.readouterr().err
    assert "bad_init.json" in err and "angles" in err and len(err.strip().splitlines()) == 1
    status = main(["track", str(folder / "nope.avi"), "--prior", str(folder / "prior.npz"),
                   "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                   "--out", str(folder / "x.json"), "--quiet"])
    assert status == 2 and "nope.avi" in capsys.readouterr().err


def test_track_refuses_a_track_file_as_init(files, tmp_path, capsys):
    # its first frame passed for a pose, as a truth file's would: one track started another
    from eigenwalk.cli.track import read_init

    folder, rendering = files
    truth = rendering.truth
    track = tmp_path / "track.json"
    track.write_text(json.dumps({"kind": "eigenwalk.TrackResult", "format_version": 1,
                                 "angles": truth.angles[:1].tolist(),
                                 "translation": truth.translation[:1].tolist(),
                                 "rotation": truth.rotation[:1].tolist()}))
    message = "track.json: this is a track file (eigenwalk track's output), not ground truth"
    with pytest.raises(ParseError, match=re.escape(message)):
        read_init(track)
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(track), "--out",
                 str(tmp_path / "x.json"), "--quiet"]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("change, message", [
    ({"--fps": "0"}, "--fps must be a positive number"),
    # a file where the output's folder would be made
    ({"--out": "image.png/x.json"}, "--out: cannot make the folder of"),
    ({"--overlay": "image.png/o.avi"}, "--overlay: cannot make the folder of"),
    ({"--init": "image.png"}, "not a text init file"),
    ({"--seed": "-1"}, "a seed must be an integer >= 0"),
])
def test_track_refuses_bad_options_before_tracking(files, capsys, change, message):
    import cv2

    folder, _ = files
    cv2.imwrite(str(folder / "image.png"), np.zeros((4, 4), dtype=np.uint8))
    options = {"--prior": "prior.npz", "--camera": "cam.json", "--init": "truth.json",
               "--out": "x.json", **change}
    argv = ["track", str(folder / "video.npy"), "--quiet", "--particles", "10"]
    for option, value in options.items():
        argv += [option, value if option in ("--fps", "--seed") else str(folder / value)]
    try:
        status = main(argv)
    except SystemExit as exit_:            # argparse's own errors
        status = exit_.code
    assert status == 2 and message in capsys.readouterr().err


def _track_ten_particles(folder, out):
    """Track the fixture's video at 30 fps, its rate, with 10 particles into ``out``."""
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--fps", "30", "--out", str(out), "--quiet"]) == 0


def test_a_camera_file_is_named_as_such_where_truth_is_expected(files, tmp_path, capsys):
    folder, rendering = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    capsys.readouterr()
    message = "cam.json: this is a camera file ('eigenwalk-camera'), not ground truth"
    assert main(["evaluate", str(out), str(folder / "cam.json")]) == 2
    assert message in capsys.readouterr().err
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "cam.json"),
                 "--out", str(tmp_path / "x.json"), "--quiet"]) == 2
    assert message in capsys.readouterr().err


def test_summary_line_puts_counts_in_their_number(files, tmp_path, capsys):
    folder, rendering = files
    base = ["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--fps", "30", "--out", str(tmp_path / "t.json"), "--quiet"]
    capsys.readouterr()
    assert main(base + ["--particles", "1"]) == 0
    assert f"tracked {rendering.frames.shape[0]} frames with 1 particle at" \
        in capsys.readouterr().out
    assert main(base + ["--particles", "2"]) == 0
    assert "with 2 particles at" in capsys.readouterr().out


def test_evaluate_writes_strict_json_for_frames_without_truth(files, tmp_path, capsys):
    folder, rendering = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    truth = json.loads((folder / "truth.json").read_text())
    truth["markers"][3] = [[None] * 3] * 15          # a frame whose markers are unknown
    (tmp_path / "truth.json").write_text(json.dumps(truth))
    capsys.readouterr()
    assert main(["evaluate", str(out), str(tmp_path / "truth.json"), "--out",
                 str(tmp_path / "m.json")]) == 0
    assert capsys.readouterr().out.rstrip().endswith(f"wrote {tmp_path / 'm.json'}")
    text = (tmp_path / "m.json").read_text()
    assert "NaN" not in text
    assert json.loads(text)["per_frame"]["marker_mm"][3] is None


def _other_camera(path):
    """Save a camera other than the fixture's at ``path``."""
    Camera.look_at(eye=(0.5, 1.0, 4.0), target=(0.2, 0.9, 0.0), size=(96, 72),
                   focal=110).save(path)


def test_evaluate_refuses_another_camera(files, tmp_path, capsys):
    folder, _ = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    _other_camera(tmp_path / "other.json")
    capsys.readouterr()
    assert main(["evaluate", str(out), str(folder / "truth.json"), "--camera",
                 str(tmp_path / "other.json")]) == 2
    assert "is not the camera" in capsys.readouterr().err
    assert main(["evaluate", str(out), str(folder / "truth.json"), "--camera",
                 str(folder / "cam.json")]) == 0


@pytest.mark.parametrize("camera", ["cam.json", [1, 2], 5])
def test_evaluate_refuses_a_truth_camera_that_is_no_object(files, tmp_path, capsys, camera):
    # it was passed over, and --camera taken unchecked
    folder, rendering = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    truth = json.loads((folder / "truth.json").read_text())
    truth["camera"] = camera
    (tmp_path / "truth.json").write_text(json.dumps(truth))
    capsys.readouterr()
    assert main(["evaluate", str(out), str(tmp_path / "truth.json"), "--camera",
                 str(folder / "cam.json")]) == 2
    assert (f"{tmp_path / 'truth.json'}: field 'camera' must be a camera's JSON object (as "
            f"--save-camera writes it), got {camera!r}") in capsys.readouterr().err


def test_evaluate_reads_camera_and_metadata_of_a_nested_truth(files, tmp_path, capsys):
    # the rate was read from a truth nested in a "truth" entry, but its camera and body
    # from the top level only: another camera and another body passed without a word
    folder, rendering = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    truth = json.loads((folder / "truth.json").read_text())
    truth["metadata"] = {"body": "someone taller",
                         "limb_lengths": [v * 1.1 for v in rendering.metadata["limb_lengths"]]}
    (tmp_path / "nested.json").write_text(json.dumps({"truth": truth}))
    _other_camera(tmp_path / "other.json")
    capsys.readouterr()
    assert main(["evaluate", str(out), str(tmp_path / "nested.json"), "--camera",
                 str(tmp_path / "other.json")]) == 2
    assert "is not the camera" in capsys.readouterr().err
    assert main(["evaluate", str(out), str(tmp_path / "nested.json")]) == 0
    assert "was rendered with 'someone taller'" in capsys.readouterr().err


def test_evaluate_refuses_a_truth_at_another_frame_rate(files, tmp_path, capsys):
    # equal frame counts, so before this was checked the frames were compared one by one
    folder, _ = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    truth = json.loads((folder / "truth.json").read_text())
    assert truth["fps"] == 30
    truth["fps"] = 60.0
    (tmp_path / "truth60.json").write_text(json.dumps(truth))
    capsys.readouterr()
    assert main(["evaluate", str(out), str(tmp_path / "truth60.json")]) == 2
    err = capsys.readouterr().err
    assert f"{out} was tracked at 30 fps but {tmp_path / 'truth60.json'} records 60 fps" in err
    assert main(["evaluate", str(out), str(folder / "truth.json")]) == 0


def test_track_with_background(files, capsys):
    folder, rendering = files
    np.save(folder / "background.npy", np.median(rendering.frames, axis=0))
    base = ["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--particles", "30", "--seed", "1", "--fps", "30", "--quiet"]
    results = {}
    for name, value in (("median", "median"), ("image", str(folder / "background.npy")),
                        ("none", None)):
        extra = [] if value is None else ["--background", value]
        assert main(base + extra + ["--out", str(folder / f"bg_{name}.json")]) == 0
        results[name] = TrackResult.load(folder / f"bg_{name}.json")
    np.testing.assert_array_equal(results["median"].states, results["image"].states)
    # a zero weight turns the term off again
    assert main(base + ["--background", "median", "--background-weight", "0",
                        "--out", str(folder / "bg_zero.json")]) == 0
    np.testing.assert_array_equal(TrackResult.load(folder / "bg_zero.json").states,
                                  results["none"].states)
    assert results["median"].metadata["background"] == "median"
    assert not np.array_equal(results["median"].log_likelihood, results["none"].log_likelihood)
    capsys.readouterr()
    assert main(base + ["--background", str(folder / "nope.png"),
                        "--out", str(folder / "x.json")]) == 2
    assert "nope.png" in capsys.readouterr().err


def test_track_with_moves(files, capsys):
    folder, _ = files
    base = ["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--particles", "30", "--seed", "1", "--fps", "30", "--quiet"]
    assert main(base + ["--moves", "2", "--move-scale", "0.5",
                        "--out", str(folder / "moves.json")]) == 0
    meta = TrackResult.load(folder / "moves.json").metadata
    assert meta["moves"] == 2 and meta["move_scale"] == 0.5
    assert len(meta["move_acceptance"]) == 11
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:          # refused by the argument parser
        main(base + ["--moves", "-1", "--out", str(folder / "x.json")])
    assert exit_.value.code == 2
    assert "argument --moves: the value must be an integer >= 0" in capsys.readouterr().err


def test_track_follows_a_swing_prior_unless_told_not_to(files, tmp_path):
    from test_learn_swing import _swing_prior

    folder, _ = files
    _swing_prior().save(tmp_path / "swing.npz")
    base = ["track", str(folder / "video.npy"), "--prior", str(tmp_path / "swing.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--particles", "20", "--seed", "1", "--fps", "30", "--quiet"]
    assert main(base + ["--out", str(tmp_path / "on.json")]) == 0
    assert main(base + ["--no-root-swing", "--out", str(tmp_path / "off.json")]) == 0
    on, off = (TrackResult.load(tmp_path / f"{k}.json") for k in ("on", "off"))
    assert on.metadata["root_swing"] is True and off.metadata["root_swing"] is False
    assert main(base[:-1] + ["--model", "random-walk", "--no-root-swing", "--quiet",
                             "--out", str(tmp_path / "x.json")]) == 2
    assert not np.allclose(on.rotation, off.rotation)
    # check-posterior rebuilds the model with the run's choice
    from eigenwalk.cli.check_posterior import rebuild_model

    for result, follows in ((on, True), (off, False)):
        model = rebuild_model(result, prior_path=str(tmp_path / "swing.npz"),
                              camera_path=str(folder / "cam.json"), skeleton_path=None)
        rotation = model.pose(result.states)[2]
        np.testing.assert_allclose(rotation, result.rotation, atol=1e-12)
        assert np.allclose(rotation, result.states[:, -3:]) is not follows


def test_track_refuses_an_overlay_it_could_not_write_before_tracking(files, tmp_path, capsys):
    # An odd-sized overlay failed after the whole run, with the track already written.
    folder, rendering = files
    np.save(tmp_path / "odd.npy", rendering.frames[:, :71, :95])
    Camera.look_at(eye=(0.2, 1.0, 4.0), target=(0.2, 0.9, 0.0), size=(95, 71),
                   focal=110).save(tmp_path / "odd.json")
    status = main(["track", str(tmp_path / "odd.npy"), "--prior", str(folder / "prior.npz"),
                   "--camera", str(tmp_path / "odd.json"), "--init", str(folder / "truth.json"),
                   "--out", str(tmp_path / "t.json"), "--overlay", str(tmp_path / "o.avi"),
                   "--particles", "10", "--quiet"])
    assert status == 2 and "even width and height, got 95x71" in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()


def test_track_writes_its_overlay_into_a_folder_it_makes(files, tmp_path, capsys):
    # the overlay's check refused a folder not made yet ("the folder of ... does not exist")
    folder, _ = files
    overlay = tmp_path / "new" / "o.webm"
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--out", str(tmp_path / "t.json"), "--overlay", str(overlay),
                 "--particles", "10", "--quiet"]) == 0
    assert read_video(overlay)[0].shape[:3] == (12, 72, 96)


def test_a_body_other_than_the_rendered_one_is_pointed_out(files, tmp_path, capsys):
    # The truth file records the body it was rendered with; tracking and scoring another
    # (the default adult for a CMU subject's video) adds tens of millimetres unseen.
    import json as json_

    folder, rendering = files
    truth = json_.loads((folder / "truth.json").read_text())
    lengths = rendering.metadata["limb_lengths"]
    truth["metadata"] = {"body": "default", "limb_lengths": lengths}
    (tmp_path / "same.json").write_text(json_.dumps(truth))
    truth["metadata"] = {"body": "someone taller", "limb_lengths": [v * 1.1 for v in lengths]}
    (tmp_path / "truth.json").write_text(json_.dumps(truth))
    out = tmp_path / "t.json"
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(tmp_path / "truth.json"),
                 "--particles", "10", "--fps", "30", "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "rendered with body 'someone taller'" in err and "--skeleton" in err
    assert main(["evaluate", str(out), str(tmp_path / "truth.json")]) == 0
    assert "was tracked with body 'default'" in capsys.readouterr().err
    # the body it was rendered with: no note
    assert main(["evaluate", str(out), str(tmp_path / "same.json")]) == 0
    assert "note" not in capsys.readouterr().err



@pytest.mark.parametrize("bad", [["a"], [None], "long", [[0.3]]])
def test_limb_lengths_that_are_no_numbers_are_told_naming_the_file(files, tmp_path, capsys,
                                                                   bad):
    """limb_lengths holding "a" or null made the comparison of bodies raise numpy's or
    Python's own error (an internal error, exit 3) in evaluate, for the track's and the
    truth's, and in track, for --init's. They only feed a note comparing the bodies, so
    the command goes on without the comparison and says why."""
    folder, rendering = files
    out = tmp_path / "track.json"
    _track_ten_particles(folder, out)
    lengths = rendering.metadata["limb_lengths"]
    bad_lengths = bad if not isinstance(bad, list) else bad + lengths[len(bad):]
    track = json.loads(out.read_text())
    track["metadata"]["limb_lengths"] = bad_lengths
    (tmp_path / "bad_track.json").write_text(json.dumps(track))
    truth = json.loads((folder / "truth.json").read_text())
    truth["metadata"] = {"body": "default", "limb_lengths": lengths}
    (tmp_path / "truth.json").write_text(json.dumps(truth))
    truth["metadata"]["limb_lengths"] = bad_lengths
    (tmp_path / "bad_truth.json").write_text(json.dumps(truth))
    capsys.readouterr()
    message = "metadata 'limb_lengths' must be a list of numbers (metres)"
    told = "the bodies are not compared"
    assert main(["evaluate", str(tmp_path / "bad_track.json"), str(tmp_path / "truth.json")]) == 0
    assert f"{tmp_path / 'bad_track.json'}: {message}, got {bad_lengths!r}: {told}" in \
        capsys.readouterr().err
    assert main(["evaluate", str(out), str(tmp_path / "bad_truth.json")]) == 0
    assert f"{tmp_path / 'bad_truth.json'}: {message}, got {bad_lengths!r}: {told}" in \
        capsys.readouterr().err
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(tmp_path / "bad_truth.json"),
                 "--particles", "10", "--fps", "30", "--out", str(tmp_path / "t.json"),
                 "--quiet"]) == 0
    assert f"{tmp_path / 'bad_truth.json'}: {message}, got {bad_lengths!r}: {told}" in \
        capsys.readouterr().err


@pytest.mark.parametrize("change, message", [
    ({"--overlay": "video.avi"}, "--overlay 'VIDEO' is also the video"),
    ({"--out": "prior.npz"}, "--out 'PRIOR' is also --prior"),
    ({"--out": "folder"}, "is a folder; give a file name"),
    ({"--overlay": "o.xyz"}, "videos are written with a video container's suffix"),
    # (a .webm overlay failed to open with MJPG, the default then: written with VP80 now)
    ({"--overlay": "o.mpg"}, "videos are not written as .mpg"),
    ({"--overlay": "o.npy"}, "not .npy"),
])
def test_track_refuses_outputs_that_would_destroy_inputs(files, tmp_path, capsys, change,
                                                         message):
    folder, rendering = files
    np.save(tmp_path / "video.npy", rendering.frames)
    (tmp_path / "video.avi").write_bytes(b"")   # the same name as the overlay wanted
    (tmp_path / "folder").mkdir()
    options = {"--prior": str(folder / "prior.npz"), "--camera": str(folder / "cam.json"),
               "--init": str(folder / "truth.json"), "--out": str(tmp_path / "t.json")}
    for option, value in change.items():
        options[option] = {"video.avi": str(tmp_path / "video.npy"),
                           "prior.npz": str(folder / "prior.npz")}.get(
            value, str(tmp_path / value))
    argv = ["track", str(tmp_path / "video.npy"), "--particles", "10", "--quiet"]
    for option, value in options.items():
        argv += [option, value]
    assert main(argv) == 2
    expected = message.replace("'VIDEO'", repr(str(tmp_path / "video.npy"))).replace(
        "'PRIOR'", repr(str(folder / "prior.npz")))
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()


def test_evaluate_and_check_posterior_refuse_outputs_over_inputs(files, tmp_path, capsys):
    folder, _ = files
    track = tmp_path / "t.json"
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--fps", "30", "--out", str(track), "--quiet",
                 "--keep-particles", "1", "2"]) == 0
    before = track.read_bytes()
    capsys.readouterr()
    assert main(["check-posterior", str(track), "--frame", "2", "--out", str(track),
                 "--quiet"]) == 2
    assert f"--out {str(track)!r} is also the track file" in capsys.readouterr().err
    assert track.read_bytes() == before
    assert main(["evaluate", str(track), str(folder / "truth.json"), "--out",
                 str(track / "m.json")]) == 2
    captured = capsys.readouterr()
    assert f"--out: cannot make the folder of {str(track / 'm.json')!r}: {str(track)!r} is " \
        "not a folder" in captured.err and "mean_marker_mm" not in captured.out
    # a missing folder is made, as learn, fill and demo make theirs
    assert main(["evaluate", str(track), str(folder / "truth.json"), "--out",
                 str(tmp_path / "absent" / "deeper" / "m.json")]) == 0
    assert "mean_marker_mm" in json.loads((tmp_path / "absent" / "deeper" / "m.json")
                                          .read_text())


def test_the_photograph_a_video_was_rendered_over_is_its_background(files, tmp_path):
    # render fits the photo to the frame (scaled to cover, centre-cropped); track took it
    # as it was and refused it for its size.
    import cv2

    from eigenwalk.cli.track import read_background
    from eigenwalk.render import load_background

    photo = tmp_path / "photo.png"
    cv2.imwrite(str(photo), np.random.default_rng(0).integers(0, 256, (300, 500),
                                                             dtype=np.uint8))
    np.testing.assert_array_equal(read_background(str(photo), (96, 72)),
                                  load_background(photo, (96, 72)))
    assert read_background(str(photo)).shape == (300, 500)


def test_an_empty_npy_background_is_a_parse_error(tmp_path):
    # numpy's bare EOFError escaped: 'eigenwalk track' crashed with status 3
    from eigenwalk.cli.track import read_background

    path = tmp_path / "empty.npy"
    path.write_bytes(b"")
    with pytest.raises(ParseError, match="empty file, not a .npy array") as info:
        read_background(str(path), (96, 72))
    assert info.value.path == str(path)


@pytest.mark.parametrize("image, match", [
    (np.zeros((3, 3)), r"has shape \(3, 3\) but the camera expects"),
    (np.full((72, 96), np.nan), "contains NaN"),
])
def test_a_bad_background_is_named(tmp_path, image, match):
    # the tracker's check said "background has shape (3, 3)", without the file
    from eigenwalk.cli.track import read_background

    path = tmp_path / "bg.npy"
    np.save(path, image)
    with pytest.raises(InputError, match=f"^--background {re.escape(str(path))} {match}"):
        read_background(str(path), (96, 72))


def test_check_posterior_refuses_another_kind_of_background(files, tmp_path, capsys):
    folder, rendering = files
    track = tmp_path / "t.json"
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--fps", "30", "--background", "median",
                 "--keep-particles", "1", "2", "--out", str(track), "--quiet"]) == 0
    np.save(tmp_path / "bg.npy", np.median(rendering.frames, axis=0))
    capsys.readouterr()
    assert main(["check-posterior", str(track), "--frame", "2", "--background",
                 str(tmp_path / "bg.npy"), "--out", str(tmp_path / "c.json"),
                 "--quiet"]) == 2
    assert "tracked with the median as its background" in capsys.readouterr().err


def _image_background_track(files, folder):
    """A track file of a run tracked over an image background, beside that image, its
    metadata 'background' rewritten to the image's relative name (another tool's, or
    files moved together: 'eigenwalk track' records the absolute path)."""
    import cv2

    video, rendering = files
    cv2.imwrite(str(folder / "bg.png"), np.median(rendering.frames, axis=0).astype(np.uint8))
    track = folder / "t.json"
    assert main(["track", str(video / "video.npy"), "--prior", str(video / "prior.npz"),
                 "--camera", str(video / "cam.json"), "--init", str(video / "truth.json"),
                 "--particles", "10", "--fps", "30", "--background", str(folder / "bg.png"),
                 "--keep-particles", "1", "2", "--out", str(track), "--quiet"]) == 0
    data = json.loads(track.read_text())
    assert data["metadata"]["background"] == str(folder / "bg.png")
    data["metadata"]["background"] = "bg.png"
    track.write_text(json.dumps(data))
    return track


def test_check_posterior_finds_a_relative_background_next_to_the_track_file(
        files, tmp_path, capsys, monkeypatch):
    # The recorded video, camera and prior were looked for next to the track file when
    # not found from the current folder, the background image from the current folder
    # only: "pass it as --background", although it lay beside the track file.
    folder = tmp_path / "run"
    folder.mkdir()
    track = _image_background_track(files, folder)
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    # the output named as the run's image is refused: the image is the one beside the track
    assert main(["check-posterior", str(track), "--frame", "2", "--plot",
                 str(folder / "bg.png"), "--out", str(tmp_path / "c.json"), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert f"--plot {str(folder / 'bg.png')!r} is also the run's background" in error
    status = main(["check-posterior", str(track), "--frame", "2", "--steps", "2",
                   "--out", str(tmp_path / "c.json"), "--quiet"])
    assert "pass it as --background" not in capsys.readouterr().err
    assert status in (0, 1, 4) and (tmp_path / "c.json").exists()


def test_check_posterior_refuses_a_non_string_background_before_reading_the_video(
        files, tmp_path, capsys):
    # it was refused only after the skeleton and prior checks and the whole video's read:
    # a missing video was blamed first, the malformed entry then after minutes on a long one
    track = _image_background_track(files, tmp_path)
    data = json.loads(track.read_text())
    data["metadata"]["background"] = 5
    track.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["check-posterior", str(track), "--frame", "2", "--video",
                 str(tmp_path / "absent.npy"), "--out", str(tmp_path / "c.json"),
                 "--quiet"]) == 2
    error = capsys.readouterr().err
    assert ("the track file's metadata 'background' must be null, \"median\", \"image\" or "
            "the path of an image, got 5") in error
    assert "absent.npy" not in error


def test_a_frame_array_is_tracked_at_the_rate_of_its_truth_file(files, tmp_path, capsys):
    # A .npy video has no frame rate; the prior's 120 frames/s (a quarter of the gait's
    # real speed per frame here) had been used although the truth file states 30.
    folder, rendering = files
    out = tmp_path / "t.json"
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--out", str(out), "--quiet"]) == 0
    assert "tracking at the rate of" in capsys.readouterr().err
    result = TrackResult.load(out)
    assert result.metadata["video_fps"] == rendering.fps == 30
    assert result.metadata["fps"] == 30


@pytest.mark.parametrize("extra, message", [
    (["--move-scale", "0.5"], "--move-scale sets the proposal of --moves K"),
    (["--n-keep", "5"], "--n-keep thins the clouds of --keep-particles"),
])
def test_options_of_absent_options_are_refused(files, tmp_path, capsys, extra, message):
    # they were accepted and did nothing
    folder, _ = files
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--out", str(tmp_path / "t.json"), "--quiet",
                 *extra]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("extra, message", [
    # the library's names were shown, after the video and prior were read
    (["--background", "median", "--background-weight", "-1"],
     "argument --background-weight: the value must be a finite number >= 0, got -1"),
    (["--moves", "1", "--move-scale", "-1"],
     "argument --move-scale: the value must be a finite number > 0, got -1"),
    (["--moves", "1", "--move-scale", "nan"],
     "argument --move-scale: the value must be a finite number > 0, got nan"),
    # overflowed the translation to inf once set up (or tracked with overflow warnings)
    (["--stride-length", "1e308"], "argument --stride-length: a stride is at most 10 metres"),
    (["--stride-length", "140"], "argument --stride-length: a stride is at most 10 metres"),
])
def test_bad_values_are_refused_by_their_option_at_parsing(files, tmp_path, capsys, extra,
                                                           message):
    folder, _ = files
    with pytest.raises(SystemExit) as exit_:
        main(_track_argv(folder, folder / "video.npy", tmp_path / "t.json", *extra))
    assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()


def test_an_overlay_not_named_as_a_video_is_refused_by_its_option(files, tmp_path, capsys):
    # the message named the file only: "'ov.json': videos are written with ..."
    folder, _ = files
    assert main(_track_argv(folder, folder / "video.npy", tmp_path / "t.json", "--overlay",
                            str(tmp_path / "ov.json"))) == 2
    assert (f"--overlay: {str(tmp_path / 'ov.json')!r}: videos are written with a video "
            "container's suffix") in capsys.readouterr().err


def test_keep_particles_before_the_video_says_where_to_put_it(files, tmp_path, capsys):
    # "--keep-particles 4 5 video.npy" took the video for a frame: "invalid int value"
    folder, _ = files
    argv = _track_argv(folder, folder / "video.npy", tmp_path / "t.json")
    video = argv.pop(1)
    with pytest.raises(SystemExit) as exit_:
        main(argv[:1] + ["--keep-particles", "4", "5", video] + argv[1:])
    error = capsys.readouterr().err
    assert exit_.value.code == 2
    assert f"argument --keep-particles: expected frame indices, got {video!r}" in error
    assert "give the video before it" in error and "--keep-particles=4,5" in error
    # the frames, separated by commas or spaces
    for kept in (["--keep-particles=4,5"], ["--keep-particles", "4,5"],
                 ["--keep-particles", "4", "5"]):
        assert main(argv[:1] + [video] + argv[1:] + ["--particles", "10", *kept]) == 0
        assert set(TrackResult.load(tmp_path / "t.json").particle_sets) == {4, 5}


def test_track_notes_a_doubtful_frame_rate(files, tmp_path, capsys, monkeypatch):
    """A container's rate was used unchecked: a 30 fps walk stated at 1000 fps (as
    browsers' WebM files are) tracked at 866 mm against 71, silently (a review)."""
    from eigenwalk.render import write_video

    folder, rendering = files
    monkeypatch.chdir(tmp_path)
    # a relative name with a colon: FFmpeg took "cam1:" for a protocol and failed
    write_video("cam1:walk.avi", rendering.frames, 1000.0, codec="FFV1")
    common = ["--prior", str(folder / "prior.npz"), "--camera", str(folder / "cam.json"),
              "--particles", "10", "--quiet", "--out", str(tmp_path / "t.json")]
    assert main(["track", "cam1:walk.avi", "--init", str(folder / "truth.json"),
                 *common]) == 0
    assert ("states 1000 frames/s but " + str(folder / "truth.json") + " 30"
            in capsys.readouterr().err)
    init = tmp_path / "init.json"
    truth = json.loads((folder / "truth.json").read_text())
    init.write_text(json.dumps({k: truth[k][0] for k in ("angles", "translation",
                                                          "rotation")}))
    assert main(["track", "cam1:walk.avi", "--init", str(init), *common]) == 0
    assert "states 1000 frames/s, no camera's rate" in capsys.readouterr().err
    assert TrackResult.load(tmp_path / "t.json").metadata["video_fps"] == 1000.0
    assert main(["track", "cam1:walk.avi", "--init", str(init), "--fps", "30",
                 *common]) == 0
    assert "note" not in capsys.readouterr().err


def _small_track(files, out):
    folder, _ = files
    _track_ten_particles(folder, out)


def test_evaluate_reads_a_truth_file_in_its_own_marker_and_angle_order(files, tmp_path,
                                                                        capsys):
    folder, _ = files
    out = tmp_path / "track.json"
    _small_track(files, out)
    capsys.readouterr()
    assert main(["evaluate", str(out), str(folder / "truth.json"), "--camera",
                 str(folder / "cam.json")]) == 0
    want = capsys.readouterr().out
    truth = json.loads((folder / "truth.json").read_text())
    for names, keys in (("marker_names", ("markers", "markers_2d")),
                        ("angle_names", ("angles",))):
        truth[names] = truth[names][::-1]
        for key in keys:
            truth[key] = [frame[::-1] for frame in truth[key]]
    (tmp_path / "reversed.json").write_text(json.dumps(truth))
    assert main(["evaluate", str(out), str(tmp_path / "reversed.json"), "--camera",
                 str(folder / "cam.json")]) == 0
    assert capsys.readouterr().out == want
    truth["marker_names"][0] = "nose"
    (tmp_path / "odd.json").write_text(json.dumps(truth))
    assert main(["evaluate", str(out), str(tmp_path / "odd.json")]) == 2
    assert "'marker_names' must name each of" in capsys.readouterr().err


def test_evaluate_gives_no_2d_error_for_markers_behind_the_camera(files, tmp_path, capsys):
    folder, _ = files
    out = tmp_path / "track.json"
    _small_track(files, out)
    data = json.loads(out.read_text())
    camera = Camera.load(folder / "cam.json")
    # the truth mirrored through the camera centre projects onto the truth itself
    truth = np.array(json.loads((folder / "truth.json").read_text())["markers"])
    data["markers"] = (2 * camera.center - truth).tolist()
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert main(["evaluate", str(out), str(folder / "truth.json"), "--camera",
                 str(folder / "cam.json")]) == 0
    printed = capsys.readouterr()
    assert "behind the camera" in printed.err and "mean_marker_px" not in printed.out


def test_track_refuses_an_init_rotation_in_degrees_naming_the_file(files, tmp_path, capsys):
    folder, _ = files
    truth = json.loads((folder / "truth.json").read_text())
    init = {"angles": truth["angles"][0], "translation": truth["translation"][0],
            "rotation": [0.0, 90.0, 0.0]}
    (tmp_path / "init.json").write_text(json.dumps(init))
    capsys.readouterr()
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(tmp_path / "init.json"),
                 "--particles", "10", "--fps", "30", "--out", str(tmp_path / "t.json"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "init.json" in err and "rotation must be radians" in err


def _track_argv(folder, video, out, *extra):
    return ["track", str(video), "--prior", str(folder / "prior.npz"), "--camera",
            str(folder / "cam.json"), "--init", str(folder / "truth.json"), "--particles", "40",
            "--seed", "3", "--fps", "30", "--out", str(out), "--quiet", *extra]


def test_track_reads_the_video_as_it_tracks(files, tmp_path):
    """The command read every frame before tracking: 5.5 GB for ten minutes at 640x480.
    Its peak memory now does not grow with the video's length."""
    import tracemalloc

    folder, rendering = files
    camera = Camera.look_at(eye=(0.2, 1.0, 4.0), target=(0.2, 0.9, 0.0), size=(320, 240),
                            focal=360)
    camera.save(tmp_path / "cam.json")
    for name in ("prior.npz", "truth.json"):
        (tmp_path / name).write_bytes((folder / name).read_bytes())
    noise = np.random.default_rng(0).integers(0, 256, (160, 240, 320), dtype=np.uint8)
    peaks = {}
    for n in (40, 160):
        np.save(tmp_path / f"v{n}.npy", noise[:n])
        argv = _track_argv(tmp_path, tmp_path / f"v{n}.npy", tmp_path / f"t{n}.json",
                           "--particles", "10", "--overlay", str(tmp_path / f"o{n}.avi"))
        tracemalloc.start()
        try:
            assert main(argv) == 0
            peaks[n] = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    # 120 more frames are 9.2 MB; the track's own series grow by some 0.1 MB
    assert peaks[160] - peaks[40] < 1e6, peaks


def test_streamed_track_equals_the_whole_video_tracked(files, tmp_path):
    # The command's passes over the file (median, frames, overlay) give the track of the
    # frames read whole, as CyclicTracker.track takes them.
    from eigenwalk.cli.track import DEFAULT_MOVE_SCALE, DEFAULT_N_KEEP
    from eigenwalk.prior import CyclicPrior
    from eigenwalk.render import read_truth, read_video
    from eigenwalk.tracking import CyclicTracker, LikelihoodParams

    folder, rendering = files
    video = tmp_path / "video.avi"
    write_video(video, rendering.frames, 30.0, codec="MJPG")
    out = tmp_path / "track.json"
    assert main(_track_argv(folder, video, out, "--background", "median",
                            "--keep-particles", "4", "11")) == 0
    streamed = TrackResult.load(out)
    truth, camera, _ = read_truth(folder / "truth.json")
    tracker = CyclicTracker(CyclicPrior.load(folder / "prior.npz"), Body.default(), camera,
                            fps=30.0, n_particles=40, rng=3, background="median",
                            likelihood=LikelihoodParams(anchor=0.0), keep_particles=(4, 11),
                            n_keep=DEFAULT_N_KEEP, move_scale=DEFAULT_MOVE_SCALE)
    init = tracker.initial_state(truth.angles[0], truth.translation[0], truth.rotation[0])
    whole = tracker.track(read_video(video)[0], init, quiet=True)
    for key in ("states", "markers", "ess", "log_likelihood"):
        np.testing.assert_array_equal(getattr(streamed, key), getattr(whole, key))
    for frame in (4, 11):
        np.testing.assert_array_equal(streamed.particle_sets[frame].particles,
                                      whole.particle_sets[frame].particles)


def test_track_of_a_video_shorter_than_its_container_states(files, tmp_path, capsys):
    # The container's count serves the progress bar and the --keep-particles check until
    # the frames are read; a truncated file's frames are fewer.
    folder, rendering = files
    frames = np.concatenate([rendering.frames] * 4)
    whole = tmp_path / "whole.avi"
    write_video(whole, frames, 30.0, codec="MJPG")
    cut = tmp_path / "cut.avi"
    data = whole.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    # a frame it never reached threw the finished run away (status 2, no track file):
    # the track is saved, with the clouds of the frames read, and a warning names the rest
    status = main(_track_argv(folder, cut, tmp_path / "t.json", "--keep-particles", "3",
                              "47"))
    assert status == 0
    error = capsys.readouterr().err
    # the command prints the warning as a line of its own
    assert "eigenwalk track: warning: " in error
    assert "frames decoded of the 48 the container states" in error
    assert "--keep-particles [47]" in error and "its container states 48" in error
    assert "the particle clouds of those frames are not kept; the track is saved" in error
    result = TrackResult.load(tmp_path / "t.json")
    assert 3 < result.n_frames < 48 and set(result.particle_sets) == {3}


@pytest.mark.parametrize("token, message", [
    ("NaN", "NaN is not JSON"),
    ("1e400", r"the number 1e400 at translation\[0\] is beyond the range of a float")])
def test_an_init_file_is_strict_json(files, tmp_path, token, message):
    # NaN and 1e400 (inf) were read, and refused later as no finite pose
    from eigenwalk.cli.track import read_init

    folder, _ = files
    truth = json.loads((folder / "truth.json").read_text())
    pose = {"angles": truth["angles"][0], "translation": ["@", 0, 0],
            "rotation": truth["rotation"][0]}
    (tmp_path / "init.json").write_text(json.dumps(pose).replace('"@"', token))
    with pytest.raises(ParseError, match=f"init.json: not valid JSON: {message}"):
        read_init(tmp_path / "init.json")


def test_an_init_file_is_read_by_its_angle_names_and_holds_numbers(files, tmp_path):
    # the columns were taken as they stood, whatever angle_names said (a format review)
    from eigenwalk.body import BODY_ANGLES
    from eigenwalk.cli.track import read_init

    folder, _ = files
    truth = json.loads((folder / "truth.json").read_text())
    angles = np.array(truth["angles"][0])
    order = list(range(19))
    order[0], order[-1] = order[-1], order[0]
    swapped = {"angles": angles[order].tolist(), "angle_names": [BODY_ANGLES[i] for i in order],
               "translation": truth["translation"][0], "rotation": truth["rotation"][0]}
    (tmp_path / "init.json").write_text(json.dumps(swapped))
    np.testing.assert_array_equal(read_init(tmp_path / "init.json")[0], angles)
    # text and booleans are no numbers (numpy read "0.1" and true as 0.1 and 1.0)
    for key, value in (("angles", ["0.1"] * 19), ("translation", [True, 0, 0])):
        (tmp_path / "bad.json").write_text(json.dumps({**swapped, key: value,
                                                       "angle_names": BODY_ANGLES}))
        with pytest.raises(ParseError, match=f"bad.json: field '{key}' must be numbers"):
            read_init(tmp_path / "bad.json")
    # the readers' one wording (this one said "missing field 'rotation'")
    (tmp_path / "bad.json").write_text(json.dumps({"angles": swapped["angles"]}))
    with pytest.raises(ParseError, match="bad.json: init file is missing field.s. "
                                         "'translation', 'rotation'$"):
        read_init(tmp_path / "bad.json")


def test_an_init_file_with_a_typo_of_angle_names_is_refused(files, tmp_path):
    # "angle_name" was read past, so the angles were taken in the file's order
    from eigenwalk.body import BODY_ANGLES
    from eigenwalk.cli.track import read_init

    folder, _ = files
    truth = json.loads((folder / "truth.json").read_text())
    pose = {"angles": truth["angles"][0], "angle_name": list(BODY_ANGLES),
            "translation": truth["translation"][0], "rotation": truth["rotation"][0],
            "clicked_by": "someone"}
    (tmp_path / "init.json").write_text(json.dumps(pose))
    with pytest.raises(ParseError, match="init.json: init file has unknown field.s. "
                                         "'angle_name'.*did you mean 'angle_names'"):
        read_init(tmp_path / "init.json")
    del pose["angle_name"]
    (tmp_path / "init.json").write_text(json.dumps(pose))
    np.testing.assert_array_equal(read_init(tmp_path / "init.json")[0], truth["angles"][0])


def test_stride_length_option_reaches_the_tracker(files, tmp_path, capsys):
    # a prior learned without the root's translation has no stride, and the only remedy
    # was Python's CyclicTracker(stride_length=...)
    folder, _ = files
    prior = small_prior()
    stride_less = CyclicPrior(prior.mean, prior.components, prior.singular_values,
                              prior.coef_std, prior.names, fps=prior.fps,
                              mean_period=prior.mean_period)
    stride_less.save(tmp_path / "prior.npz")
    argv = ["track", str(folder / "video.npy"), "--prior", str(tmp_path / "prior.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--particles", "20", "--seed", "3", "--fps", "30", "--quiet"]
    assert main(argv + ["--out", str(tmp_path / "a.json")]) == 2
    assert "eigenwalk track --stride-length" in capsys.readouterr().err
    assert main(argv + ["--out", str(tmp_path / "b.json"), "--stride-length", "1.1"]) == 0
    result = TrackResult.load(tmp_path / "b.json")
    assert result.metadata["stride_length"] == 1.1
    random_walk = [a for a in argv if a not in ("--prior", str(tmp_path / "prior.npz"))]
    assert main(random_walk + ["--out", str(tmp_path / "c.json"), "--stride-length", "1.1",
                               "--model", "random-walk"]) == 2
    assert "--stride-length applies to --model cyclic only" in capsys.readouterr().err


def test_an_fps_that_the_truth_states_otherwise_gets_a_note(files, tmp_path, capsys):
    # "--fps 120" for a 30 frames/s video tracked at 120 without a word
    folder, _ = files
    argv = ["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
            "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
            "--particles", "10", "--seed", "3", "--quiet"]
    assert main(argv + ["--fps", "120", "--out", str(tmp_path / "a.json")]) == 0
    assert (f"eigenwalk track: note: --fps 120 but {folder / 'truth.json'} states 30; "
            "tracking at 120 frames/s") in capsys.readouterr().err
    assert main(argv + ["--fps", "30", "--out", str(tmp_path / "b.json")]) == 0
    assert "note" not in capsys.readouterr().err


@pytest.mark.parametrize("command", ["track", "render", "evaluate", "learn"])
def test_json_outputs_must_be_named_json(files, tmp_path, capsys, command):
    # "track --out track.npz" wrote JSON under a name that .npz readers refuse
    folder, _ = files
    argv = {
        "track": ["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                  "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                  "--out", str(tmp_path / "track.npz")],
        "render": ["render", "--prior", str(folder / "prior.npz"), "--frames", "2",
                   "--out", str(tmp_path / "v.avi"), "--truth", str(tmp_path / "t.csv")],
        "evaluate": ["evaluate", str(folder / "track.json"), str(folder / "truth.json"),
                     "--out", str(tmp_path / "m.txt")],
        "learn": ["learn", str(folder), "--out", str(tmp_path / "p.npz"), "--report",
                  str(tmp_path / "r.yaml")],
    }[command]
    assert main(argv + ["--quiet"] if command != "evaluate" else argv) == 2
    assert "give it a name ending in .json" in capsys.readouterr().err


def test_evaluate_with_its_files_swapped_says_so(files, capsys):
    folder, _ = files
    assert main(["evaluate", str(folder / "truth.json"), str(folder / "truth.json")]) == 2
    assert ("it is a ground-truth file (eigenwalk evaluate takes the track first, then "
            "the truth)") in capsys.readouterr().err


def test_a_frame_array_with_swapped_axes_is_named_so(files, tmp_path, capsys):
    folder, rendering = files
    np.save(tmp_path / "t.npy", rendering.frames.swapaxes(1, 2))
    assert main(["track", str(tmp_path / "t.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--out", str(tmp_path / "t.json"), "--quiet"]) == 2
    assert "are 72x96 pixels but the camera" in (err := capsys.readouterr().err)
    assert "a frame array is (T, H, W): are its axes swapped?" in err


@pytest.fixture(scope="module")
def kept(files, tmp_path_factory):
    """A run tracked with its particle sets at frames 1 and 2, from inputs of its own
    folder (so that a check-posterior that wrote over one would spoil no other test)."""
    source, _ = files
    folder = tmp_path_factory.mktemp("kept")
    for name in ("video.npy", "prior.npz", "cam.json", "truth.json"):
        (folder / name).write_bytes((source / name).read_bytes())
    assert main(["track", str(folder / "video.npy"), "--prior", str(folder / "prior.npz"),
                 "--camera", str(folder / "cam.json"), "--init", str(folder / "truth.json"),
                 "--particles", "10", "--fps", "30", "--out", str(folder / "t.json"),
                 "--quiet", "--keep-particles", "1", "2"]) == 0
    return folder


def _check(track, out, *extra):
    return main(["check-posterior", str(track), "--frame", "2", "--out", str(out),
                 "--steps", "10", "--quiet", *extra])


def test_check_posterior_refuses_outputs_over_the_inputs_its_track_file_records(
        kept, tmp_path, capsys):
    # the paths came from the track file's metadata after the outputs were checked
    # against the options only: --out camera.json replaced the run's camera
    camera = kept / "cam.json"
    before = camera.read_bytes()
    assert _check(kept / "t.json", camera) == 2
    assert (f"--out {str(camera)!r} is also the run's camera (the track file's metadata "
            "'camera'); give another file name") in capsys.readouterr().err
    assert camera.read_bytes() == before
    # the chain is HDF5 whatever its name: over the prior, it was refused by h5py only
    # after the MCMC run, if at all
    assert _check(kept / "t.json", tmp_path / "c.json", "--hdf5", str(kept / "prior.npz")) == 2
    assert (f"--hdf5 {str(kept / 'prior.npz')!r}: the file written is HDF5; give it a name "
            "ending in .h5, .hdf5, .hdf, .he5") in capsys.readouterr().err
    assert not (tmp_path / "c.json").exists()


def test_check_posterior_refuses_a_body_other_than_the_runs(kept, tmp_path, capsys):
    # the run's body is recorded by its limb lengths; the default one was rebuilt silently
    data = json.loads((kept / "t.json").read_text())
    data["metadata"]["body"] = "someone taller"
    data["metadata"]["limb_lengths"] = [1.1 * v for v in data["metadata"]["limb_lengths"]]
    (tmp_path / "t.json").write_text(json.dumps(data))
    assert _check(tmp_path / "t.json", tmp_path / "c.json") == 2
    error = capsys.readouterr().err
    assert ("the default body (no --skeleton, and the track file's metadata has no "
            "'skeleton'): its limbs differ by up to") in error
    assert "the body the run was tracked with ('someone taller'" in error
    assert not (tmp_path / "c.json").exists()


def test_check_posterior_refuses_a_prior_of_another_size(kept, tmp_path, capsys):
    # 'center must have shape (5,), got (7,)', from inside the model
    small_prior(q=2).save(tmp_path / "q2.npz")
    small_prior(T=30).save(tmp_path / "t30.npz")
    assert _check(kept / "t.json", tmp_path / "c.json", "--prior", str(tmp_path / "q2.npz")) == 2
    assert (f"--prior {str(tmp_path / 'q2.npz')!r} has 2 components but the run's state has "
            "3 (c0, c1, c2): give the prior the run was tracked with"
            ) in capsys.readouterr().err
    assert _check(kept / "t.json", tmp_path / "c.json", "--prior",
                  str(tmp_path / "t30.npz")) == 2
    assert (f"--prior {str(tmp_path / 't30.npz')!r} has 30 samples per cycle but the run's "
            "prior had 24 (the track file's metadata 'prior_n_samples')"
            ) in capsys.readouterr().err


def test_check_posterior_refuses_a_camera_or_video_of_another_size(kept, tmp_path, capsys):
    # "frame_prev has shape (72, 96) but the camera expects ...", from the likelihood
    camera = Camera.load(kept / "cam.json")
    Camera(np.diag([2.0, 2.0, 1.0]) @ camera.K, camera.R, camera.t, (192, 144)).save(
        tmp_path / "big.json")
    assert _check(kept / "t.json", tmp_path / "c.json", "--camera",
                  str(tmp_path / "big.json")) == 2
    assert (f"the run's video {str(kept / 'video.npy')!r} (the track file's metadata "
            f"'video') is 96x72 pixels but --camera {str(tmp_path / 'big.json')!r} is "
            "192x144: give the run's video and camera") in capsys.readouterr().err
    np.save(tmp_path / "big.npy", np.zeros((12, 144, 192), dtype=np.uint8))
    assert _check(kept / "t.json", tmp_path / "c.json", "--video",
                  str(tmp_path / "big.npy")) == 2
    assert (f"--video {str(tmp_path / 'big.npy')!r} is 192x144 pixels but the run's camera "
            f"{str(kept / 'cam.json')!r} (the track file's metadata 'camera') is 96x72"
            ) in capsys.readouterr().err
    # and one of fewer frames is named by its option too (it was "X has 5 frames, ...")
    np.save(tmp_path / "short.npy", np.load(kept / "video.npy")[:5])
    assert _check(kept / "t.json", tmp_path / "c.json", "--video",
                  str(tmp_path / "short.npy")) == 2
    assert (f"--video {str(tmp_path / 'short.npy')!r} has 5 frames, the track has 12: give "
            "the run's video") in capsys.readouterr().err


def test_check_posterior_warns_of_an_input_other_than_the_runs(kept, tmp_path, capsys):
    # a prior of the same size learned otherwise was taken silently
    small_prior(seed=1).save(tmp_path / "other.npz")
    status = _check(kept / "t.json", tmp_path / "c.json", "--prior",
                    str(tmp_path / "other.npz"))
    assert status in (0, 1, 4) and (tmp_path / "c.json").exists()
    assert (f"warning: --prior {str(tmp_path / 'other.npz')!r} is not the file the run "
            f"recorded ({str(kept / 'prior.npz')!r}, the track file's metadata 'prior'), "
            "whose content differs") in capsys.readouterr().err
    # a copy of the run's own is not warned of
    (tmp_path / "copy.npz").write_bytes((kept / "prior.npz").read_bytes())
    _check(kept / "t.json", tmp_path / "c.json", "--prior", str(tmp_path / "copy.npz"))
    assert "warning" not in capsys.readouterr().err


def test_check_posterior_refuses_a_prior_for_a_random_walk_run(kept, tmp_path, capsys):
    # a prior that does not exist was ignored; track refuses --prior with random-walk
    assert main(["track", str(kept / "video.npy"), "--model", "random-walk", "--camera",
                 str(kept / "cam.json"), "--init", str(kept / "truth.json"), "--particles",
                 "10", "--fps", "30", "--out", str(tmp_path / "rw.json"), "--quiet",
                 "--keep-particles", "1", "2"]) == 0
    capsys.readouterr()
    assert _check(tmp_path / "rw.json", tmp_path / "c.json", "--prior",
                  str(tmp_path / "nothing.npz")) == 2
    assert ("--prior is not used by a random-walk run") in capsys.readouterr().err


def test_check_posterior_given_a_truth_file_says_what_it_takes(files, tmp_path, capsys):
    # the hint was evaluate's: "eigenwalk evaluate takes the track first, then the truth"
    folder, _ = files
    assert _check(folder / "truth.json", tmp_path / "c.json") == 2
    error = capsys.readouterr().err
    assert ("it is a ground-truth file (eigenwalk check-posterior checks a track file, the "
            "output of 'eigenwalk track ... --keep-particles K-1 K')") in error
    assert "evaluate" not in error


def test_check_posterior_background_help_says_the_recorded_image_is_used(capsys):
    # it said "required for a run tracked with a background image", which it is not
    with pytest.raises(SystemExit):
        main(["check-posterior", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "the image file or .npy whose path 'eigenwalk track' recorded" in text
    assert "required for a run tracked with a background image" not in text
