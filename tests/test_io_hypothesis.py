"""Property tests of the readers: generated valid files round-trip; corruptions give ParseError."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eigenwalk import MotionSequence
from eigenwalk.errors import ParseError
from eigenwalk.io import (load_npz, read_amc, read_asf, read_bvh, read_csv, save_npz,
                          write_csv)

from test_io_bvh import SMALL as BVH

SETTINGS = settings(max_examples=60, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

ASF = """\
:version 1.10
:name PROP
:units
  mass 1.0
  length 0.5
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name upper
     direction 0 -1 0
     length 4
     axis 0 0 10 XYZ
    dof rx rz
    limits (-90 90)
           (-45 45)
  end
  begin
     id 2
     name lower
     direction 0 -1 0
     length 3
     axis 0 0 0 XYZ
    dof ry
    limits (0 150)
  end
:hierarchy
  begin
    root upper
    upper lower
  end
"""
COLUMNS = ["root"] * 6 + ["upper"] * 2 + ["lower"]

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@st.composite
def amc_files(draw):
    n_frames = draw(st.integers(1, 12))
    first = draw(st.integers(0, 5000))
    values = np.array(draw(st.lists(st.lists(finite, min_size=9, max_size=9),
                                    min_size=n_frames, max_size=n_frames)))
    orders = [draw(st.permutations(["root", "upper", "lower"])) for _ in range(n_frames)]
    header = draw(st.sampled_from([":FULLY-SPECIFIED\n:DEGREES\n", ":DEGREES\n",
                                   "#!OML:ASF x.asf\n:FULLY-SPECIFIED\n:DEGREES\n", ""]))
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    lines = header.splitlines()
    for f in range(n_frames):
        lines.append(str(first + f))
        for bone in orders[f]:
            cols = [j for j, b in enumerate(COLUMNS) if b == bone]
            lines.append(" ".join([bone] + [repr(float(v)) for v in values[f, cols]]))
    return newline.join(lines) + newline, values


@SETTINGS
@given(data=amc_files())
def test_generated_amc_round_trips(tmp_path, data):
    text, values = data
    (tmp_path / "01.asf").write_text(ASF)
    path = tmp_path / "01_01.amc"
    path.write_bytes(text.encode())
    seq = read_amc(path)
    metres = (1 / 0.5) * 2.54 / 100
    expected = np.hstack([values[:, :3] * metres, values[:, 3:] * (math.pi / 180)])
    names = ["root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz",
             "upper.rx", "upper.rz", "lower.ry"]
    assert list(seq.names) == names
    np.testing.assert_allclose(seq.angles, expected, rtol=1e-15, atol=0)


def _corruptions():
    """A random edit of a text: delete, insert, replace a span, or drop/duplicate a line."""
    junk = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=["Cs"]),
                   min_size=1, max_size=6) | st.sampled_from(
        ["x", "nan", "inf", "-", "1e999", "(", ")", "{", "}", ":", "#", "\n", " ", "0",
         "root", "end", "begin", "JOINT", "CHANNELS 2", "\x00", "1.5.2"])
    return st.tuples(st.sampled_from(["delete", "insert", "replace", "drop_line",
                                      "dup_line", "truncate"]),
                     st.floats(0, 1), st.integers(1, 12), junk)


def _corrupt(text: str, edit) -> str:
    kind, where, size, junk = edit
    i = int(where * len(text))
    if kind == "delete":
        return text[:i] + text[i + size:]
    if kind == "insert":
        return text[:i] + junk + text[i:]
    if kind == "replace":
        return text[:i] + junk + text[i + size:]
    if kind == "truncate":
        return text[:i]
    lines = text.split("\n")
    k = min(int(where * len(lines)), len(lines) - 1)
    if kind == "drop_line":
        return "\n".join(lines[:k] + lines[k + 1:])
    return "\n".join(lines[:k + 1] + lines[k:])


def _write_corrupted(path, text, edits):
    """Write ``text`` with the ``edits`` applied to ``path``; returns ``path``."""
    for edit in edits:
        text = _corrupt(text, edit)
    path.write_text(text, encoding="utf-8", newline="")
    return path


def _parse_or_parse_error(read, path):
    try:
        # a corruption that drops the final newline is read with a warning, asked for
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", ".*the last line has no line end", UserWarning)
            result = read(path)
    except ParseError as exc:
        assert exc.path == str(path)
        return None
    return result


@SETTINGS
@given(data=amc_files(), edits=st.lists(_corruptions(), min_size=1, max_size=3))
def test_corrupt_amc_raises_parse_error(tmp_path, data, edits):
    (tmp_path / "01.asf").write_text(ASF)
    path = _write_corrupted(tmp_path / "01_01.amc", data[0], edits)
    seq = _parse_or_parse_error(read_amc, path)
    if seq is not None:
        assert isinstance(seq, MotionSequence) and seq.n_angles == 9
        assert np.isfinite(seq.angles).all()


@pytest.mark.parametrize("read, text, name", [(read_asf, ASF, "01.asf"),
                                               (read_bvh, BVH, "x.bvh")])
@SETTINGS
@given(edits=st.lists(_corruptions(), min_size=1, max_size=3))
def test_corrupt_skeleton_file_raises_parse_error(tmp_path, read, text, name, edits):
    _parse_or_parse_error(read, _write_corrupted(tmp_path / name, text, edits))


names = st.lists(st.from_regex(r"[a-z][a-z0-9_]{0,6}\.(rx|ry|rz|tx)", fullmatch=True),
                 min_size=1, max_size=5, unique=True)
maybe_missing = st.floats(allow_infinity=False, allow_nan=True, width=64)
text_field = st.none() | st.text(max_size=8)


@st.composite
def sequences(draw):
    cols = draw(names)
    n = draw(st.integers(1, 8))     # the readers refuse a file of no frames
    values = draw(st.lists(st.lists(maybe_missing, min_size=len(cols), max_size=len(cols)),
                           min_size=n, max_size=n))
    angles = np.array(values, dtype=np.float64).reshape(n, len(cols))
    fps = draw(st.floats(min_value=1e-3, max_value=1e4, allow_nan=False))
    return MotionSequence(angles, cols, fps=fps, subject=draw(text_field),
                          trial=draw(text_field), label=draw(text_field))


def _same(a, b):
    np.testing.assert_array_equal(a.angles, b.angles)
    assert a.names == b.names and a.fps == b.fps
    assert (a.subject, a.trial, a.label) == (b.subject, b.trial, b.label)


@SETTINGS
@given(seq=sequences())
def test_csv_round_trip(tmp_path, seq):
    _same(read_csv(write_csv(tmp_path / "m.csv", seq)), seq)


@SETTINGS
@given(seq=sequences())
def test_npz_round_trip(tmp_path, seq):
    _same(load_npz(save_npz(tmp_path / "m.npz", seq)), seq)


@SETTINGS
@given(seq=sequences(), edits=st.lists(_corruptions(), min_size=1, max_size=3))
def test_corrupt_csv_raises_parse_error(tmp_path, seq, edits):
    path = write_csv(tmp_path / "m.csv", seq)
    text = path.read_text()
    for edit in edits:
        text = _corrupt(text, edit)
    path.write_text(text, encoding="utf-8", newline="")
    _parse_or_parse_error(read_csv, path)


@SETTINGS
@given(seq=sequences(), where=st.floats(0, 1), junk=st.binary(min_size=1, max_size=8),
       kind=st.sampled_from(["truncate", "overwrite"]))
def test_corrupt_npz_raises_parse_error(tmp_path, seq, where, junk, kind):
    path = save_npz(tmp_path / "m.npz", seq)
    data = path.read_bytes()
    i = int(where * len(data))
    data = data[:i] if kind == "truncate" else data[:i] + junk + data[i + len(junk):]
    path.write_bytes(data)
    _parse_or_parse_error(load_npz, path)
