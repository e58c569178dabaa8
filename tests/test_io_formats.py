"""CSV and NPZ files of a MotionSequence, and read_motion's dispatch by extension."""

from __future__ import annotations

import csv
import json
import re
import warnings

import numpy as np
import pytest

from eigenwalk import MotionSequence
from eigenwalk.errors import InputError, ParseError
from eigenwalk.io import load_npz, read_csv, read_motion, save_npz, write_csv


@pytest.fixture()
def seq():
    angles = np.array([[0.1, -2.5, 1e-300], [np.nan, 3.0, 1 / 3], [7.0, np.nan, -0.0]])
    return MotionSequence(angles, ["root.tx", "lfemur.rx", "ltibia.rx"], fps=60.0,
                          subject="07", trial="01", label="walk")


def _same(a, b):
    np.testing.assert_array_equal(a.angles, b.angles)  # NaN positions compare equal
    assert a.names == b.names and a.fps == b.fps
    assert (a.subject, a.trial, a.label) == (b.subject, b.trial, b.label)


def test_csv_round_trip_and_layout(tmp_path, seq):
    path = write_csv(tmp_path / "m.csv", seq)
    _same(read_csv(path), seq)
    lines = path.read_text().splitlines()
    meta = json.loads(lines[0][len("# eigenwalk "):])
    assert meta["fps"] == 60.0 and meta["format_version"] == 1 and "radians" in meta["units"]
    rows = list(csv.reader(lines[1:]))
    assert rows[0] == ["root.tx", "lfemur.rx", "ltibia.rx"]
    assert rows[2][0] == "" and float(rows[2][2]) == 1 / 3
    assert read_csv(path).source == str(path)


@pytest.mark.parametrize("column", [[np.nan], [np.nan, 0.0], [1.0, np.nan], [np.nan, np.nan]])
def test_csv_one_column_missing_rows_round_trip(tmp_path, column):
    # an empty field alone on its line would be an empty line, read as no row
    seq = MotionSequence(np.array(column)[:, None], ["a.rx"], fps=1.0)
    path = write_csv(tmp_path / "one.csv", seq)
    _same(read_csv(path), seq)
    assert path.read_text().splitlines()[2:] == ["nan" if np.isnan(v) else repr(v)
                                                 for v in column]


def test_csv_cut_inside_its_last_number_warns(tmp_path, seq):
    path = write_csv(tmp_path / "m.csv", seq)
    text = path.read_text()
    assert text.endswith(",-0.0\n")
    path.write_text(text[:-3])           # -0.0 cut to -0
    with pytest.warns(UserWarning, match=f"{path}:{text.count(chr(10))}: the last line has "
                      "no line end: the file may have been cut short, and its last value "
                      "may be incomplete"):
        read_csv(path)
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read_csv(path)


def test_csv_without_metadata_needs_fps(tmp_path):
    path = tmp_path / "plain.csv"
    path.write_text("a.rx,b.rx\n0.5,1\n,2.5\n")
    with pytest.raises(ParseError, match="fps="):
        read_csv(path)
    got = read_csv(path, fps=100, label="run")
    np.testing.assert_array_equal(got.angles, [[0.5, 1.0], [np.nan, 2.5]])
    assert got.fps == 100.0 and got.label == "run"


def test_csv_fps_disagreeing_with_the_file(tmp_path, seq):
    path = write_csv(tmp_path / "m.csv", seq)
    with pytest.raises(InputError, match="disagrees"):
        read_csv(path, fps=120)


@pytest.mark.parametrize("text, line, match", [
    ("a.rx,b.rx\n1,2\n3\n", 3, "1 fields"),
    ("a.rx,b.rx\n1,2\n3,x\n", 3, "'x' is not a finite number"),
    ("a.rx,b.rx\n1,inf\n", 2, "not a finite number"),
    ("a.rx,b.rx\n1,2_0\n", 2, "'2_0' is not a finite number"),
    ("a.rx,b.rx\n1,2\n\u0663,4\n", 3, "'\u0663' is not a finite number"),
    ("a.rx,b.rx\n1,\uff12\n", 2, "'\uff12' is not a finite number"),
    # no frames: BVH and AMC files refuse them too
    ("a.rx,b.rx\n", 1, "no data rows after the header row"),
    ("a.rx,b.rx\n\n  \n", 1, "no data rows after the header row"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": 120}'
     '\na.rx\n', 2, "no data rows after the header row"),
    # a blank line is no frame, in a one-column file too (where it read as NaN)
    ("a\n0.1\n   \n0.3\n", 3, "blank line among the rows"),
    ("a.rx,b.rx\n1,2\n\n3,4\n", 3, "blank line among the rows"),
    ("a.rx,a.rx\n1,2\n", 1, "repeated"),
    ("a.rx,\n1,2\n", 1, "empty column name"),
    ("1,2\n3,4\n", 1, "holds numbers"),
    ("", 1, "empty"),
    ("# eigenwalk {bad json\na\n1\n", 1, "JSON"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 9}\na\n1\n', 1,
     "format_version"),
    # true and 1.0 equal 1 in Python
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": true, "fps": 120}'
     '\na\n1\n', 1, "format_version True: this eigenwalk reads the integer 1"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1.0, "fps": 120}'
     '\na\n1\n', 1, "format_version 1.0: this eigenwalk reads the integer 1"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": 120}\n',
     2, "no header row"),
    # NaN and numbers beyond float range were read as floats (no writer writes them)
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": NaN}'
     '\na\n1\n', 1, r"not valid JSON \(NaN is not JSON \(write null for an unknown value, where the format takes one\)\)"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": 1e400}'
     '\na\n1\n', 1, "the number 1e400 at fps is beyond the range of a float"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": "abc"}'
     '\na\n1\n', 1, "fps 'abc' is not a positive number"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": 120, '
     '"subject": 7}\na\n1\n', 1, "subject 7 is not a string"),
    # a Unicode line separator inside a row does not end the row
    ("a.rx,b.rx\n1,2\u20283,4\n", 2, "row has 3 fields"),
    # a header nothing reads, a damaged or misplaced metadata line: never dropped
    ("# fsp: 120\na.rx,b.rx\n1,2\n", 1, "header key 'fsp' .* is not read: .* holds 'fps'"),
    ("# taken by hand\n#fps=120\na.rx\n1\n", 2, "header key 'fps' .* is not read"),
    ("# Subject: 07\na.rx\n1\n", 1, "header key 'Subject' .* holds 'subject'"),
    ('#eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1}\na\n1\n', 1,
     "bad metadata line"),
    ('# taken by hand\n# eigenwalk {"format": "eigenwalk.MotionSequence", '
     '"format_version": 1, "fps": 120}\na\n1\n', 2, "must be the first line"),
    # a quoting error was told at line 1, the header row's, wherever it was
    ('a.rx,b.rx\n0.1,0.2\n0.3,0.4\n0.5,0.6\n0.7,"0.8"x\n', 5,
     r"bad CSV \(',' expected after '\"'\)$"),
    ('a.rx,b.rx\n1,2\n3,"4\n5,6\n', 4,
     r"bad CSV \(unexpected end of data\) in the row that begins on line 3"),
    # a quoted field holding a line end made the rows after it a line early
    ('a.rx,b.rx\n1,"2\n"\n3\n', 4, "row has 1 fields"),
    ('a.rx,b.rx\n1,"2\n"\n3,x\n', 4, "'x' is not a finite number"),
    ('a.rx,b.rx\n1,"2\n"\n\n3,4\n', 4, "blank line among the rows"),
    ('a.rx,"b.\nrx"\n1,2\n3\n', 4, "row has 1 fields"),
    ('# eigenwalk {"format": "eigenwalk.MotionSequence", "format_version": 1, "fps": 1}\n'
     'a.rx,b.rx\n1,"2\n\n"\n3,x\n', 6, "'x' is not a finite number"),
])
def test_csv_errors_name_file_and_line(tmp_path, text, line, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ParseError, match=match) as info:
        read_csv(path, fps=None if text.startswith("#") else 120)
    assert info.value.path == str(path) and info.value.line == line


def test_csv_cut_at_a_line_end_is_refused(tmp_path, seq):
    # a file cut after a row's line end (its last rows lost) read as a shorter motion,
    # without a warning: the metadata line now states the number of frames
    path = write_csv(tmp_path / "m.csv", seq)
    text = path.read_text()
    assert json.loads(text.splitlines()[0][len("# eigenwalk "):])["n_frames"] == 3
    for kept, told in ((2, "cut short (its last rows are lost)"),
                       (1, "cut short (its last rows are lost)"), (4, "added to")):
        lines = text.splitlines()[:2 + kept] if kept <= 3 else \
            text.splitlines() + ["0.5,0.5,0.5"]
        path.write_text("\n".join(lines) + "\n")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(ParseError, match=f"the metadata line states 3 frames, but "
                               f"{kept} rows follow the column names: the file has been "
                               f"{re.escape(told)}") as info:
                read_csv(path)
        assert info.value.path == str(path) and info.value.line == 1
    # a file written before n_frames was, cut or not, is read as it is
    path.write_text("\n".join(text.replace(', "n_frames": 3', "").splitlines()[:4]) + "\n")
    assert read_csv(path).n_frames == 2


@pytest.mark.parametrize("stated", ["true", "0", "2.5", '"3"', "null", "-3"])
def test_csv_frame_count_must_be_a_count(tmp_path, seq, stated):
    text = write_csv(tmp_path / "m.csv", seq).read_text()
    path = tmp_path / "count.csv"
    path.write_text(text.replace('"n_frames": 3', f'"n_frames": {stated}'))
    with pytest.raises(ParseError, match=f"count.csv:1: the metadata's n_frames "
                       f"{re.escape(repr(json.loads(stated)))} is not a whole number of "
                       "frames >= 1"):
        read_csv(path)


def test_csv_cut_inside_its_header_row(tmp_path, seq):
    path = write_csv(tmp_path / "m.csv", seq)
    text = path.read_text()
    path.write_text(text[:text.index("lfemur") + 3])
    with pytest.warns(UserWarning, match="cut short"):
        with pytest.raises(ParseError, match="no data rows after the header row") as info:
            read_csv(path)
    assert info.value.path == str(path) and info.value.line == 2


def test_csv_blank_lines_at_the_end_are_no_rows(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text("a\n0.1\n0.3\n\n   \n")
    np.testing.assert_array_equal(read_csv(path, fps=1).angles, [[0.1], [0.3]])


def test_csv_free_text_comments_above_the_names_are_skipped(tmp_path, seq):
    lines = write_csv(tmp_path / "m.csv", seq).read_text().split("\n")
    notes = ["# taken by hand, 2 June", "#", "# see the notes at 10:30",
             # words of a comment's own, though they stand where a header key would
             "# http://mocap.cs.cmu.edu subject 07", "# Source: CMU 07_01, converted",
             "# EigenWalk export, subject 7", "# PS: frame 3 is blurred", "# Notes: none"]
    (tmp_path / "n.csv").write_text("\n".join(lines[:1] + notes + lines[1:]))
    _same(read_csv(tmp_path / "n.csv"), seq)
    (tmp_path / "plain.csv").write_text("\n".join(notes + lines[1:]))
    assert read_csv(tmp_path / "plain.csv", fps=60).names == seq.names


@pytest.mark.parametrize("start, newline", [(b"", b"\n"), (b"\xef\xbb\xbf", b"\r\n"),
                                            (b"", b"\r")])
def test_a_byte_that_is_not_utf8_is_named_by_its_line(tmp_path, start, newline):
    # the message named no line; a text stream's decoder knows only its chunk's offset
    path = tmp_path / "m.csv"
    rows = [b"a.rx,b.rx"] + [b"0.5,1.5"] * 5000 + [b"0.5,\xb0"] + [b"1,2"] * 3
    path.write_bytes(start + newline.join(rows) + newline)
    with pytest.raises(ParseError, match=r"not a text file \(invalid start byte, byte "
                       r"0xb0\)") as info:
        read_csv(path, fps=120)
    assert info.value.path == str(path) and info.value.line == 5002


def test_csv_with_a_byte_order_mark(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes("\ufeffa.rx,b.rx\n1,2\n".encode("utf-8"))
    assert read_csv(path, fps=120).names == ("a.rx", "b.rx")


def test_motion_metadata_types(seq):
    with pytest.raises(InputError, match="fps must be a positive number"):
        MotionSequence(np.zeros((2, 1)), ["a.rx"], fps="120")
    with pytest.raises(InputError, match="fps must be a positive number"):
        MotionSequence(np.zeros((2, 1)), ["a.rx"], fps=True)
    with pytest.raises(InputError, match="subject must be a string"):
        MotionSequence(np.zeros((2, 1)), ["a.rx"], subject=7)


def test_writers_check_their_arguments(tmp_path, seq):
    with pytest.raises(TypeError, match="swapped"):
        write_csv(seq, tmp_path / "m.csv")
    with pytest.raises(TypeError, match="swapped"):
        save_npz(seq, tmp_path / "m.npz")
    for name in ("a,b", "nan", "1"):
        odd = MotionSequence(np.zeros((2, 1)), [name])
        with pytest.raises(InputError, match="cannot be written"):
            write_csv(tmp_path / "m.csv", odd)
    with pytest.raises(InputError, match="without columns"):
        write_csv(tmp_path / "m.csv", MotionSequence(np.zeros((2, 0)), []))
    empty = MotionSequence(np.zeros((0, 1)), ["a.rx"])
    for write in (write_csv, save_npz):
        with pytest.raises(InputError, match="a sequence of no frames cannot be written"):
            write(tmp_path / "m", empty)


def test_write_csv_refuses_a_first_column_name_read_as_a_comment(tmp_path):
    # "#marker" made a header row starting with '#': read_csv skipped it as a comment
    # and took the first row of numbers for the names
    odd = MotionSequence(np.array([[0.1, 0.2], [0.3, 0.4]]), ["#marker", "z.rx"], fps=120)
    with pytest.raises(InputError, match=r"column name '#marker' cannot be the first column "
                       r"of a CSV: read_csv takes a line starting with '#' for a comment"):
        write_csv(tmp_path / "m.csv", odd)
    assert not (tmp_path / "m.csv").exists()
    # elsewhere in the row the name reads back
    later = MotionSequence(odd.angles, ["z.rx", "#marker"], fps=120)
    _same(read_csv(write_csv(tmp_path / "m.csv", later)), later)


def test_npz_round_trip_without_pickle(tmp_path, seq):
    path = save_npz(tmp_path / "m.npz", seq)
    _same(load_npz(path), seq)
    with np.load(path, allow_pickle=False) as archive:
        assert archive["angles"].dtype == np.float64
        assert archive["names"].dtype.kind == "U"
        assert json.loads(str(archive["header"]))["format_version"] == 1


def _rewrite(path, **changes):
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    arrays.update(changes)
    with open(path, "wb") as handle:
        np.savez(handle, **{k: v for k, v in arrays.items() if v is not None})


@pytest.mark.parametrize("change, match", [
    (dict(names=np.array(["a", "b", object()], dtype=object)), "Python objects"),
    (dict(names=np.array(["a", "b"])), "'names' must be 3"),
    (dict(angles=np.full((2, 3), np.inf)), "inf"),
    (dict(angles=np.zeros((2, 3), dtype=np.int32)), "float"),
    (dict(angles=np.zeros((0, 3))), r"'angles' holds no frames \(shape \(0, 3\)\)"),
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": 2}')),
     "format_version"),
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": true}')),
     "format_version True"),
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": 1.0}')),
     "format_version 1.0"),
    (dict(header=np.array('["a"]')), "not an eigenwalk"),
    # a misspelt key read as nothing: the sequence's frame rate came from elsewhere
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": 1, '
                          '"fsp": 120}')),
     "the header has unknown field.s. 'fsp': it holds format, .*; did you mean 'fps'.$"),
    # NaN and numbers beyond float range were read as floats (no writer writes them)
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": 1, '
                          '"fps": NaN}')), r"not valid JSON \(NaN is not JSON \(write null for an unknown value, where the format takes one\)\)"),
    (dict(header=np.array('{"format": "eigenwalk.MotionSequence", "format_version": 1, '
                          '"fps": 1e400}')), "the number 1e400 at fps is beyond the range"),
    (dict(header=None), "missing array"),
    (dict(extra=np.zeros(1)), "unexpected array"),
])
def test_npz_corruptions(tmp_path, seq, change, match):
    path = save_npz(tmp_path / "m.npz", seq)
    _rewrite(path, **change)
    with pytest.raises(ParseError, match=match) as info:
        load_npz(path)
    assert info.value.path == str(path)


@pytest.mark.parametrize("field, value", [
    (6, 64),        # "version needed to extract" 6.4: zipfile raises NotImplementedError
    (8, 0x40),      # strong-encryption flag: NotImplementedError
    (8, 0x01),      # encryption flag: RuntimeError (a password is required)
])
def test_npz_with_a_damaged_zip_directory(tmp_path, seq, field, value):
    path = save_npz(tmp_path / "m.npz", seq)
    data = bytearray(path.read_bytes())
    entry = data.index(b"PK\x01\x02")           # central directory entry of one member
    data[entry + field:entry + field + 2] = value.to_bytes(2, "little")
    path.write_bytes(bytes(data))
    with pytest.raises(ParseError, match="possibly truncated or damaged") as info:
        load_npz(path)
    assert info.value.path == str(path)


def test_npz_truncated(tmp_path, seq):
    path = save_npz(tmp_path / "m.npz", seq)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ParseError, match="truncated"):
        load_npz(path)


@pytest.mark.parametrize("repeated", ["angles", "header"])
def test_npz_with_a_member_twice_is_refused(tmp_path, seq, repeated):
    # zipfile reads the last of two members of one name: the other was dropped silently
    import zipfile

    path = save_npz(tmp_path / "m.npz", seq)
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    twice = tmp_path / "twice.npz"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # zipfile's "Duplicate name" warning
        with zipfile.ZipFile(twice, "w") as archive:
            for name, data in members.items():
                archive.writestr(name, data)
            archive.writestr(f"{repeated}.npy", members[f"{repeated}.npy"])
    with pytest.raises(ParseError, match=re.escape(
            f"twice.npz: the archive holds member(s) ['{repeated}.npy'] more than once: "
            "only the last would be read, and which one is meant is not known")):
        load_npz(twice)


def test_read_motion_dispatch(tmp_path, seq, cmu_dir):
    _same(read_motion(write_csv(tmp_path / "m.csv", seq)), seq)
    assert read_motion(save_npz(tmp_path / "m.npz", seq), label="run").label == "run"
    amc = read_motion(cmu_dir / "07" / "07_01.amc", missing_value=0.0, label="walk")
    assert amc.subject == "07" and amc.label == "walk"
    with pytest.raises(ParseError, match="AMC files only"):
        read_motion(tmp_path / "m.csv", missing_value=0.0)
    with pytest.raises(ParseError, match="unknown motion file type"):
        read_motion(tmp_path / "m.txt")
    # a file that states its rate takes an fps that agrees, as learn --fps does
    rate = read_motion(tmp_path / "m.npz").fps
    assert read_motion(tmp_path / "m.npz", fps=rate).fps == rate
    with pytest.raises(ParseError, match=f"fps 7.0 disagrees with the {rate:g} frames/s the "
                                         f".npz file states"):
        read_motion(tmp_path / "m.npz", fps=7.0)
    # an AMC file states no frame rate: CMU's 120 unless told
    assert amc.fps == 120.0
    slow = read_motion(cmu_dir / "07" / "07_01.amc", missing_value=0.0, fps=30.0)
    assert slow.fps == 30.0
    np.testing.assert_array_equal(slow.angles, amc.angles)


def test_read_motion_passes_fps_to_a_csv_without_metadata(tmp_path, seq):
    lines = write_csv(tmp_path / "m.csv", seq).read_text().splitlines()
    plain = tmp_path / "plain.csv"
    plain.write_text("\n".join(lines[1:]) + "\n")
    with pytest.raises(ParseError, match="no frame rate"):
        read_motion(plain)
    got = read_motion(plain, fps=seq.fps)
    assert got.fps == seq.fps and got.names == seq.names
    np.testing.assert_allclose(got.angles, seq.angles, equal_nan=True)


def test_motion_files_in_other_units_are_refused(tmp_path, seq):
    text = write_csv(tmp_path / "m.csv", seq).read_text()
    assert '"units": "radians; metres for .tx/.ty/.tz columns"' in text
    (tmp_path / "deg.csv").write_text(text.replace('"units": "radians;', '"units": "degrees;'))
    with pytest.raises(ParseError, match=r"deg\.csv:1: the header states units 'degrees"):
        read_csv(tmp_path / "deg.csv")
    # a header that says radians in its own words is read
    (tmp_path / "rad.csv").write_text(text.replace(
        '"units": "radians; metres for .tx/.ty/.tz columns"', '"units": "Radians "'))
    _same(read_csv(tmp_path / "rad.csv"), seq)
    # lengths in millimetres were read as metres: the angle half alone was checked
    for stated in ("radians; millimetres for .tx/.ty/.tz columns", "rad; cm"):
        (tmp_path / "mm.csv").write_text(text.replace(
            '"units": "radians; metres for .tx/.ty/.tz columns"', f'"units": "{stated}"'))
        with pytest.raises(ParseError, match=f"units '{stated}'.*lengths to metres"):
            read_csv(tmp_path / "mm.csv")
    header = json.loads(np.load(save_npz(tmp_path / "m.npz", seq))["header"][()])
    header["units"] = "degrees"
    np.savez(tmp_path / "deg.npz", angles=seq.angles, names=np.array(seq.names),
             header=np.array(json.dumps(header)))
    with pytest.raises(ParseError, match="units 'degrees'"):
        load_npz(tmp_path / "deg.npz")


@pytest.mark.parametrize("edit, match", [
    # dropped without a word, as load_npz's header refuses them: a misspelt key's value
    # was lost (the label, the units) or another took its place (fps= for "fsp")
    (('"units":', '"unit":'), r"unknown field\(s\) 'unit'.*did you mean 'units'\?"),
    (('"label":', '"lable":'), r"unknown field\(s\) 'lable'.*did you mean 'label'\?"),
    (('"fps": 60.0', '"fsp": 60.0'), r"unknown field\(s\) 'fsp'.*did you mean 'fps'\?"),
    (('"fps":', '"source": "x", "fps":'), r"unknown field\(s\) 'source': it holds format, "
     "format_version, fps, subject, trial, label, units, n_frames$"),
])
def test_csv_metadata_line_refuses_unknown_keys(tmp_path, seq, edit, match):
    text = write_csv(tmp_path / "m.csv", seq).read_text()
    assert edit[0] in text
    path = tmp_path / "keys.csv"
    path.write_text(text.replace(edit[0], edit[1], 1))
    with pytest.raises(ParseError, match=match) as info:
        read_csv(path, fps=seq.fps)
    assert info.value.path == str(path) and info.value.line == 1


@pytest.mark.parametrize("stated", [
    # metres for some columns and other units for others was read as metres throughout
    "radians; metres for .tx/.ty columns; millimetres for .tz",
    "radians; metres for .tx/.ty/.tz columns; degrees for .rz",
    "radians; metres for the roots",
    "radians (degrees for the fingers)",
    "radians; metres; millimetres",
])
def test_csv_units_with_more_than_the_writer_writes_are_refused(tmp_path, seq, stated):
    text = write_csv(tmp_path / "m.csv", seq).read_text()
    path = tmp_path / "more.csv"
    path.write_text(text.replace('"units": "radians; metres for .tx/.ty/.tz columns"',
                                 f'"units": "{stated}"'))
    with pytest.raises(ParseError, match=r"more\.csv:1: the header states units"):
        read_csv(path)


def test_csv_units_in_the_writers_words_are_read(tmp_path, seq):
    text = write_csv(tmp_path / "m.csv", seq).read_text()
    for stated in ("RADIANS;  Metres  for .tx/.ty/.tz columns", "rad; m", "radian;meters",
                   "radians"):
        path = tmp_path / "same.csv"
        path.write_text(text.replace('"units": "radians; metres for .tx/.ty/.tz columns"',
                                     f'"units": "{stated}"'))
        _same(read_csv(path), seq)


def test_npy_and_npz_files_fail_alike(tmp_path, monkeypatch):
    # read_npy and read_npz_arrays were near-copies: read_npy let numpy's MemoryError of a
    # header claiming a huge shape through, read_npz_arrays a raw PermissionError
    import io as io_

    from eigenwalk.io import _npz

    buffer = io_.BytesIO()
    np.lib.format.write_array_header_1_0(
        buffer, {"descr": "<f8", "fortran_order": False, "shape": (10**12, 10**6)})
    (tmp_path / "huge.npy").write_bytes(buffer.getvalue() + bytes(16))
    with pytest.raises(ParseError, match="huge.npy: claims a shape too large to hold in "
                                         "memory; its header is damaged"):
        _npz.read_npy(tmp_path / "huge.npy")
    (tmp_path / "folder.npz").mkdir()
    for read, suffix in ((_npz.read_npy, ".npy"), (lambda p: _npz.read_npz_arrays(p, []),
                                                   ".npz")):
        with pytest.raises(ParseError, match=f"cannot read the \\{suffix} file: it is a "
                                             "folder, not a file"):
            read(tmp_path / "folder.npz")
        with pytest.raises(ParseError, match=f"cannot read the \\{suffix} file: no such file"):
            read(tmp_path / "absent")

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    np.save(tmp_path / "a.npy", np.zeros(2))
    monkeypatch.setattr(_npz, "open", denied, raising=False)
    for read, suffix in ((_npz.read_npy, ".npy"), (lambda p: _npz.read_npz_arrays(p, []),
                                                   ".npz")):
        with pytest.raises(ParseError, match=f"cannot read the \\{suffix} file: Permission "
                                             "denied"):
            read(tmp_path / "a.npy")


def test_a_csv_without_eigenwalks_header_line_may_lack_its_final_newline(tmp_path):
    # '\n'.join(rows), a common way to write one, warned on every read
    path = tmp_path / "hand.csv"
    path.write_text("a.rx,b.rx\n0.1,0.2\n0.3,0.4")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(read_csv(path, fps=120).angles, [[0.1, 0.2], [0.3, 0.4]])


def test_csv_errors_say_how_numpy_and_pandas_files_differ(tmp_path):
    data = np.array([[0.1, 0.2], [0.3, 0.4]])
    path = tmp_path / "np.csv"
    np.savetxt(path, data, delimiter=",", header="a.rx,b.rx")
    with pytest.raises(ParseError, match=r"np.csv:2: the header row holds numbers, not "
                                         r"names: .*numpy.savetxt comments its header: pass "
                                         r"comments=''\)$"):
        read_csv(path, fps=120)
    np.savetxt(path, data, delimiter=",", header="a.rx,b.rx", comments="")
    np.testing.assert_allclose(read_csv(path, fps=120).angles, data)
    path = tmp_path / "pd.csv"
    path.write_text(",a.rx,b.rx\n0,0.1,0.2\n1,0.3,0.4\n")
    with pytest.raises(ParseError, match=r"pd.csv:1: empty column name in the header row "
                                         r"\(column 1\): an index column\? pandas writes "
                                         r"one unless to_csv\(..., index=False\)$"):
        read_csv(path, fps=120)
