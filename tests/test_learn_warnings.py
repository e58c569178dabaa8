"""Learning's warnings name the caller's line, whichever entry point was called."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from eigenwalk import MotionSequence
from eigenwalk._warnings import warn
from eigenwalk.learn import FunctionalPCA, estimate_period, fit_model, learn_prior

_NAMES = ("a.rx", "b.rx", "c.rx")


def _walk(n_frames, trial, period=100, seed=0, wrap=False):
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames)
    x = np.stack([0.5 * np.sin(2 * np.pi * t / period + k)
                  + 0.2 * np.sin(4 * np.pi * t / period + k) for k in range(3)], axis=1)
    x = x + 0.03 * rng.standard_normal(x.shape)
    if wrap:
        x[:, 0] = np.angle(np.exp(1j * (x[:, 0] + np.pi)))
    return MotionSequence(x, _NAMES, fps=120, trial=trial)


@pytest.fixture(scope="module")
def walks():
    return [_walk(400, str(i), seed=i) for i in range(3)]


def _recorded(call):
    """The warnings of ``call`` (a one-line lambda), and the line it stands on."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        call()
    return caught, call.__code__.co_firstlineno


def _assert_at_caller(caught, line, expected):
    texts = [str(w.message) for w in caught]
    for pattern in expected:
        assert any(pattern in text for text in texts), (pattern, texts)
    for w in caught:
        assert (w.filename, w.lineno) == (__file__, line), (w.filename, w.lineno,
                                                            str(w.message)[:80])


_MANY = ("jump(s) by more than pi", "has the same values as", "longest candidate that fits",
         "varies less than the noise", "shorter than two of its cycles",
         "the functional PCA stopped after max_iter=1")


@pytest.mark.parametrize("entry", [learn_prior, fit_model])
def test_warnings_name_the_line_that_called_learning(walks, entry):
    # learn_prior gave the FPCA's and the period estimate's lines of pipeline.py, and
    # fit_model the pipeline's own warnings one frame above its caller ("sys", line 1)
    seqs = walks + [_walk(150, "short", seed=9), walks[0], _walk(400, "w", seed=5, wrap=True)]
    caught, line = _recorded(lambda: entry(seqs, 2, quiet=True, max_iter=1))
    _assert_at_caller(caught, line, _MANY)


def test_range_edge_and_outlier_warnings_name_the_line_that_called_learning(walks):
    caught, line = _recorded(lambda: learn_prior(walks, 2, range(50, 80), quiet=True))
    _assert_at_caller(caught, line, ["shortest candidate asked for",
                                     "periods are the shortest candidate"])
    slow = _walk(800, "slow", period=200, seed=7)
    caught, line = _recorded(lambda: fit_model(walks + [slow], 2, quiet=True))
    _assert_at_caller(caught, line, ["period 200 frames against the set's median 100"])


def test_the_stages_called_directly_still_warn_at_their_caller(walks):
    short = _walk(150, "short", seed=9)
    caught, line = _recorded(lambda: estimate_period(short, range(50, 251)))
    _assert_at_caller(caught, line, ["longest candidate that fits"])
    fpca = FunctionalPCA(n_components=2, max_iter=1)
    caught, line = _recorded(lambda: fpca.fit(walks, [100, 100, 100], [0, 0, 0]))
    _assert_at_caller(caught, line, ["the functional PCA stopped after max_iter=1"])


def test_the_duplicate_warning_names_the_items(walks):
    # the same walk twice had one name twice: "cmu/16/16_15.amc has the same values as
    # cmu/16/16_15.amc"
    with pytest.warns(UserWarning, match=r"sequence 1 \(item 3 of seqs\) has the same "
                                         r"values as sequence 1 \(item 1\)"):
        fit_model([*walks, walks[1]], 2, quiet=True)


def test_warn_keeps_the_category_and_stops_at_the_first_frame_outside():
    caught, line = _recorded(lambda: warn("planted", RuntimeWarning))
    assert [(w.category, str(w.message)) for w in caught] == [(RuntimeWarning, "planted")]
    _assert_at_caller(caught, line, ["planted"])
