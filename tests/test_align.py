"""Alignment: periodic spline reference, alternating least squares, gauge, CMU walks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline

from eigenwalk import InputError, MotionSequence
from eigenwalk.learn import PeriodicSpline, align, estimate_period
from eigenwalk.learn.align import periodic_basis

from conftest import TRAINING_SUBJECTS

NAMES = ("a.rx", "b.rx", "c.rx")


def true_reference(x: np.ndarray) -> np.ndarray:
    """A smooth periodic curve per angle, clearly asymmetric so that phase is defined."""
    w = 2 * np.pi * np.asarray(x)[..., None]
    k = np.arange(len(NAMES))
    return np.sin(w + k) + 0.5 * np.cos(2 * w - k) + 0.25 * np.sin(3 * w + 2 * k)


def make_sequences(periods, offsets, lengths, noise=0.02, rng=0):
    rng = np.random.default_rng(rng)
    seqs = []
    for p, o, n in zip(periods, offsets, lengths):
        x = ((np.arange(n) + o) % p) / p
        z = true_reference(x) + noise * rng.standard_normal((n, len(NAMES)))
        seqs.append(MotionSequence(z, NAMES))
    return seqs


def circular_gap(a, b, p):
    d = (np.asarray(a) - np.asarray(b)) % p
    return np.minimum(d, p - d)


def test_periodic_spline_matches_scipy_bspline():
    rng = np.random.default_rng(0)
    n = 9
    c = rng.standard_normal((n, 2))
    spline = PeriodicSpline(c)
    # the same spline in SciPy's terms: knots j / n for j = -3..n+3 and the coefficient
    # of the B-spline starting at knot j equal to c[(j + 3) mod n]
    knots = np.arange(-3, n + 4) / n
    coefficients = c[(np.arange(-3, n) + 3) % n]
    x = np.linspace(0, 1, 401, endpoint=False)
    for nu in (0, 1, 2):
        expected = BSpline(knots, coefficients, 3).derivative(nu)(x) if nu else \
            BSpline(knots, coefficients, 3)(x)
        np.testing.assert_allclose(spline(x, nu=nu), expected, rtol=1e-10, atol=1e-10)


def test_periodic_spline_is_c2_across_the_wrap():
    spline = PeriodicSpline(np.random.default_rng(1).standard_normal((12, 3)))
    eps = 1e-9
    for nu in (0, 1, 2):
        np.testing.assert_allclose(spline(np.array([1 - eps]), nu=nu),
                                   spline(np.array([0.0]), nu=nu), atol=1e-5)
    # the derivative formulas agree with finite differences, wrap included
    x = np.array([0.0, 0.37, 0.999])
    h = 1e-6
    np.testing.assert_allclose(spline(x, nu=1), (spline(x + h) - spline(x - h)) / (2 * h),
                               rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(spline(x, nu=2),
                               (spline(x + h, 1) - spline(x - h, 1)) / (2 * h),
                               rtol=1e-4, atol=1e-4)
    # the phase wraps: x and x + 1 are the same point
    np.testing.assert_allclose(spline(x + 1.0), spline(x), atol=1e-12)


def test_alignment_reference_is_c2_across_the_wrap():
    seqs = make_sequences([120, 131, 109], [0, 40, 77], [400, 420, 380])
    result = align(seqs, [120, 131, 109])
    for nu, tol in ((0, 1e-6), (1, 1e-4), (2, 1e-2)):
        np.testing.assert_allclose(result.reference(np.array([1 - 1e-9]), nu),
                                   result.reference(np.array([0.0]), nu), atol=tol)


def test_planted_offsets_are_recovered():
    periods = [120, 131, 109, 140, 125]
    offsets = [0, 40, 77, 13, 100]
    seqs = make_sequences(periods, offsets, [400, 420, 380, 450, 390])
    result = align(seqs, periods)
    assert result.converged
    assert result.offsets[0] == 0
    assert np.all(circular_gap(result.offsets, offsets, np.array(periods)) <= 1)
    # the reference is the planted curve (noise 0.02 rad), up to the sub-frame phase
    # shift that the integer offsets leave free
    x = np.linspace(0, 1, 50, endpoint=False)
    misfit = [np.abs(result.reference(x + d) - true_reference(x)).max()
              for d in np.linspace(-2 / 109, 2 / 109, 81)]
    assert min(misfit) < 0.03


@pytest.mark.parametrize("seed", range(10))
def test_planted_offsets_are_recovered_for_random_shapes(seed):
    # Random smooth references of four harmonics: from all offsets 0 (the paper's start)
    # the iteration ended far from the planted offsets on every such set tried.
    rng = np.random.default_rng(seed)
    harmonics = np.arange(1, 5)
    amplitudes = rng.standard_normal((4, harmonics.size, 2)) / harmonics[:, None]

    def reference(x):
        w = 2 * np.pi * np.asarray(x)[:, None, None] * harmonics
        return (amplitudes[..., 0] * np.cos(w) + amplitudes[..., 1] * np.sin(w)).sum(-1)

    periods, offsets, seqs = [], [], []
    for i in range(6):
        p = int(rng.integers(100, 140))
        o = int(rng.integers(0, p)) if i else 0
        t = np.arange(int(rng.integers(3 * p, 5 * p)))
        z = reference(((t + o) % p) / p) + 0.01 * rng.standard_normal((t.size, 4))
        seqs.append(MotionSequence(z, [f"j{a}.rx" for a in range(4)]))
        periods.append(p)
        offsets.append(o)
    result = align(seqs, periods)
    assert result.converged
    np.testing.assert_array_equal(result.offsets, offsets)


def test_errors_non_increasing_and_equal_to_direct_residual():
    periods = [120, 131, 109, 140]
    seqs = make_sequences(periods, [0, 60, 20, 90], [400, 420, 380, 450], noise=0.2)
    holed = []
    rng = np.random.default_rng(3)
    for seq in seqs:
        z = np.array(seq.angles)
        z[rng.random(z.shape) < 0.2] = np.nan
        holed.append(seq.with_angles(z))
    result = align(holed, periods)
    assert result.converged and result.n_iter >= 1
    assert np.all(np.diff(result.errors) <= 1e-9 * result.errors[0])
    direct = sum(np.nansum((s.angles - result.reference(result.phases(i, s.n_frames))) ** 2)
                 for i, s in enumerate(holed))
    np.testing.assert_allclose(result.errors[-1], direct, rtol=1e-9)


def test_reference_is_the_least_squares_fit_given_the_offsets():
    periods = [120, 131]
    seqs = make_sequences(periods, [0, 30], [300, 320], noise=0.3)
    result = align(seqs, periods, n_knots=8)
    # perturbing any coefficient raises the residual (first-order optimality)
    def residual(coefficients):
        ref = PeriodicSpline(coefficients)
        return sum(np.nansum((s.angles - ref(result.phases(i, s.n_frames))) ** 2)
                   for i, s in enumerate(seqs))
    base = residual(result.reference.coefficients)
    rng = np.random.default_rng(4)
    for _ in range(5):
        bumped = result.reference.coefficients + 1e-3 * rng.standard_normal((8, 3))
        assert residual(bumped) > base


def test_dropping_leading_frames_shifts_only_that_offset():
    periods = [120, 131, 109]
    seqs = make_sequences(periods, [0, 40, 77], [400, 420, 380])
    before = align(seqs, periods)
    shifted = [seqs[0], seqs[1][25:], seqs[2]]
    after = align(shifted, periods)
    assert after.offsets[0] == 0
    assert circular_gap(after.offsets[1], before.offsets[1] + 25, 131) <= 1
    assert circular_gap(after.offsets[2], before.offsets[2], 109) <= 1


def test_bad_input_is_rejected():
    seqs = make_sequences([120, 130], [0, 10], [300, 300])
    with pytest.raises(InputError, match="periods"):
        align(seqs, [120])
    with pytest.raises(InputError, match="periods"):
        align(seqs, [120, 1])
    other = MotionSequence(seqs[1].angles, ("x.rx", "b.rx", "c.rx"))
    with pytest.raises(InputError, match="columns"):
        align([seqs[0], other], [120, 130])
    z = np.array(seqs[1].angles)
    z[:, 1] = np.nan
    with pytest.raises(InputError, match="b.rx"):
        align([seqs[0], seqs[1].with_angles(z)], [120, 130])
    with pytest.raises(InputError, match="n_knots"):
        align(seqs, [120, 130], n_knots=3)
    # raw TypeErrors before (found by a review)
    with pytest.raises(InputError, match="tol must be a number > 0, got 'a'"):
        align(seqs, [120, 130], tol="a")
    with pytest.raises(InputError, match="periods must be 2 integers"):
        align(seqs, ["120", "130"])
    # less than one cycle: the offsets it gave meant nothing
    with pytest.raises(InputError, match="300 frames, less than one cycle of its period 400"):
        align(seqs, [120, 400])


@pytest.mark.cmu
def test_cmu_training_alignment_converges(cmu_dir):
    from eigenwalk.io import read_cmu_walks

    seqs = read_cmu_walks(cmu_dir, TRAINING_SUBJECTS, quiet=True)
    periods = [estimate_period(s).period for s in seqs]
    result = align(seqs, periods)
    assert result.converged
    assert np.all(np.diff(result.errors) <= 1e-9 * result.errors[0])
    # against the least-squares reference of the unaligned walks (all offsets 0)
    index, weight = [], []
    for s, p in zip(seqs, periods):
        i, w = periodic_basis((np.arange(s.n_frames) % p) / p, 20)
        index.append(i)
        weight.append(w)
    index, weight = np.concatenate(index), np.concatenate(weight)
    design = np.zeros((index.shape[0], 20))
    np.add.at(design, (np.arange(index.shape[0])[:, None], index), weight)
    angles = np.concatenate([s.angles for s in seqs])
    unaligned = 0.0
    for a in range(angles.shape[1]):
        seen = ~np.isnan(angles[:, a])
        fit = np.linalg.lstsq(design[seen], angles[seen, a], rcond=None)[0]
        unaligned += np.sum((angles[seen, a] - design[seen] @ fit) ** 2)
    assert result.errors[-1] < 0.6 * unaligned
    # after alignment the left knee flexes hardest at one common phase in every trial
    knee = seqs[0].index("ltibia.rx")
    peaks = []
    for i, s in enumerate(seqs):
        bins = (result.phases(i, s.n_frames) * 25).astype(int)
        means = [np.nanmean(s.angles[bins == b, knee]) for b in range(25)]
        peaks.append(np.argmax(means) / 25)
    centre = np.angle(np.mean(np.exp(2j * np.pi * np.array(peaks)))) / (2 * np.pi)
    spread = np.abs((np.array(peaks) - centre + 0.5) % 1 - 0.5)
    assert spread.max() <= 0.1


def test_an_alignment_stopped_at_max_iter_is_warned_about():
    import warnings

    from eigenwalk.datasets import synthetic_walks

    seqs = synthetic_walks(3, 3, rng=3)
    periods = [estimate_period(s).period for s in seqs]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert align(seqs, periods).n_iter == 3
    with pytest.warns(UserWarning, match="alignment stopped after max_iter=1 offset "
                                         "updates without converging"):
        assert not align(seqs, periods, max_iter=1).converged
