"""Counts given as NaN, None, text or bools get the checks' own errors, never int()'s."""

from __future__ import annotations

import numpy as np
import pytest

from eigenwalk import InputError
from eigenwalk._numbers import flag, whole
from eigenwalk.datasets import synthetic_walks
from eigenwalk.filters.moves import metropolis_move
from eigenwalk.learn import align
from eigenwalk.learn.fpca import FunctionalPCA
from eigenwalk.tracking import LikelihoodParams
from eigenwalk.tracking.state import CyclicLayout


def test_whole_numbers():
    assert [whole(v) for v in (3, 3.0, np.int64(4), np.float32(2.0), -1)] == [3, 3, 4, 2, -1]
    for value in (2.5, np.nan, np.inf, None, "3", True, np.bool_(False), [1]):
        assert whole(value) is None


@pytest.mark.parametrize("bad", [np.nan, None, "4", 2.5, True])
def test_counts_are_refused_by_name(bad):
    walks = synthetic_walks(1, 2, rng=0)
    checks = [
        (lambda: LikelihoodParams(chunk=bad), "chunk must be an integer"),
        (lambda: CyclicLayout(bad), "n_components must be an integer"),
        (lambda: align(walks, [120, 120], n_knots=bad), "n_knots must be an integer"),
        (lambda: align(walks, [120, 120], max_iter=bad), "max_iter must be an integer"),
        (lambda: FunctionalPCA(n_components=bad).fit(walks, [120, 120], [0, 0]),
         "n_components must be an integer"),
        (lambda: metropolis_move(np.zeros((3, 1)), lambda x: np.zeros(len(x)), 0.1,
                                 np.random.default_rng(0), n_steps=bad),
         "n_steps must be an integer"),
    ]
    for call, message in checks:
        with pytest.raises(InputError, match=message):
            call()


def test_a_whole_float_chunk_is_stored_as_an_int():
    assert LikelihoodParams(chunk=64.0).chunk == 64
    assert type(LikelihoodParams(chunk=64.0).chunk) is int


def test_same_rate_has_one_tolerance_and_refuses_what_is_no_number():
    from eigenwalk._numbers import same_rate

    # an AVI's 33333 us per frame is the same rate as 30, NTSC's 29.97 is not
    assert same_rate(1e6 / 33333, 30) and same_rate(60, 60.0)
    assert not same_rate(29.97, 30) and not same_rate(120, 60)
    for value in (True, "30", None, float("nan")):
        with pytest.raises(InputError, match="a frame rate must be a number, got"):
            same_rate(value, 30)


def test_flag_takes_bools_and_refuses_what_python_would_take_for_one():
    assert flag(True, "x") is True and flag(np.bool_(False), "x") is False
    assert flag(None, "quiet", optional=True) is None
    for bad in ("yes", "no", 1, 0.0, None):
        with pytest.raises(InputError, match=f"x must be True or False, got {bad!r}"):
            flag(bad, "x")
    with pytest.raises(InputError, match="quiet must be True, False or None, got 'no'"):
        flag("no", "quiet", optional=True)
