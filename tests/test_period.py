"""Period estimation: SNR curve against a slow reference, multiples, NaN, CMU walks."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from eigenwalk import InputError, MotionSequence
from eigenwalk.learn import estimate_period, snr_curve
from eigenwalk.learn.period import candidate_periods

from conftest import TRAINING_SUBJECTS


def reference_snr(z: np.ndarray, periods) -> np.ndarray:
    """DESIGN.md's signal, noise and ratio, one period and angle at a time."""
    out = np.full((len(periods), z.shape[1]), np.nan)
    for i, p in enumerate(periods):
        for a in range(z.shape[1]):
            col = z[:, a]
            seen = ~np.isnan(col)
            x = col - col[seen].mean()
            phase = np.arange(len(col)) % p
            means = {}
            for k in range(p):
                here = seen & (phase == k)
                if here.any():
                    means[k] = x[here].mean()
            signal = sum(v * v for v in means.values()) / len(means)
            residual = sum((x[t] - means[phase[t]]) ** 2 for t in np.flatnonzero(seen))
            dof = seen.sum() - len(means)
            # too few residual degrees of freedom (a quarter of the phases): undefined
            if dof >= max(1, 0.25 * len(means)):
                out[i, a] = signal / (residual / dof)
    return out


def walk(n_frames: int, period: float, rng, n_angles: int = 4, noise: float = 0.05,
         phase0: float = 0.3) -> np.ndarray:
    """Harmonic curves with a chosen (possibly fractional) period plus white noise."""
    t = np.arange(n_frames)[:, None]
    a = np.arange(n_angles)[None, :]
    w = 2 * np.pi * (t / period + phase0)
    clean = (np.sin(w + a) + 0.4 * np.cos(2 * w + 0.5 * a) + 0.2 * np.sin(3 * w - a))
    return clean + noise * rng.standard_normal(clean.shape)


def test_vectorised_curve_matches_slow_reference_with_missing():
    rng = np.random.default_rng(1)
    z = walk(260, 61.3, rng, n_angles=3)
    z[rng.random(z.shape) < 0.15] = np.nan
    z[40:70, 1] = np.nan
    periods = [50, 51, 61, 62, 97, 130]
    used, per_angle = snr_curve(z, periods, per_angle=True)
    assert used.tolist() == periods
    np.testing.assert_allclose(per_angle, reference_snr(z, periods), rtol=1e-9)
    _, summed = snr_curve(z, periods)
    np.testing.assert_allclose(summed, np.nansum(reference_snr(z, periods), axis=1),
                               rtol=1e-9)


@settings(max_examples=25, deadline=None)
@given(n_frames=st.integers(12, 60), seed=st.integers(0, 2 ** 16),
       missing=st.floats(0.0, 0.4))
def test_curve_matches_reference_on_random_input(n_frames, seed, missing):
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((n_frames, 2))
    z[rng.random(z.shape) < missing] = np.nan
    z[0] = 1.0  # keep every column observed somewhere
    periods = list(range(2, n_frames // 2 + 1))
    _, per_angle = snr_curve(z, periods, per_angle=True)
    np.testing.assert_allclose(per_angle, reference_snr(z, periods), rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("period", [97, 118, 133, 161])
def test_integer_period_is_found(period):
    rng = np.random.default_rng(period)
    z = walk(3 * period + 40, period, rng)
    assert estimate_period(z).period == period


def test_fractional_period_is_not_returned_as_a_multiple():
    # 99.5 frames: 2p = 199 folds exactly while 99 and 100 drift half a frame per
    # cycle, so with little noise the maximiser is the multiple
    rng = np.random.default_rng(3)
    z = walk(640, 99.5, rng, noise=0.002)
    est = estimate_period(z)
    assert est.best in (198, 199, 200)
    assert est.period in (99, 100)


@pytest.mark.parametrize("period, n_cycles, fps", [(100.5, 40, 120.0), (100.5, 60, 120.0),
                                                   (27.5, 20, 30.0), (27.5, 30, 30.0)])
def test_fractional_period_over_many_cycles_is_not_returned_as_a_multiple(period, n_cycles,
                                                                          fps):
    # Over many cycles the whole periods next to it drift far enough to blur their fold:
    # at 60 cycles of 100.5 frames 100 and 101 explained 0.74 of what 201 does, at 30 of
    # 27.5 frames 27 and 28 0.31-0.36, below MULTIPLE_RATIO, and 201 or 55 was returned.
    t = np.arange(int(period * n_cycles))
    seq = MotionSequence(np.sin(2 * np.pi * t / period)[:, None], ["a.rx"], fps=fps)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        est = estimate_period(seq)
    assert abs(est.best - 2 * period) <= 1                  # the maximiser is the multiple
    assert est.period in (math.floor(period), math.ceil(period))
    # a periodic sequence is not called perhaps not periodic, though its whole period
    # drifts: half a cycle over 30 cycles of 27.5 frames, a fold weaker than the noise
    messages = [str(w.message) for w in caught]
    assert not any("may not be periodic" in m for m in messages)
    drifting = [m for m in messages if "drifts against the estimate" in m]
    assert len(drifting) == (n_cycles == 30)


@pytest.mark.parametrize("period", [117, 121, 131])
def test_half_of_an_odd_period_of_an_antisymmetric_pair_is_not_chosen(period):
    # half the period is no whole number: folded there without drift, the swapped legs
    # still explain a small part (0.08) of what the period does
    rng = np.random.default_rng(5)
    t = np.arange(5 * period)[:, None]
    w = 2 * np.pi * t / period
    z = np.c_[np.sin(w) + 0.3 * np.sin(2 * w), np.sin(w + np.pi) + 0.3 * np.sin(2 * w)]
    z = z + 0.02 * rng.standard_normal(z.shape)
    assert estimate_period(z).period == period


def test_three_times_the_period_is_reduced():
    rng = np.random.default_rng(4)
    z = walk(1000, 54.2, rng, noise=0.001)
    est = estimate_period(z, range(50, 251))
    assert est.period in (54, 55)


@pytest.mark.parametrize("fundamental", [0.15, 0.3, 0.45])
def test_dominant_second_harmonic_does_not_halve_the_period(fundamental):
    # the phase means at 50 frames explain 0.83-0.98 of what those at 100 do, but the
    # fundamental stands far above the noise: the cycle does not repeat within 100 frames
    t = np.arange(700)
    rng = np.random.default_rng(5)
    z = (fundamental * np.sin(2 * np.pi * t / 100) + np.sin(4 * np.pi * t / 100)
         + 0.02 * rng.standard_normal(t.size))[:, None]
    assert estimate_period(z, range(30, 300)).period == 100


@pytest.mark.parametrize("period, seed", [(133.4, 0), (133.4, 1), (97.3, 0), (61.7, 2)])
def test_a_harmonic_of_one_angle_does_not_make_three_halves_of_the_period(period, seed):
    # Angle a is a pure second harmonic, angle b a clear fundamental. The summed SNR peaks
    # at an odd multiple of a's half period close to whole frames (3/2 or 5/2 of the
    # period), where b hardly folds, and whose sub-multiples miss the period.
    n = int(5.2 * period)
    t = np.arange(n)
    rng = np.random.default_rng(seed)
    z = np.c_[np.sin(4 * np.pi * t / period), 0.3 * np.sin(2 * np.pi * t / period + 1)]
    z = z + 0.02 * rng.standard_normal(z.shape)
    estimate = estimate_period(z)
    cycles = estimate.best / period
    assert abs(cycles - round(cycles)) > 0.4          # the maximiser is no multiple
    assert abs(estimate.period - period) <= 1.0


def test_half_period_of_an_antisymmetric_pair_is_not_chosen():
    # left/right legs half a cycle apart: at p/2 they swap, which folds badly
    rng = np.random.default_rng(5)
    t = np.arange(600)[:, None]
    w = 2 * np.pi * t / 120
    z = np.c_[np.sin(w) + 0.3 * np.sin(2 * w), np.sin(w + np.pi) + 0.3 * np.sin(2 * w)]
    z = z + 0.02 * rng.standard_normal(z.shape)
    assert estimate_period(z).period == 120


@pytest.mark.filterwarnings("ignore:.*may not be periodic:UserWarning")
@pytest.mark.parametrize("noise, n_cycles", [(1.2, 5), (1.5, 10)])
def test_noise_above_the_signal_does_not_double_the_period(noise, n_cycles):
    # noise 1.5 and 1.9 times the cycle's RMS (0.77): each phase mean carries noise of
    # variance noise**2 / (its frames), so that the phase means at 2p explained about
    # twice as much of the noise as those at p, and p fell short of MULTIPLE_RATIO of 2p
    # (3 and 4 of these 12 walks found their period; the others 1.9-2.05 times it)
    for seed in range(12):
        rng = np.random.default_rng(seed)
        period = rng.uniform(90, 140)
        z = walk(int(n_cycles * period), period, rng, n_angles=6, noise=noise)
        assert abs(estimate_period(z).period / period - 1) <= 0.03, seed


def test_missing_values_do_not_move_the_estimate():
    rng = np.random.default_rng(6)
    z = walk(450, 124, rng)
    holed = z.copy()
    for start in rng.integers(0, 400, size=12):
        holed[start:start + 30, rng.integers(0, 4)] = np.nan
    assert abs(estimate_period(holed).period - 124) <= 1


def test_candidates_need_two_full_cycles():
    z = walk(300, 110, np.random.default_rng(7))
    used, snr = snr_curve(z, range(50, 251))
    assert used[0] == 50 and used[-1] == 150 and snr.shape == used.shape
    assert candidate_periods(301).max() == 150


@pytest.mark.parametrize("n_frames, period", [(240, 120), (300, 150)])
def test_period_of_exactly_two_full_cycles_is_found(n_frames, period):
    # the largest usable candidate: each phase mean rests on two frames
    z = walk(n_frames, period, np.random.default_rng(n_frames))
    # a cycle that long cannot be told from a longer one: found, with a warning
    with pytest.warns(UserWarning, match="may be longer than half the sequence"):
        est = estimate_period(z)
    assert est.periods[-1] == period and est.period == period and est.at_limit
    # asked for candidates up to the limit only, it is taken as it is
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert estimate_period(z, range(50, period + 1)).period == period


# At the limit of 93 frames a cycle of 118.8 folds worse than its noise: it is also warned
# about as perhaps not periodic, which test_white_noise_is_warned_about... covers.
@pytest.mark.filterwarnings("ignore:.*may not be periodic:UserWarning")
@pytest.mark.parametrize("n_frames, period", [(200, 120), (186, 118.8)])
def test_a_cycle_longer_than_half_the_sequence_is_warned_about(n_frames, period):
    # The summed ratio rises up to the longest candidate that fits two cycles, which
    # was returned as the period without a word.
    rng = np.random.default_rng(3)
    t = np.arange(n_frames)
    z = np.column_stack([np.sin(2 * np.pi * t / period + phase) for phase in (0.0, 1.0)])
    z += 0.01 * rng.standard_normal(z.shape)
    with pytest.warns(UserWarning, match=f"its {n_frames} frames .{n_frames // 2}."):
        est = estimate_period(z)
    assert est.at_limit and est.period == n_frames // 2
    longer = np.column_stack([np.sin(2 * np.pi * np.arange(600) / period + phase)
                              for phase in (0.0, 1.0)])
    assert not estimate_period(longer).at_limit


def test_missing_phases_and_sparse_angles_do_not_move_the_period():
    # Occlusion runs left phases of the best candidate without observations (their mean
    # of 0 put energy in every harmonic, so a doubled period was kept), and an angle seen
    # in few frames had a noise estimate of one or two degrees of freedom whose chance
    # smallness outweighed every other angle's ratio.
    from eigenwalk.datasets import synthetic_walk_truth, synthetic_walks

    wrong = []
    for seed in range(4):
        for fraction, run in ((0.2, (30, 120)), (0.2, (60, 200))):
            kw = dict(missing_fraction=fraction, occlusion_run=run, include_root=False)
            walks = synthetic_walks(2, 4, rng=seed, **kw)
            truths = synthetic_walk_truth(2, 4, rng=seed, **kw)
            for seq, truth in zip(walks, truths):
                period = estimate_period(seq).period
                if abs(period - truth.period) > 3:
                    wrong.append((seed, fraction, run, period, round(truth.period, 1)))
    assert wrong == []


def sinusoid_and_second_harmonic(seed: int, n_angles: int, dropout: float) -> np.ndarray:
    """500 frames, 5 cycles of 100: each angle sin + 0.3 of its second harmonic (random
    phases), noise 0.01, a random ``dropout`` fraction of the values missing."""
    rng = np.random.default_rng(seed)
    t = np.arange(500)
    z = np.stack([np.sin(2 * np.pi * t / 100 + rng.uniform(0, 6))
                  + 0.3 * np.sin(4 * np.pi * t / 100 + rng.uniform(0, 6))
                  for _ in range(n_angles)], 1)
    z += 0.01 * rng.standard_normal(z.shape)
    z[rng.random(z.shape) < dropout] = np.nan
    return z


@pytest.mark.parametrize("n_angles", [1, 6])
def test_random_frame_dropout_does_not_double_the_period(n_angles):
    # At 200 frames every angle has phases without observations; their means entered
    # the repetition test as 0, energy at every harmonic, and 200 was returned in 18
    # (1 angle) and 25 (6 angles) of these 40 cases, with no warning.
    periods = [estimate_period(sinusoid_and_second_harmonic(seed, n_angles, 0.3)).period
               for seed in range(40)]
    assert periods == [100] * 40


def test_random_frame_dropout_keeps_the_period_of_a_dominant_second_harmonic():
    # 200 frames were returned (the empty phases of its fold at 200 again); tested at
    # its observed phases only, the cycle at 100 still does not repeat within it
    t = np.arange(700)
    rng = np.random.default_rng(5)
    for fundamental in (0.15, 0.3, 0.45):
        z = (fundamental * np.sin(2 * np.pi * t / 100) + np.sin(4 * np.pi * t / 100)
             + 0.02 * rng.standard_normal(t.size))[:, None]
        z[rng.random(z.shape) < 0.4] = np.nan
        assert estimate_period(z, range(30, 300)).period == 100


def test_too_short_sequence_is_an_error():
    seq = MotionSequence(np.zeros((99, 2)), ["a.rx", "b.rx"], subject="07", trial="01")
    with pytest.raises(InputError, match=r"07_01.*99 frames.*at least 100"):
        estimate_period(seq)


def test_entirely_missing_angle_is_an_error_naming_it():
    z = walk(400, 120, np.random.default_rng(8))
    z[:, 2] = np.nan
    seq = MotionSequence(z, ["a.rx", "b.rx", "c.rx", "d.rx"])
    with pytest.raises(InputError, match="c.rx"):
        estimate_period(seq)


def test_bad_candidates_are_errors():
    z = walk(400, 120, np.random.default_rng(9))
    with pytest.raises(InputError, match="integers"):
        snr_curve(z, [50.5, 60])
    with pytest.raises(InputError, match=">= 2"):
        snr_curve(z, [1, 60])
    with pytest.raises(InputError, match="empty"):
        snr_curve(z, [])


def test_constant_angle_contributes_nothing():
    z = walk(400, 120, np.random.default_rng(10), n_angles=2)
    z = np.c_[z, np.full(400, 0.7)]
    _, per_angle = snr_curve(z, range(50, 201), per_angle=True)
    assert np.all(per_angle[:, 2] == 0)
    assert estimate_period(z).period == 120


def test_white_noise_scores_near_zero_at_every_period():
    # the paper's Figure 2 top row: white noise has no peak. Its phase means are noise
    # of variance p / T, so the ratio is about p / T (0.01 to 0.05 here), against
    # hundreds at the period of a walk
    z = np.random.default_rng(11).standard_normal((5000, 1))
    periods, snr = snr_curve(z, range(50, 251))
    ratio = snr / (periods / 5000)
    # each value is a mean of p squared phase means: relative sd about sqrt(2 / p)
    assert np.all(np.abs(ratio - 1) < 4 * np.sqrt(2 / periods))
    assert abs(ratio.mean() - 1) < 0.05


def average_squared_difference_period(z: np.ndarray, low: int = 50, high: int = 250) -> int:
    """Independent estimate: lag minimising the mean squared difference z(t + p) - z(t).

    Radians, all angles pooled, so that the large leg angles that carry the gait
    dominate; lags with two full cycles, as for the SNR curve.
    """
    centred = z - np.nanmean(z, axis=0)
    lags = np.arange(low, min(high, len(z) // 2) + 1)
    asdf = [np.nanmean((centred[p:] - centred[:-p]) ** 2) for p in lags]
    return int(lags[int(np.argmin(asdf))])


@pytest.mark.cmu
def test_cmu_training_periods_agree_with_independent_estimate(cmu_dir):
    from eigenwalk.io import read_cmu_walks

    seqs = read_cmu_walks(cmu_dir, TRAINING_SUBJECTS, quiet=True)
    assert len(seqs) == 44
    ours = np.array([estimate_period(s).period for s in seqs])
    other = np.array([average_squared_difference_period(s.angles) for s in seqs])
    gap = np.abs(ours - other)
    assert gap.max() <= 3, [(s.subject, s.trial, a, b) for s, a, b, g
                            in zip(seqs, ours, other, gap) if g > 3]
    assert np.mean(gap <= 1) >= 0.9
    # never a multiple: CMU walking cycles are 1 to 1.4 s
    assert ours.min() >= 100 and ours.max() <= 170


def test_default_periods_span_the_same_seconds_at_every_frame_rate():
    from eigenwalk.learn import DEFAULT_PERIODS, default_periods

    assert default_periods(120) == DEFAULT_PERIODS == range(50, 251)
    for fps in (24, 25, 29.97, 30, 50, 60, 100, 240):
        periods = default_periods(fps)
        # every whole frame within 50/120 s .. 250/120 s, and none outside
        inside = [p for p in range(2, 1000) if 50 / 120 <= p / fps <= 250 / 120]
        assert list(periods) == inside, fps
    assert default_periods(1)[0] == 2
    for bad in (0, -30, float("nan"), "30"):
        with pytest.raises(InputError, match="fps"):
            default_periods(bad)


@pytest.mark.parametrize("fps", [24.0, 30.0, 60.0])
def test_period_of_a_low_frame_rate_walk_is_found_in_frames_of_its_rate(fps):
    # a 1.1 s cycle: 26.4, 33 and 66 frames, the first two below the 120 fps defaults
    period = 1.1 * fps
    seq = MotionSequence(walk(int(12 * period), period, np.random.default_rng(3)),
                         ["a.rx", "b.rx", "c.rx", "d.rx"], fps=fps)
    assert abs(estimate_period(seq).period - period) <= 1
    used, _ = snr_curve(seq)
    assert used[0] == np.ceil(50 / 120 * fps) and used[-1] <= 250 / 120 * fps
    # an array has no frame rate: the 120 fps candidates, which miss cycles this short
    if period < 50:
        assert estimate_period(seq.angles).period >= 50


@pytest.mark.cmu
def test_cmu_walks_at_lower_frame_rates_keep_their_period_in_seconds(cmu_dir):
    """Every 2nd or 4th frame of training walks: the period in frames divides by 2 or 4
    (the 120 fps candidates of before gave 50-59 frames at 30 fps for cycles of 32-40)."""
    from eigenwalk.io import read_cmu_walks

    seqs = [s for s in read_cmu_walks(cmu_dir, ["07", "08", "16", "39"], quiet=True)
            if s.trial in ("03", "04", "15")]
    assert len(seqs) >= 4
    for seq in seqs:
        full = estimate_period(seq).period
        for step in (2, 4):
            thinned = MotionSequence(seq.angles[::step], seq.names, fps=seq.fps / step)
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                got = estimate_period(thinned).period
            assert abs(got - full / step) <= 1, (seq.describe(), step, got, full / step)


def test_a_constant_sequence_has_no_period():
    # every ratio was 0 and the shortest candidate came back as the period
    with pytest.raises(InputError, match="no angle varies"):
        estimate_period(np.ones((300, 2)))


@pytest.mark.filterwarnings("ignore:.*outside that range:UserWarning")
@pytest.mark.parametrize("n_frames, m", [(600, 3), (1200, 19)])
def test_white_noise_is_warned_about_as_perhaps_not_periodic(n_frames, m):
    # noise got a period (248 frames) with no word: its folded cycle explains about
    # 1 / (number of cycles) of the noise
    z = np.random.default_rng(0).standard_normal((n_frames, m))
    with pytest.warns(UserWarning, match="the folded cycle varies less than the noise "
                                         "around it .* may not be periodic"):
        estimate_period(z)
    # a noisy but clear cycle is not warned about
    t = np.arange(n_frames)
    clear = 2.0 * np.sin(2 * np.pi * t / 120)[:, None] + z
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert abs(estimate_period(clear).period - 120) <= 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_coarse_grid_of_candidates_does_not_give_a_multiple_of_the_period(seed):
    from eigenwalk.datasets import synthetic_walks

    # every 10th frame: best / 2 lies 5 frames from the nearest candidates, beyond the 3%
    # searched; 104 and 113 frames gave 210 and 230
    for period in (104, 113, 127, 126):
        seq = synthetic_walks(1, 1, rng=seed, period=float(period), n_frames=500)[0]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = estimate_period(seq, range(50, 251, 10)).period
        assert abs(found - period) < 10, (period, found)


def test_an_estimate_at_an_end_of_the_candidates_below_a_better_fold_is_warned_about():
    # a cycle of 128 frames asked for candidates up to 125 came back as 125 silently
    from eigenwalk.datasets import synthetic_walks

    seq = synthetic_walks(1, 1, rng=0, period=127.0, n_frames=500)[0]
    assert estimate_period(seq).period == 128
    for periods, end in ((range(50, 126), 125), (range(130, 200), 130)):
        with pytest.warns(UserWarning, match=f"estimated period \\({end} frames\\) is the "
                                             f"(longest|shortest) candidate"):
            est = estimate_period(seq, periods)
        assert est.period == end and est.at_edge and not est.at_limit
    # inside the range, or at an end with nothing better beyond it: no word
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not estimate_period(seq, range(100, 129)).at_edge
        assert not estimate_period(seq, range(128, 200)).at_edge
        assert not estimate_period(seq).at_edge
