"""learn_prior and fill_missing: iteration limits and the inputs they take."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from eigenwalk import InputError
from eigenwalk.datasets import synthetic_walks
from eigenwalk.learn import fill_missing, learn_prior


def test_max_iter_reaches_both_stages_and_is_recorded():
    seqs = synthetic_walks(2, 3, rng=0)
    with pytest.warns(UserWarning, match="functional PCA stopped after max_iter=1"):
        prior = learn_prior(seqs, n_components=2, max_iter=1, quiet=True)
    assert prior.report["alignment"]["n_iter"] == 1
    assert not prior.report["fpca"]["converged"]
    assert prior.metadata["settings"]["max_iter"] == 1
    with pytest.warns(UserWarning, match="functional PCA stopped after max_iter=1"):
        fill_missing(seqs, n_components=2, max_iter=1, quiet=True)
    with pytest.raises(InputError, match="max_iter"):
        learn_prior(seqs, n_components=2, max_iter=0, quiet=True)


def test_what_is_no_list_of_sequences_is_an_input_error():
    seqs = synthetic_walks(2, 2, rng=0)
    # a generator raised TypeError (no len())
    with pytest.raises(InputError, match="got generator; pass list"):
        learn_prior((s for s in seqs), n_components=2, quiet=True)
    with pytest.raises(InputError, match="item 1 is a ndarray"):
        learn_prior([seqs[0], seqs[1].angles], n_components=2, quiet=True)
    with pytest.raises(InputError, match="got generator"):
        fill_missing((s for s in seqs), n_components=2, quiet=True)
    # a whole float counts, as CyclicPrior.sample takes it
    assert learn_prior(seqs, n_components=2.0, quiet=True).n_components == 2


def test_a_sequence_shorter_than_two_cycles_gets_the_others_median_period():
    # it entered the model with the longest candidate fitting two cycles as its period
    seqs = synthetic_walks(3, 2, rng=1, period=(118.0, 122.0), n_frames=480)
    seqs[0] = seqs[0][:200]
    with pytest.warns(UserWarning, match="shorter than two of its cycles"), \
            pytest.warns(UserWarning, match="longest candidate that fits two cycles"):
        prior = learn_prior(seqs, n_components=2, quiet=True)
    periods = [s["period"] for s in prior.report["sequences"]]
    assert periods[0] == int(round(float(np.median(periods[1:])))) and periods[0] > 100
    assert prior.mean_period == pytest.approx(np.mean(periods))


def test_a_short_sequence_keeps_an_estimate_at_its_limit_above_the_others_median():
    # the fold still improved at the limit, so the cycle is at least that long: the
    # others' shorter median (an exaggerated stride among walks) would be further off
    seqs = synthetic_walks(3, 2, rng=1, period=(118.0, 122.0), n_frames=480)
    long = synthetic_walks(1, 1, rng=2, period=(160.0, 160.0), n_frames=300)[0]
    with pytest.warns(UserWarning, match="longest candidate that fits two cycles"):
        prior = learn_prior([long] + seqs, n_components=2, quiet=True)
    periods = [s["period"] for s in prior.report["sequences"]]
    assert periods[0] == 150 > np.median(periods[1:])



def test_most_periods_at_an_end_of_the_candidates_warn_once_about_the_range():
    # --periods 10:20 for 120 frames/s walks of about 120 frames gave every walk a 20-frame
    # period, with a "may not be periodic" warning each and none about the range
    seqs = synthetic_walks(2, 2, rng=1, period=(118.0, 122.0), n_frames=480)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        learn_prior(seqs, n_components=2, periods=range(10, 21), quiet=True)
    about_range = [w for w in caught if "may lie beyond the candidates" in str(w.message)]
    assert len(about_range) == 1
    # (the others fold best at a fraction of their cycle inside the range)
    assert re.match(r"[234] of the 4 sequences' periods are the longest candidate, 20 "
                    r"frames: their cycles may lie beyond the candidates 10\.\.20 \(the "
                    r"default at 120 frames/s is 50\.\.250\); widen them \(--periods\)$",
                    str(about_range[0].message))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        learn_prior(seqs, n_components=2, quiet=True)
