"""BVH reader: the cgspeed CMU files against the AMC originals and the raw text; bad files."""

from __future__ import annotations

import csv
import math
import re
import warnings

import numpy as np
import pytest

from eigenwalk.errors import InputError, ParseError
from eigenwalk.io import CMU_LENGTH_SCALE, read_amc, read_bvh

DEG = math.pi / 180

SMALL = """\
HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Knee
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 -10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.01
1 2 3 10 20 30 1 2 3
1.5 2 3 10 20 30 4 5 6
2 2 3 11 21 31 7 8 9
"""


def _raw_frame(path, index):
    lines = open(path).read().splitlines()
    start = lines.index("MOTION") + 3
    return [float(v) for v in lines[start + index].split()]


def test_cgspeed_frame_counts_and_tpose(cmu_bvh_dir):
    manifest = cmu_bvh_dir.parent / "MANIFEST.tsv"
    with open(manifest, newline="") as handle:
        rows = [r for r in csv.DictReader(handle, delimiter="\t") if r["format"].startswith("BVH")]
    assert len(rows) == 39
    for row in rows:
        path = cmu_bvh_dir.parent / row["path"]
        seq = read_bvh(path, label=row["motion_class"])
        assert seq.n_frames == int(row["n_frames"]) - 1 == int(row["cmu_full_length_frames"])
        assert seq.fps == 120.0 and seq.n_angles == 96
        assert seq.names[:6] == ("root.tx", "root.ty", "root.tz", "root.rz", "root.ry",
                                 "root.rx")
        assert (seq.subject, seq.trial) == (row["subject"], row["trial"])


def test_keeping_the_tpose(cmu_bvh_dir):
    path = cmu_bvh_dir / "07" / "07_01.bvh"
    kept = read_bvh(path, drop_first_frame=False)
    dropped = read_bvh(path)
    assert kept.n_frames == dropped.n_frames + 1
    np.testing.assert_array_equal(kept.angles[1:], dropped.angles)
    raw = _raw_frame(path, 0)
    np.testing.assert_allclose(kept.angles[0, 3:], np.array(raw[3:]) * DEG, atol=1e-15)
    np.testing.assert_array_equal(read_bvh(path, drop_first_frame=True).angles,
                                  dropped.angles)


def test_values_match_the_text_and_the_amc_original(cmu_bvh_dir, cmu_dir):
    path = cmu_bvh_dir / "07" / "07_01.bvh"
    seq = read_bvh(path, root_name=None)
    raw = _raw_frame(path, 1)  # the file's second line of values: the first CMU frame
    np.testing.assert_allclose(seq.angles[0, :3], np.array(raw[:3]) * CMU_LENGTH_SCALE,
                               rtol=1e-12)
    np.testing.assert_allclose(seq.angles[0, 3:], np.array(raw[3:]) * DEG, rtol=1e-12,
                               atol=1e-15)
    assert seq.names[0] == "Hips.tx" and "LeftUpLeg.rz" in seq.names
    # The README: BVH frame 2 holds AMC frame 1's root (8.8721 15.7511 -31.7081); the
    # root rotation is the same, listed Z Y X. BVH keeps 4 decimals.
    amc = read_amc(cmu_dir / "07" / "07_01.amc")
    for bvh_name, amc_name, unit in (("Hips.tx", "root.tx", CMU_LENGTH_SCALE),
                                     ("Hips.ty", "root.ty", CMU_LENGTH_SCALE),
                                     ("Hips.tz", "root.tz", CMU_LENGTH_SCALE),
                                     ("Hips.rx", "root.rx", DEG), ("Hips.ry", "root.ry", DEG),
                                     ("Hips.rz", "root.rz", DEG)):
        np.testing.assert_allclose(seq.column(bvh_name)[:50], amc.column(amc_name)[:50],
                                   atol=6e-5 * unit)


def test_small_file(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(SMALL)
    seq = read_bvh(path, length_scale=0.01)
    assert seq.n_frames == 3  # 'auto' keeps a first frame that is not a cgspeed T-pose
    assert seq.names == ("root.tx", "root.ty", "root.tz", "root.rz", "root.ry", "root.rx",
                         "Knee.rz", "Knee.ry", "Knee.rx")
    np.testing.assert_allclose(seq.angles[1], [0.015, 0.02, 0.03, 10 * DEG, 20 * DEG,
                                               30 * DEG, 4 * DEG, 5 * DEG, 6 * DEG])
    assert seq.fps == 100.0
    crlf = tmp_path / "crlf.bvh"
    crlf.write_bytes(SMALL.replace("\n", "\r\n").encode())
    np.testing.assert_array_equal(read_bvh(crlf, length_scale=0.01).angles, seq.angles)
    tpose = SMALL.replace("1 2 3 10 20 30 1 2 3", "1.5 2 3 0 0 0 0 -21 0")
    path.write_text(tpose)
    assert read_bvh(path).n_frames == 2
    assert read_bvh(path, drop_first_frame=False).n_frames == 3


@pytest.mark.parametrize("root_name, edit, root", [
    # the names were split at their first dot: a dotted root's channels were not found
    # and the T-pose was kept
    ("pelvis.C", ("ROOT Hips", "ROOT Hips"), "pelvis.C"),
    (None, ("ROOT Hips", "ROOT hips.C"), "hips.C"),
    (None, ("JOINT Knee", "JOINT Knee.L"), "Hips"),
    # a joint whose name begins with the root's and a dot counted as the root
    (None, ("JOINT Knee", "JOINT Hips.rear"), "Hips"),
])
def test_tpose_found_with_dotted_joint_names(tmp_path, root_name, edit, root):
    path = tmp_path / "dotted.bvh"
    path.write_text(SMALL.replace("1 2 3 10 20 30 1 2 3", "1.5 2 3 0 0 0 0 -21 0")
                    .replace(*edit))
    seq = read_bvh(path, root_name=root_name)
    assert seq.n_frames == 2 and seq.names[0] == f"{root}.tx"
    assert read_bvh(path, root_name=root_name, drop_first_frame=False).n_frames == 3


def test_a_file_cut_inside_its_last_number_warns(tmp_path):
    # a cut between values leaves a short frame line, which is refused; a cut inside the
    # last number ("9.5" to "9.") reads as another value
    path = tmp_path / "cut.bvh"
    text = SMALL.replace("7 8 9\n", "7 8 9.5\n")
    path.write_text(text[:-2])
    with pytest.warns(UserWarning, match=f"{path}:{text.count(chr(10))}: the last line has "
                      "no line end: the file may have been cut short"):
        assert read_bvh(path).angles[-1, -1] == pytest.approx(9 * DEG)
    path.write_text(SMALL)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_bvh(path)


def test_length_scale_and_frames_left(tmp_path):
    path = tmp_path / "walk.bvh"
    path.write_text(SMALL)
    for scale in (0.0, -1.0, float("nan"), float("inf"), "1"):
        with pytest.raises(InputError, match="length_scale must be a finite number > 0"):
            read_bvh(path, length_scale=scale)
    one = SMALL.replace("Frames: 3", "Frames: 1")
    one = one[: one.index("1.5 2 3 10 20 30")].rstrip("\n") + "\n"
    path.write_text(one)
    assert read_bvh(path).n_frames == 1
    with pytest.raises(ParseError, match="no frames after the dropped T-pose"):
        read_bvh(path, drop_first_frame=True)


@pytest.mark.parametrize("first", ["1 2 3 10 20 30 1 2 3", "1.5 2 3 0 0 0 0 -21 0"])
def test_positions_beyond_float_range_in_metres(tmp_path, first):
    # a RuntimeWarning, then MotionSequence's "angles contain +-inf" without file or line;
    # the line is the file's with the T-pose dropped (the second SMALL) or not
    text = SMALL.replace("1 2 3 10 20 30 1 2 3", first).replace(
        "2 2 3 11 21 31", "2 -1e308 3 11 21 31")
    path = tmp_path / "far.bvh"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParseError, match=re.escape(
                "root.ty: -1e+308 is beyond the range of a float once scaled to metres (10 m "
                "per unit)")) as info:
            read_bvh(path, length_scale=10.0)
    assert info.value.path == str(path)
    assert info.value.line == text.split("\n").index("2 -1e308 3 11 21 31 7 8 9") + 1


CASES = [
    ("wrong channel count", "CHANNELS 3 Zrotation Yrotation Xrotation",
     "CHANNELS 4 Zrotation Yrotation Xrotation", "End Site", "unknown channel 'End'"),
    ("unknown channel", "CHANNELS 3 Zrotation Yrotation Xrotation",
     "CHANNELS 3 Zrotation Yrotation Wrotation", "CHANNELS 3 Zrotation Yrotation Wrotation",
     "unknown channel 'Wrotation'"),
    ("text in offset", "OFFSET 0 -10 0\n    CHANNELS", "OFFSET 0 ten 0\n    CHANNELS",
     "OFFSET 0 ten 0", "'ten' is not a number"),
    ("text in frame", "1.5 2 3 10 20 30 4 5 6", "1.5 2 3 10 twenty 30 4 5 6",
     "1.5 2 3 10 twenty 30 4 5 6", "'twenty' is not a number"),
    ("short frame line", "2 2 3 11 21 31 7 8 9", "2 2 3 11 21 31 7 8",
     "2 2 3 11 21 31 7 8", "8 values"),
    ("frame count", "Frames: 3", "Frames: 4", "Frames: 4", "'Frames: 4' but 3 frame lines"),
    ("bad frame time", "Frame Time: 0.01", "Frame Time: fast", "Frame Time: fast",
     "frame time"),
    ("frame time whose rate overflows", "Frame Time: 0.01", "Frame Time: 1e-310",
     "Frame Time: 1e-310", "finite frame rate"),
    # 1e300 frames/s was read
    ("frame time of an absurd rate", "Frame Time: 0.01", "Frame Time: 1e-300",
     "Frame Time: 1e-300", r"frame time '1e-300' is a frame rate of 1e\+300 frames/s: "
     "eigenwalk takes a finite frame rate of at most 2147483647 frames/s"),
    ("frame time just under the shortest", "Frame Time: 0.01", "Frame Time: 4.6e-10",
     "Frame Time: 4.6e-10", "at most 2147483647 frames/s"),
    ("no frame time", "Frame Time: 0.01\n", "", "1 2 3 10 20 30 1 2 3", "Frame Time"),
    ("unknown keyword", "    End Site", "    Finish Site", "    Finish Site",
     "unexpected 'Finish'"),
    ("not bvh", "HIERARCHY", "HIERARCHIES", "HIERARCHIES", "expected 'HIERARCHY'"),
    ("no motion", "MOTION", "MOTIONS", "", "no 'MOTION'"),
    ("infinite value", "1.5 2 3 10 20 30 4 5 6", "1.5 2 3 10 inf 30 4 5 6",
     "1.5 2 3 10 inf 30 4 5 6", "non-finite"),
    ("digit separator", "1.5 2 3 10 20 30 4 5 6", "1.5 2 3 10 2_0 30 4 5 6",
     "1.5 2 3 10 2_0 30 4 5 6", "'2_0' is not a number"),
    # float() reads digits of other scripts (numpy's loadtxt does not)
    ("Arabic-Indic digit", "4 5 6\n", "4 5 \u0666\n", "1.5 2 3 10 20 30 4 5 \u0666",
     "'\u0666' is not a number"),
    ("fullwidth digit in an offset", "OFFSET 0 -10 0\n    CHANNELS",
     "OFFSET 0 -\uff11\uff10 0\n    CHANNELS", "OFFSET 0 -\uff11\uff10 0",
     "'-\uff11\uff10' is not a number"),
    ("digit separator in the frame time", "Frame Time: 0.01", "Frame Time: 0.00_3333",
     "Frame Time: 0.00_3333", "frame time '0.00_3333' is not a number"),
    # a frame rate written as the time: 0.0083 frames/s
    ("frame time of a frame rate", "Frame Time: 0.01", "Frame Time: 120",
     "Frame Time: 120", "frame time '120' .* at least 1 frame/s"),
    ("zero frame time", "Frame Time: 0.01", "Frame Time: 0", "Frame Time: 0",
     "frame time '0' is not"),
    ("negative frame time", "Frame Time: 0.01", "Frame Time: -0.01", "Frame Time: -0.01",
     "frame time '-0.01' is not"),
    ("digit separator in an offset", "OFFSET 0 -10 0\n    CHANNELS",
     "OFFSET 0 -1_0 0\n    CHANNELS", "OFFSET 0 -1_0 0", "'-1_0' is not a number"),
    # str.isdigit accepts superscripts, which int() refuses
    ("superscript frame count", "Frames: 3", "Frames: \u00b3", "Frames: \u00b3",
     "frame count '\u00b3' is not a whole number"),
    ("superscript channel count", "CHANNELS 3 Zrotation", "CHANNELS \u00b3 Zrotation",
     "CHANNELS \u00b3 Zrotation Yrotation Xrotation", "channel count '\u00b3'"),
    ("channel listed twice", "CHANNELS 3 Zrotation Yrotation Xrotation",
     "CHANNELS 3 Zrotation Zrotation Xrotation", "CHANNELS 3 Zrotation Zrotation Xrotation",
     "channel Zrotation of joint 'Knee' listed twice"),
    ("a joint named as the root is", "JOINT Knee", "JOINT root", "JOINT root",
     "joint 'root' has the name given to the root joint 'Hips'"),
]


@pytest.mark.parametrize("case, old, new, line_text, match", CASES, ids=[c[0] for c in CASES])
def test_malformed(tmp_path, case, old, new, line_text, match):
    assert old in SMALL
    text = SMALL.replace(old, new, 1)
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    lines = text.split("\n")
    expected = ([i for i, ln in enumerate(lines, 1) if ln.strip() == line_text.strip()][0]
                if line_text else len(lines))
    with pytest.raises(ParseError, match=match) as info:
        read_bvh(path)
    assert info.value.path == str(path)
    assert info.value.line == expected


def test_empty_and_truncated(tmp_path):
    path = tmp_path / "empty.bvh"
    path.write_text("\n\n")
    with pytest.raises(ParseError, match="empty") as info:
        read_bvh(path)
    assert info.value.line == 1
    cut = SMALL[: SMALL.index("  JOINT Knee")] + "MOTION\nFrames: 0\nFrame Time: 0.01\n"
    path.write_text(cut)
    with pytest.raises(ParseError, match="ends early") as info:
        read_bvh(path)
    assert info.value.line == cut.split("\n").index("MOTION") + 1


def test_a_hierarchy_deeper_than_the_recursion_limit(tmp_path):
    # a joint a call: 2000 nested joints raised RecursionError ('eigenwalk learn': status 3)
    depth = 2000
    opening = "".join(f"JOINT j{i}\n{{\nOFFSET 0 -1 0\nCHANNELS 1 Xrotation\n"
                      for i in range(depth))
    text = ("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition "
            "Zposition\n" + opening + "End Site\n{\nOFFSET 0 -1 0\n}\n" + "}\n" * depth
            + "}\nMOTION\nFrames: 1\nFrame Time: 0.01\n"
            + " ".join(["1"] * (3 + depth)) + "\n")
    path = tmp_path / "deep.bvh"
    path.write_text(text)
    seq = read_bvh(path)
    assert seq.names[3] == "j0.rx" and seq.names[-1] == f"j{depth - 1}.rx"
    path.write_text(text.replace("}\n}\nMOTION", "}\nMOTION"))
    with pytest.raises(ParseError, match="the hierarchy ends early; expected JOINT, End "
                       "or }"):
        read_bvh(path)


def test_reading_a_cmu_file_takes_a_few_times_its_size(cmu_bvh_dir):
    # a string object and a list per value took 12.7 times the size of 05_01.bvh
    import tracemalloc

    path = max(cmu_bvh_dir.rglob("*.bvh"), key=lambda p: p.stat().st_size)
    tracemalloc.start()
    try:
        read_bvh(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 6 * path.stat().st_size


@pytest.mark.parametrize("old, new, match", [
    ("1.5 2 3 10 20 30 4 5 6\n", "1.5 2 3 10 20 30 4 5 6\n\n", "has 0 values"),
    ("2 2 3 11 21 31 7 8 9", "2 2 3 11 21 31 7 8 9 1", "has 10 values"),
    ("4 5 6\n", "4 5\n", "has 8 values"),
])
def test_frame_lines_numpy_skips_or_splits_are_refused(tmp_path, old, new, match):
    path = tmp_path / "bad.bvh"
    path.write_text(SMALL.replace(old, new, 1))
    with pytest.raises(ParseError, match=match):
        read_bvh(path)


def test_the_shortest_frame_time_is_read(tmp_path):
    # the highest rate read: MOST_FPS, as a video takes
    from eigenwalk.render import MOST_FPS

    path = tmp_path / "fast.bvh"
    path.write_text(SMALL.replace("Frame Time: 0.01", f"Frame Time: {1 / MOST_FPS!r}"))
    assert read_bvh(path).fps == MOST_FPS


def test_a_frame_time_of_one_second_is_read(tmp_path):
    # the longest frame time read: 1 frame/s
    path = tmp_path / "slow.bvh"
    path.write_text(SMALL.replace("Frame Time: 0.01", "Frame Time: 1"))
    assert read_bvh(path).fps == 1.0
