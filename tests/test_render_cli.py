"""``eigenwalk render`` end to end on a CMU trial and on a prior sample."""

from __future__ import annotations

import numpy as np
import pytest

from eigenwalk.body import BODY_ANGLES, Camera
from eigenwalk.cli import main
from eigenwalk.render import load_rendering, read_truth


def test_render_cmu_motion(cmu_dir, tmp_path, capsys):
    out, truth, cam = tmp_path / "w.avi", tmp_path / "w.json", tmp_path / "cam.json"
    status = main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--frames", "4",
                   "--step", "10", "--size", "160x120", "--seed", "3", "--out", str(out),
                   "--truth", str(truth), "--save-camera", str(cam), "--quiet"])
    assert status == 0
    rendering = load_rendering(out, truth)
    assert rendering.frames.shape == (4, 120, 160)
    assert rendering.truth.fps == 12
    assert Camera.load(cam).size == (160, 120)
    np.testing.assert_array_equal(rendering.truth.frame_numbers, [0, 10, 20, 30])
    # with the saved camera and the same seed the truth is the same
    again = tmp_path / "again.json"
    assert main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--frames", "4",
                 "--step", "10", "--camera", str(cam), "--seed", "3", "--out",
                 str(tmp_path / "again.avi"), "--truth", str(again), "--quiet"]) == 0
    np.testing.assert_array_equal(read_truth(again)[0].markers_2d, rendering.truth.markers_2d)
    # the last line names every file written, the camera too
    assert capsys.readouterr().out.splitlines()[0].endswith(
        f"; wrote {out}, {truth} and {cam}")


@pytest.mark.parametrize("option", ["--skeleton", "--asf"])
def test_render_takes_the_skeleton_as_track_does(cmu_dir, tmp_path, option):
    # render had only --asf where track and check-posterior say --skeleton; --asf stays
    # for the scripts that use it
    from eigenwalk.render import load_rendering as load

    common = ["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--frames", "2",
              "--size", "64x48", "--quiet"]
    assert main([*common, option, str(cmu_dir / "35" / "35.asf"), "--out",
                 str(tmp_path / "a.avi"), "--truth", str(tmp_path / "a.json")]) == 0
    assert main([*common, "--out", str(tmp_path / "b.avi"), "--truth",
                 str(tmp_path / "b.json")]) == 0
    other = load(tmp_path / "a.avi", tmp_path / "a.json").truth
    own = load(tmp_path / "b.avi", tmp_path / "b.json").truth
    assert not np.allclose(other.markers, own.markers)     # another subject's limbs


def walking_prior(path, stride_length=1.3):
    """A small prior of the body angles, saved to ``path``: one component, the hip's."""
    from eigenwalk.prior import CyclicPrior

    T, m = 20, len(BODY_ANGLES)
    phase = 2 * np.pi * np.arange(T) / T
    mean = 0.3 * np.sin(phase)[:, None] * np.ones(m)
    component = np.zeros((1, T, m))
    component[0, :, BODY_ANGLES.index("lfemur.rx")] = 1 / np.sqrt(T)
    prior = CyclicPrior(mean, component, [1.0], [0.1], BODY_ANGLES, fps=120, mean_period=120,
                        stride_length=stride_length)
    prior.save(path)
    return path


def test_render_prior_sample(tmp_path, capsys):
    walking_prior(tmp_path / "prior.npz")
    out, truth = tmp_path / "p.avi", tmp_path / "p.json"
    assert main(["render", "--prior", str(tmp_path / "prior.npz"), "--frames", "3", "--size",
                 "96x72", "--out", str(out), "--truth", str(truth), "--quiet"]) == 0
    assert "rendered 3 frames of 96x72" in capsys.readouterr().out   # --quiet: no bar only
    t, _, _ = read_truth(truth)
    # walks along +x (heading 90 degrees) at 1.3 m per 120 frames
    np.testing.assert_allclose(np.diff(t.translation, axis=0), [[1.3 / 120, 0, 0]] * 2,
                               atol=1e-12)


@pytest.mark.parametrize("extra, message", [
    (["--frames", "0"], "argument --frames: the value must be an integer >= 1, got 0"),
    (["--step", "0"], "argument --step: the value must be an integer >= 1, got 0"),
    (["--start", "-5"], "argument --start: the value must be an integer >= 0, got -5"),
    (["--seed", "-1"], "argument --seed: a seed must be an integer >= 0, got -1"),
    (["--noise", "nan", "--frames", "2"], "noise must be a finite number >= 0"),
    (["--size", "321x241", "--frames", "2"], "even width and height, got 321x241"),
    (["--size", "64"], "--size must look like"),
    # crashed allocating the background: "internal error", status 3
    (["--size", "100000x100000"], "--size 100000x100000 has 10000000000 pixels; frames are "
                                  "rendered with at most 16777216 (2^24, 4096x4096)"),
    (["--size", "1" * 5000 + "x2"], "--size must look like WIDTHxHEIGHT"),
    (["--background", "/no/such/image.png"], "does not exist"),
])
def test_render_cli_errors(cmu_dir, tmp_path, capsys, extra, message):
    try:
        status = main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--out",
                       str(tmp_path / "x.avi"), "--truth", str(tmp_path / "x.json"),
                       "--quiet", *extra])
    except SystemExit as exit_:           # argparse's own errors: bad option values
        status = exit_.code
    assert status == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("extra, message", [
    # a file (a device) where the output's folder would be made
    (["--truth", "/dev/null/x.json"], "--truth: cannot make the folder of"),
    (["--save-camera", "/dev/null/c.json"], "--save-camera: cannot make the folder of"),
    (["--out", "/dev/null/x.avi"], "--out: cannot make the folder of"),
    (["--size", "322x241"], "even width and height, got 322x241"),
    (["--codec", "XVID2"], "four-character code"),
    # an AVI above 1000 frames/s was written stating 600, beside a truth saying 5000
    (["--fps", "5000"], "a .avi video holds frame rates up to 1000 frames/s"),
    (["--size", "65536x48"], "MJPG frames are at most 65535 pixels wide and high"),
])
def test_render_cli_refuses_unwritable_outputs_before_rendering(cmu_dir, tmp_path, capsys,
                                                                 extra, message):
    # Found late, these cost a whole render and left a video without its truth file.
    extra = [e.replace("{tmp}", str(tmp_path)) for e in extra]
    status = main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--out",
                   str(tmp_path / "x.avi"), "--truth", str(tmp_path / "x.json"), "--quiet",
                   *extra])
    err = capsys.readouterr()
    assert status == 2 and message in err.err
    assert "rendered" not in err.out and not list(tmp_path.iterdir())


def test_render_cli_refuses_focal_with_a_camera_file(cmu_dir, tmp_path, capsys):
    from eigenwalk.body import Camera

    Camera.look_at((0.0, 1.0, 6.0), (0.0, 0.9, 0.0), size=(64, 48)).save(tmp_path / "c.json")
    status = main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--camera",
                   str(tmp_path / "c.json"), "--focal", "5", "--out", str(tmp_path / "x.avi"),
                   "--truth", str(tmp_path / "x.json"), "--quiet"])
    assert status == 2 and "--focal sets the default camera" in capsys.readouterr().err


def test_render_cli_refuses_the_video_as_its_own_truth(cmu_dir, tmp_path, capsys):
    video = str(tmp_path / "r.avi")
    status = main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--frames", "2",
                   "--out", video, "--truth", video, "--quiet"])
    assert status == 2 and f"--truth {video!r} is also --out" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_render_cli_may_write_its_camera_back(cmu_dir, tmp_path):
    from eigenwalk.body import Camera

    camera = Camera.look_at((3.0, 1.0, 3.0), (0.0, 0.9, 0.0), size=(64, 48))
    camera.save(tmp_path / "c.json")
    assert main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--frames", "2",
                 "--camera", str(tmp_path / "c.json"), "--save-camera", str(tmp_path / "c.json"),
                 "--out", str(tmp_path / "r.avi"), "--truth", str(tmp_path / "r.json"),
                 "--quiet"]) == 0
    np.testing.assert_array_equal(Camera.load(tmp_path / "c.json").K, camera.K)


@pytest.mark.parametrize("heading", ["inf", "nan", "1e400"])
def test_render_cli_names_a_heading_that_is_no_finite_number(tmp_path, capsys, heading):
    # inf % 360 is NaN: "heading must be a finite number, got np.float64(nan)"
    from eigenwalk.prior import CyclicPrior

    T, m = 20, len(BODY_ANGLES)
    component = np.zeros((1, T, m))
    component[0, :, 0] = 1 / np.sqrt(T)
    CyclicPrior(np.zeros((T, m)), component, [1.0], [0.1], BODY_ANGLES, fps=120,
                mean_period=120).save(tmp_path / "prior.npz")
    with pytest.raises(SystemExit) as exit_:
        main(["render", "--prior", str(tmp_path / "prior.npz"), "--heading", heading,
              "--out", str(tmp_path / "r.avi"), "--truth", str(tmp_path / "r.json"),
              "--quiet"])
    assert exit_.value.code == 2
    assert (f"argument --heading: the value must be a finite number, got {heading}"
            in capsys.readouterr().err)


def test_render_cli_refuses_a_heading_for_a_captured_walk(cmu_dir, tmp_path, capsys):
    # --heading steered --prior walks only, and was silently ignored with --motion
    assert main(["render", "--motion", str(cmu_dir / "07" / "07_01.amc"), "--heading", "45",
                 "--out", str(tmp_path / "r.avi"), "--truth", str(tmp_path / "r.json"),
                 "--quiet"]) == 2
    assert "--heading sets the direction of a --prior walk" in capsys.readouterr().err


def test_render_cli_takes_the_frame_rate_of_an_amc_capture(cmu_dir, tmp_path, capsys):
    amc = str(cmu_dir / "07" / "07_01.amc")
    common = ["--frames", "3", "--step", "2", "--size", "160x120", "--quiet"]
    assert main(["render", "--motion", amc, "--fps", "60", *common, "--out",
                 str(tmp_path / "a.avi"), "--truth", str(tmp_path / "a.json")]) == 0
    truth, _, _ = read_truth(tmp_path / "a.json")
    assert truth.fps == 30
    prior = tmp_path / "p.npz"
    assert main(["learn", str(cmu_dir / "07" / "07_01.amc"), str(cmu_dir / "07" / "07_02.amc"),
                 "--out", str(prior), "--quiet"]) == 0
    assert main(["render", "--prior", str(prior), "--fps", "60", *common, "--out",
                 str(tmp_path / "b.avi"), "--truth", str(tmp_path / "b.json")]) == 2
    assert "--fps is the frame rate of a --motion capture" in capsys.readouterr().err


def test_render_names_a_motion_file_given_as_the_prior(tmp_path, capsys):
    # said "missing array(s) ['coef_std', 'components', ...]; it holds ['angles', ...]"
    from eigenwalk.datasets import synthetic_walks
    from eigenwalk.io import save_npz

    motion = save_npz(tmp_path / "walk.npz", synthetic_walks(1, 2, rng=1)[0])
    assert main(["render", "--prior", str(motion), "--frames", "2", "--out",
                 str(tmp_path / "r.avi"), "--truth", str(tmp_path / "r.json"),
                 "--quiet"]) == 2
    assert capsys.readouterr().err == (f"eigenwalk render: error: {motion}: the file is an "
                                       f"eigenwalk motion sequence, not an eigenwalk prior\n")


def test_render_makes_the_folders_of_its_outputs(tmp_path, capsys):
    # the video's check refused a folder not made yet ("the folder of 'new/v.avi' does not
    # exist"), though every command makes its outputs' folders
    prior = walking_prior(tmp_path / "prior.npz")
    out, truth = tmp_path / "new" / "v.avi", tmp_path / "other" / "t.json"
    assert main(["render", "--prior", str(prior), "--frames", "2", "--size", "64x48",
                 "--out", str(out), "--truth", str(truth), "--quiet"]) == 0
    assert load_rendering(out, truth).frames.shape == (2, 48, 64)
    # refused for its codec: no folder made
    assert main(["render", "--prior", str(prior), "--frames", "2", "--size", "64x48",
                 "--codec", "MJPG", "--out", str(tmp_path / "a" / "v.webm"), "--truth",
                 str(tmp_path / "b" / "t.json"), "--quiet"]) == 2
    assert "codecs it writes .webm with: VP80, VP90" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new", "other", "prior.npz"]


def test_render_help_states_the_default_codecs():
    from eigenwalk.cli import build_parser
    from eigenwalk.render import VIDEO_CODECS, VIDEO_SUFFIXES

    (commands,) = [a for a in build_parser()._actions if hasattr(a, "choices") and a.choices
                   and "render" in a.choices]
    help_text = " ".join(commands.choices["render"].format_help().split())
    defaults = {}
    for suffix, codecs in VIDEO_CODECS.items():
        defaults.setdefault(codecs[0], []).append(suffix)
    for codec, suffixes in defaults.items():
        listed = (suffixes[0] if len(suffixes) == 1 else
                  f"{', '.join(suffixes[:-1])} and {suffixes[-1]}")
        assert f"{codec} for {listed}" in help_text
    assert f"({', '.join(VIDEO_SUFFIXES[:-1])} or {VIDEO_SUFFIXES[-1]})" in help_text


def test_render_prior_generates_the_frames_shown_only(tmp_path, monkeypatch):
    # --start 100000000 allocated every frame skipped (some 3.6 kB each) and was killed for
    # its memory; the truth still numbers the frames as the walk's
    from eigenwalk.prior import CyclicPrior

    evaluated, angles = [], CyclicPrior.angles

    def counted(self, phase, coeffs):
        evaluated.append(np.size(phase))
        assert np.size(phase) <= 100, "the skipped frames were generated"
        return angles(self, phase, coeffs)

    monkeypatch.setattr(CyclicPrior, "angles", counted)
    prior = walking_prior(tmp_path / "prior.npz")
    truth = tmp_path / "t.json"
    assert main(["render", "--prior", str(prior), "--start", "1000000", "--step", "2",
                 "--frames", "3", "--size", "64x48", "--out", str(tmp_path / "v.avi"),
                 "--truth", str(truth), "--quiet"]) == 0
    assert evaluated == [3]
    t, _, metadata = read_truth(truth)
    np.testing.assert_array_equal(t.frame_numbers, [1000000, 1000002, 1000004])
    assert t.fps == 60 and (metadata["start"], metadata["step"]) == (1000000, 2)
    # 1.3 m per 120 frames from the walk's start
    assert t.translation[0, 0] == pytest.approx(1.3 / 120 * 1000000, rel=1e-12)


def test_render_prior_refuses_a_last_frame_beyond_what_a_truth_file_numbers(tmp_path,
                                                                           capsys):
    prior = walking_prior(tmp_path / "prior.npz")
    assert main(["render", "--prior", str(prior), "--start", str(2**53), "--frames", "2",
                 "--out", str(tmp_path / "v.avi"), "--truth", str(tmp_path / "t.json"),
                 "--quiet"]) == 2
    assert "frame numbers are whole numbers below 2^53" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["prior.npz"]


def test_render_says_when_the_prior_has_no_stride_length(tmp_path, capsys):
    # a prior learned without root translation walked at 1.3 m/s without a word
    common = ["--frames", "3", "--size", "64x48", "--quiet"]
    for name, stride in (("with.npz", 1.3), ("without.npz", float("nan"))):
        prior = walking_prior(tmp_path / name, stride_length=stride)
        assert main(["render", "--prior", str(prior), *common, "--out",
                     str(tmp_path / f"{name}.avi"), "--truth",
                     str(tmp_path / f"{name}.json")]) == 0
    err = capsys.readouterr().err
    assert err == (f"eigenwalk render: note: {tmp_path / 'without.npz'} has no stride length "
                   f"(its data had no root translation): the walk moves at 1.3 m/s\n")
    from eigenwalk.render import DEFAULT_WALKING_SPEED

    t, _, _ = read_truth(tmp_path / "without.npz.json")
    np.testing.assert_allclose(np.diff(t.translation, axis=0),
                               [[DEFAULT_WALKING_SPEED / 120, 0, 0]] * 2, atol=1e-12)
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    assert f"({DEFAULT_WALKING_SPEED:g} m/s, with a note, for a prior learned without root " \
        f"translation, which has none)" in " ".join(capsys.readouterr().out.split())
