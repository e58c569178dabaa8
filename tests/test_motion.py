import numpy as np
import pytest

from eigenwalk import InputError, MotionSequence


def make(T=10, names=("a.rx", "b.ry", "root.tx")):
    rng = np.random.default_rng(0)
    return MotionSequence(rng.normal(size=(T, len(names))), names, fps=60, subject="01",
                          trial="02", label="walk")


def test_slicing_keeps_metadata_and_values():
    seq = make()
    part = seq[2:5]
    assert part.n_frames == 3 and part.names == seq.names and part.fps == 60
    np.testing.assert_array_equal(part.angles, seq.angles[2:5])
    assert part.subject == "01" and part.label == "walk"


def test_one_frame_by_index_and_out_of_range():
    seq = make()
    np.testing.assert_array_equal(seq[3].angles, seq.angles[3:4])
    np.testing.assert_array_equal(seq[-1].angles, seq.angles[-1:])
    np.testing.assert_array_equal(seq[-10].angles, seq.angles[:1])
    for bad in (10, -11, np.int64(1000)):
        with pytest.raises(IndexError, match="out of range .*10 frames"):
            seq[bad]


def test_names_must_not_be_one_string():
    # a string is a sequence of one-letter names, which it never means
    with pytest.raises(InputError, match="not the single string 'ab'"):
        MotionSequence(np.zeros((3, 2)), "ab")


def test_select_reorders_columns():
    seq = make()
    sub = seq.select(["root.tx", "a.rx"])
    np.testing.assert_array_equal(sub.angles, seq.angles[:, [2, 0]])
    assert sub.names == ("root.tx", "a.rx")
    with pytest.raises(InputError, match="nope"):
        seq.select(["nope"])


def test_mask_and_missing_fraction():
    angles = np.ones((4, 2))
    angles[0, 0] = angles[3, 1] = np.nan
    seq = MotionSequence(angles, ["a", "b"])
    assert seq.missing_fraction == pytest.approx(2 / 8)
    assert seq.mask.sum() == 6 and not seq.mask[0, 0]


def test_angle_columns_marks_translations():
    assert make().angle_columns.tolist() == [True, True, False]


@pytest.mark.parametrize("kwargs, message", [
    (dict(angles=np.zeros((3, 2)), names=["a"]), "names has 1"),
    (dict(angles=np.zeros((3, 2)), names=["a", "a"]), "unique"),
    (dict(angles=np.zeros((3, 2, 1)), names=["a", "b"]), "shape"),
    (dict(angles=np.full((3, 1), np.inf), names=["a"]), "inf"),
    (dict(angles=np.zeros((3, 1)), names=["a"], fps=0), "fps"),
])
def test_bad_input_is_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        MotionSequence(**kwargs)


def test_values_are_read_only():
    seq = make()
    with pytest.raises(ValueError):
        seq.angles[0, 0] = 1.0


@pytest.mark.parametrize("angles, message", [
    ([[True, False]], "dtype bool"),
    ([["1.5", "2"]], "dtype <U"),
    ([[None, 1.0]], "dtype object"),
    (np.array([[1.0 + 1.0j, 2.0]]), "dtype complex"),
    ([[1.0, 2.0], [3.0]], "unequal lengths"),
])
def test_angles_that_are_not_real_numbers_are_refused(angles, message):
    # numpy would take True as 1, parse "1.5", read None as NaN (a missing value) and
    # drop an imaginary part
    with pytest.raises(InputError, match=f"angles must .*{message}"):
        MotionSequence(angles, ["a.rx", "b.rx"], fps=120)
    seq = MotionSequence([[1, 2]], ["a.rx", "b.rx"], fps=120)   # integers are numbers
    assert seq.angles.dtype == np.float64


@pytest.mark.parametrize("names, bad", [(["a", "a\x00"], 1), (["", "b"], 0), ([1, "b"], 0),
                                        ([b"a", "b"], 0)])
def test_column_names_are_strings_that_a_saved_file_keeps(names, bad):
    # a NUL was dropped by numpy's string arrays on save (['a', 'a\x00'] then read back as
    # the name 'a' twice), [1, 'b'] became ('1', 'b')
    with pytest.raises(InputError, match=rf"names\[{bad}\] is .*: column names must be "
                                         r"non-empty strings without NUL characters"):
        MotionSequence(np.zeros((3, 2)), names)
