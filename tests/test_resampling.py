"""Resampling schemes: unbiased counts, variance ordering, reproducibility, round-off guard.

Statistical tests are seeded; tolerances are stated where they are used. References are
independent of the code under test: the multinomial closed-form variance N w (1 - w), and
slow per-uniform loops over the cumulative sum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eigenwalk.errors import InputError
from eigenwalk.filters import LinearGaussianModel, ParticleFilter, resampling
from eigenwalk.filters.resampling import (RESAMPLERS, as_resampler, check_indexes,
                                          multinomial, residual, stratified, systematic)

SCHEMES = sorted(RESAMPLERS)

#: Weight vectors: rlabbe/filterpy issue 290, one with interior and trailing zeros, a
#: skewed Dirichlet draw and a near-uniform one.
WEIGHTS = {
    "issue290": np.array([0.5, 0.3, 0.15, 0.05]),
    "zeros": np.array([0.0, 0.2, 0.0, 0.35, 0.45, 0.0, 0.0]),
    "dirichlet": np.random.default_rng(11).dirichlet(np.full(12, 0.3)),
    "flat": np.random.default_rng(12).dirichlet(np.full(9, 50.0)),
}

N_DRAWS = 3000


def _counts(scheme, w: np.ndarray, n_draws: int = N_DRAWS, seed: int = 0) -> np.ndarray:
    """Offspring counts (n_draws, N) of ``scheme`` over seeded draws."""
    rng = np.random.default_rng(seed)
    return np.stack([np.bincount(scheme(w, rng), minlength=w.size) for _ in range(n_draws)])


@pytest.mark.parametrize("name", SCHEMES)
@pytest.mark.parametrize("wkey", sorted(WEIGHTS))
def test_unbiased_counts(name: str, wkey: str) -> None:
    # z-test per index: |mean count - N w_i| <= 4.5 standard errors. The standard error
    # uses the larger of the sample variance and the multinomial variance N w (1 - w) (an
    # upper bound for these schemes), so that a rarely drawn index is not judged on the
    # sample variance of a handful of draws.
    w = WEIGHTS[wkey]
    n = w.size
    counts = _counts(RESAMPLERS[name], w)
    assert np.all(counts.sum(axis=1) == n)
    mean = counts.mean(axis=0)
    variance = np.maximum(counts.var(axis=0, ddof=1), n * w * (1 - w))
    np.testing.assert_array_less(np.abs(mean - n * w), 4.5 * np.sqrt(variance / N_DRAWS)
                                 + 1e-12)
    # Zero-weight particles never get offspring.
    assert np.all(counts[:, w == 0] == 0)


def test_issue290_frequencies_of_residual() -> None:
    # filterpy's residual_resample gives frequencies near [.69, .31, 0, 0] for these
    # weights; ours must give the weights themselves to within 0.01 (about 6 standard
    # errors of the frequency over 3000 x 4 draws).
    w = WEIGHTS["issue290"]
    freq = _counts(residual, w).mean(axis=0) / w.size
    np.testing.assert_allclose(freq, w, atol=0.01)


def test_filterpy_residual_is_biased_and_ours_is_not() -> None:
    # The same z-test as above rejects filterpy's residual_resample (issue 290) on the
    # issue's weights: shows the test has the power to catch the bug.
    monte_carlo = pytest.importorskip("filterpy.monte_carlo")
    w = WEIGHTS["issue290"]
    state = np.random.get_state()
    try:
        np.random.seed(290)
        theirs = np.stack([np.bincount(monte_carlo.residual_resample(w), minlength=4)
                           for _ in range(1000)])
    finally:
        np.random.set_state(state)
    mean = theirs.mean(axis=0)
    variance = np.maximum(theirs.var(axis=0, ddof=1), 4 * w * (1 - w))
    assert np.any(np.abs(mean - 4 * w) > 4.5 * np.sqrt(variance / 1000))


@pytest.mark.parametrize("wkey", sorted(WEIGHTS))
def test_variance_not_above_multinomial(wkey: str) -> None:
    # Multinomial counts have variance N w (1 - w) exactly; the sample variance of our
    # multinomial must match it within 10% in total (3000 draws: relative sd of a variance
    # estimate is about sqrt(2/3000) = 2.6% per index), and the totals of systematic,
    # stratified and residual must not exceed it. (Index by index the comparison is
    # meaningless for weights with N w << 1: every scheme then has variance close to N w.)
    w = WEIGHTS[wkey]
    n = w.size
    closed = n * w * (1 - w)
    var_multi = _counts(multinomial, w, seed=1).var(axis=0, ddof=1)
    assert abs(var_multi.sum() / closed.sum() - 1) < 0.10
    for scheme in (systematic, stratified, residual):
        var = _counts(scheme, w, seed=2).var(axis=0, ddof=1)
        assert var.sum() <= closed.sum(), scheme.__name__


def test_systematic_variance_below_multinomial_on_many_particles() -> None:
    # With N = 1000 skewed weights the low-variance schemes are far below multinomial:
    # total variance at most half the closed-form multinomial total.
    w = np.random.default_rng(3).dirichlet(np.full(1000, 0.5))
    closed = (1000 * w * (1 - w)).sum()
    for scheme in (systematic, stratified, residual):
        assert _counts(scheme, w, n_draws=300).var(axis=0, ddof=1).sum() < 0.5 * closed


def _reference_search(c: np.ndarray, u: float) -> int:
    """Slow reference: first i with u < c[i] (the particle owning uniform u)."""
    for i, ci in enumerate(c):
        if u < ci:
            return i
    raise AssertionError("uniform past the end of the cumulative sum")


def _reference_sorted_uniforms(n: int, rng: np.random.Generator) -> list[float]:
    """Order statistics of n uniforms: partial sums of n + 1 exponentials over their total."""
    e = rng.standard_exponential(n + 1)
    total = sum(e)
    sums, out = 0.0, []
    for k in range(n):
        sums += e[k]
        out.append(sums / total)
    return out


def _reference(name: str, w: np.ndarray, seed: int) -> np.ndarray:
    """Per-uniform loop implementing each scheme from its textbook definition."""
    rng = np.random.default_rng(seed)
    n = w.size
    p = w / w.sum()
    c = np.cumsum(p)
    c[-1] = np.inf  # exact arithmetic puts every uniform below the total
    if name == "systematic":
        u0 = rng.random()
        return np.array([_reference_search(c, (u0 + k) / n) for k in range(n)])
    if name == "stratified":
        us = rng.random(n)
        return np.array([_reference_search(c, (k + us[k]) / n) for k in range(n)])
    if name == "multinomial":
        return np.array([_reference_search(c, u) for u in _reference_sorted_uniforms(n, rng)])
    copies = [int(np.floor(n * pi)) for pi in p]
    fixed = [i for i in range(n) for _ in range(copies[i])]
    rest = n - len(fixed)
    r = n * p - np.array(copies)
    rc = np.cumsum(r / r.sum())
    rc[-1] = np.inf
    drawn = [_reference_search(rc, u) for u in _reference_sorted_uniforms(rest, rng)]
    return np.array(fixed + drawn, dtype=int)


@pytest.mark.parametrize("name", SCHEMES)
def test_matches_slow_reference(name: str) -> None:
    for seed in range(20):
        w = np.random.default_rng(100 + seed).dirichlet(np.full(15, 0.7))
        np.testing.assert_array_equal(RESAMPLERS[name](w, seed), _reference(name, w, seed))


@pytest.mark.parametrize("name", SCHEMES)
def test_same_seed_same_indexes(name: str) -> None:
    w = WEIGHTS["dirichlet"]
    scheme = RESAMPLERS[name]
    a = scheme(w, np.random.default_rng(7))
    b = scheme(w, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    assert a.dtype.kind == "i" and a.shape == (w.size,)
    others = [scheme(w, np.random.default_rng(s)) for s in range(8, 20)]
    assert any(not np.array_equal(a, o) for o in others)


class _TopGenerator(np.random.Generator):
    """A generator whose uniforms all sit at the top of [0, 1).

    Its uniforms are the largest double below 1; its exponentials are 1 except a tiny
    last one, so that sorted uniforms built from them end at (or round to) 1.0.
    """

    def random(self, size=None, dtype=np.float64, out=None):
        top = np.nextafter(1.0, 0.0)
        return top if size is None else np.full(size, top)

    def standard_exponential(self, size=None, dtype=np.float64, method="zig", out=None):
        e = np.ones(size)
        e[-1] = 1e-300
        return e


@pytest.fixture(params=["plain", "blocked"])
def cumsum_path(request, monkeypatch) -> str:
    """Run a test with plain and blocked cumulative sums (from N = 1 on, 3 rows a product)."""
    if request.param == "blocked":
        monkeypatch.setattr(resampling, "_BLOCKED_FROM", 1)
        monkeypatch.setattr(resampling, "_ROWS_PER_PRODUCT", 3)
    return request.param


@pytest.mark.parametrize("name", SCHEMES)
def test_round_off_guard(name: str, cumsum_path: str) -> None:
    # Ten weights of 0.1 have a running sum (np.cumsum) of 0.9999999999999999 and
    # (U + 9) / 10 rounds to 1.0 for the largest U (as do the sorted uniforms of
    # _TopGenerator): without the guard a point runs past the end or lands on a trailing
    # zero weight. The blocked sum of the systematic path totals them exactly to 1.0;
    # the guard of that path is tested on random weights
    # (test_top_uniforms_never_pass_the_last_positive_weight).
    w = np.concatenate([np.full(10, 0.1), np.zeros(3)])
    assert np.cumsum(w)[-1] < 1.0
    idx = RESAMPLERS[name](w, _TopGenerator(np.random.PCG64(0)))
    assert idx.shape == (13,)
    assert idx.max() <= 9 and idx.min() >= 0


def test_bad_weights_are_rejected() -> None:
    with pytest.raises(InputError, match="weights\\[1\\] = -0.1"):
        systematic(np.array([0.5, -0.1, 0.6]), 0)
    with pytest.raises(InputError, match="finite"):
        stratified(np.array([0.5, np.nan]), 0)
    with pytest.raises(InputError, match="sum to zero"):
        multinomial(np.zeros(3), 0)
    with pytest.raises(InputError, match="1-D"):
        residual(np.ones((2, 2)), 0)
    with pytest.raises(InputError, match="1-D"):
        residual(np.ones(0), 0)


def test_unnormalised_weights_are_normalised() -> None:
    w = np.array([2.0, 6.0, 0.0, 2.0])
    np.testing.assert_array_equal(systematic(w, 3), systematic(w / 10.0, 3))


def test_registry_and_adapters() -> None:
    assert set(RESAMPLERS) == {"systematic", "stratified", "residual", "multinomial"}
    assert as_resampler("residual") is resampling.residual
    with pytest.raises(InputError) as excinfo:
        as_resampler("bogus")
    message = str(excinfo.value)
    assert "'bogus'" in message and all(repr(k) in message for k in RESAMPLERS)
    with pytest.raises(TypeError, match="callable"):
        as_resampler(3)

    def one_argument(weights):
        return np.zeros(len(weights), dtype=int)

    wrapped = as_resampler(one_argument)
    np.testing.assert_array_equal(wrapped(np.ones(3), np.random.default_rng(0)), [0, 0, 0])

    def three_required(a, b, c):
        return a

    with pytest.raises(TypeError, match="signature"):
        as_resampler(three_required)

    # an option with a default is not the random source: filterpy's f(weights) form
    def with_option(weights, n=None):
        assert n is None
        return np.zeros(len(weights), dtype=int)

    np.testing.assert_array_equal(as_resampler(with_option)(np.ones(3), np.random.default_rng(0)),
                                  [0, 0, 0])

    def seeded(weights, rng=None):
        return np.full(len(weights), int(rng.integers(0, len(weights))))

    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    np.testing.assert_array_equal(as_resampler(seeded)(np.ones(5), rng_a),
                                  seeded(np.ones(5), rng_b))


def _keyword_rng(weights, *, rng=None):
    return np.random.default_rng(rng).choice(len(weights), len(weights), p=weights)


def _keyword_seed_required(weights, *extra, seed):
    assert not extra        # the generator must not land in *extra
    return np.random.default_rng(seed).choice(len(weights), len(weights), p=weights)


@pytest.mark.parametrize("resample", [_keyword_rng, _keyword_seed_required])
def test_a_keyword_only_generator_is_passed_by_keyword(resample) -> None:
    # taken for filterpy's f(weights), it drew unseeded (or was refused without a default)
    resampler = as_resampler(resample)
    assert resampler.__name__ == resample.__name__
    w = np.array([0.1, 0.2, 0.3, 0.4])
    np.testing.assert_array_equal(resampler(w, np.random.default_rng(5)),
                                  np.random.default_rng(5).choice(4, 4, p=w))
    model = LinearGaussianModel([[1.0]], [[0.1]], [[1.0]], [[0.5]], [0.0], [[1.0]])
    runs = []
    for _ in range(2):
        pf = ParticleFilter(model, 50, resample=resample, ess_threshold=1.0, rng=0)
        for z in (0.1, 0.4, -0.2):
            pf.predict()
            pf.update(z)
        runs.append(pf.particles.copy())
    np.testing.assert_array_equal(*runs)


def test_check_indexes() -> None:
    np.testing.assert_array_equal(check_indexes(np.array([0, 2, 2], dtype=np.int32), 3, "f"),
                                  [0, 2, 2])
    with pytest.raises(InputError, match="shape \\(2,\\); expected \\(3,\\)"):
        check_indexes(np.array([0, 1]), 3, "f")
    with pytest.raises(InputError, match="dtype float64"):
        check_indexes(np.array([0.0, 1.0, 2.0]), 3, "f")
    with pytest.raises(InputError, match="outside"):
        check_indexes(np.array([0, 1, 3]), 3, "f")


# -- the fast paths the filter takes, against the slow references above --------------------

def _sparse_weights(n: int, seed: int) -> np.ndarray:
    """Skewed weights with runs of exact zeros (interior and trailing) and tiny ones."""
    rng = np.random.default_rng(seed)
    w = rng.dirichlet(np.full(n, 0.2))
    w[rng.random(n) < 0.4] = 0.0
    w[rng.random(n) < 0.05] *= 1e-200
    w[-3:] = 0.0
    w[0] = max(w[0], 1e-3)      # at least one positive weight
    return w


@pytest.mark.parametrize("name", ["systematic", "stratified"])
def test_counting_schemes_match_slow_reference_on_many_particles(name: str,
                                                                 cumsum_path: str) -> None:
    # The closed-form counts and their inversion into sorted indices (runs of equal
    # counts, zero weights, several offspring per particle) against the per-uniform loop.
    # 403 = 50 blocks of 8 and a tail of 3 for the blocked cumulative sum.
    for n in (400, 403):
        for seed in range(6):
            w = _sparse_weights(n, seed)
            np.testing.assert_array_equal(RESAMPLERS[name](w, seed), _reference(name, w, seed))


@pytest.mark.parametrize("n", [1, 5, 8, 9, 64, 203, 1003])
def test_blocked_cumulative_sum(n: int, cumsum_path: str) -> None:
    # Against exactly rounded running sums (math.fsum): within round-off, non-decreasing,
    # and exactly constant over zeros, also across the boundaries of its blocks of 8.
    for seed in range(4):
        rng = np.random.default_rng(seed)
        x = rng.dirichlet(np.full(n, 0.3)) * rng.uniform(0.5, 3.0)
        x[rng.random(n) < 0.4] = 0.0
        x[8:20] = 0.0                               # a zero run over a block boundary
        x[n - n // 4:] = 0.0                        # trailing zeros
        scale, start = n / max(float(x.sum()), 1e-300), -rng.random()
        y = resampling._scaled_cumsum(x, scale, start)
        exact = np.array([start + scale * math.fsum(x[:i + 1]) for i in range(n)])
        np.testing.assert_allclose(y, exact, rtol=0, atol=8 * n * np.finfo(float).eps)
        assert np.all(np.diff(y) >= 0)
        assert np.all(y[1:][x[1:] == 0] == y[:-1][x[1:] == 0])
        scratch = resampling._Scratch(n)
        scratch.cumulative.fill(np.nan)                 # buffers are overwritten
        scratch.ends.fill(np.nan)
        for _ in range(2):
            got = resampling._scaled_cumsum(x, scale, start, scratch)
            assert got is scratch.cumulative
            np.testing.assert_array_equal(got, y)


def test_indexes_from_counts_match_repeat() -> None:
    # Offspring counts -> sorted indices, against np.repeat of the counts (the obvious way).
    rng = np.random.default_rng(5)
    for n in (1, 2, 7, 300):
        for _ in range(20):
            counts = rng.multinomial(n, rng.dirichlet(np.full(n, 0.3)))
            below = np.cumsum(counts)
            for dtype in (np.int32, np.intp):
                got = resampling._from_counts_below(below.astype(dtype))
                np.testing.assert_array_equal(got, np.repeat(np.arange(n), counts))
                assert got.dtype == np.intp


def test_filter_fast_path_gives_the_public_indexes(cumsum_path: str) -> None:
    # The filter skips the checks and reuses its buffers: the indexes must be exactly
    # those of the public function, for the same weights and generator state, however
    # often the buffers are reused.
    from eigenwalk.filters.sir import Weights, resample_if_needed

    n = 500
    scratch = resampling._Scratch(n)
    for seed in range(5):
        with np.errstate(divide="ignore"):      # zero weights have log-weight -inf
            log_w = np.log(_sparse_weights(n, 10 + seed))
        weights = Weights.from_log(log_w)
        rng = np.random.default_rng(seed)
        twin = np.random.default_rng(seed)
        idx, ess = resample_if_needed(weights, 1.0, systematic, rng, scratch)
        np.testing.assert_array_equal(idx, systematic(weights.w, twin))
        np.testing.assert_array_equal(idx, _reference("systematic", weights.w, seed))
        w = weights.w / weights.w.sum()
        assert ess == pytest.approx(1.0 / np.sum(w * w), rel=1e-12)


@pytest.mark.parametrize("name", SCHEMES)
@pytest.mark.parametrize("weights, expected", [
    ([1e-320, 1e-320], [1, 1]),                 # subnormal: N / total overflowed
    ([5e-324] * 4, [1, 1, 1, 1]),               # the smallest double
    ([1e308] * 3, [1, 1, 1]),                   # the total overflows (was "sum to zero")
])
def test_only_the_ratios_of_the_weights_matter(name, weights, expected):
    # "any positive total works": the counts of equal weights are exact for systematic,
    # stratified and residual; multinomial draws by the same ratios (its mean over seeds).
    w = np.array(weights)
    if name == "multinomial":
        counts = np.mean([np.bincount(RESAMPLERS[name](w, seed), minlength=w.size)
                          for seed in range(2000)], axis=0)
        np.testing.assert_allclose(counts, expected, atol=0.1)
    else:
        np.testing.assert_array_equal(np.bincount(RESAMPLERS[name](w, 0), minlength=w.size),
                                      expected)


@pytest.mark.parametrize("name", SCHEMES)
def test_top_uniforms_never_pass_the_last_positive_weight(name: str, cumsum_path: str) -> None:
    # Hundreds of Dirichlet weight vectors with trailing zeros, every uniform at the top
    # of [0, 1) (_TopGenerator): whatever the cumulative sum rounds to, every index must
    # be a valid one of positive weight. In exact arithmetic the top point, (U + N - 1) / N
    # = 1 - 2**-53 / N for systematic and stratified and 1 for the sorted uniforms of
    # multinomial, belongs to the last positive weight (each is far above 2**-53 here),
    # so that is the largest index. (Residual's top draw lands on the last positive
    # residual, which need not be that particle.) The first case is Dirichlet(1, ..., 1)
    # of 5 weights, seed 1, and 2 zeros: the systematic counts run to index 7 of 7
    # without their round-off guard.
    rng = np.random.default_rng(2024)
    cases = [np.concatenate([np.random.default_rng(1).dirichlet(np.ones(5)), np.zeros(2)])]
    for _ in range(400):
        k = int(rng.integers(1, 41))
        alpha = float(rng.choice([0.3, 1.0, 5.0]))
        cases.append(np.concatenate([rng.dirichlet(np.full(k, alpha)),
                                     np.zeros(int(rng.integers(1, 6)))]))
    for w in cases:
        n = w.size
        last_positive = int(np.flatnonzero(w > 0)[-1])
        idx = RESAMPLERS[name](w, _TopGenerator(np.random.PCG64(0)))
        assert idx.shape == (n,)
        assert idx.min() >= 0 and idx.max() < n, (w, idx)
        assert np.all(w[idx] > 0), (w, idx)
        if name != "residual":
            assert idx.max() == last_positive, (w, idx)
