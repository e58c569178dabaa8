"""Resampling schemes: turn normalised weights into ancestor indices.

Every scheme here has the signature ``f(weights, rng) -> indexes``: ``weights`` is a 1-D
array of N non-negative numbers (normalised internally, so any positive total works) and
the result is an int array of N indices into it, each index i appearing N * w_i times in
expectation. All four are vectorised (no Python loop over particles) and draw their
random numbers from the ``rng`` they are given, so a seed reproduces the indices exactly.

Round-off guard: the last particle of positive weight owns every point up to 1 (a plain
cumulative sum of normalised weights may end at 0.9999999999999999); a point that rounds
up to 1.0 goes to that particle, never past the end nor to a trailing particle of weight
zero. Stratified, multinomial and residual resampling divide the cumulative sum by its
own last element, so that it ends at exactly 1.0; systematic resampling assigns every
point from that particle on to it explicitly. Systematic and stratified resampling count
the points below each cumulative weight in closed form and turn the counts into sorted
indices with one scatter and one cumulative sum (O(N), no search, no per-particle copy
loop); multinomial and residual search sorted uniforms built in O(N).

The schemes are listed by name in :data:`RESAMPLERS`; :func:`as_resampler` also wraps a
filterpy-style ``f(weights) -> indexes`` callable (such as
``filterpy.monte_carlo.systematic_resample``) so that it can be passed where a name is
accepted. Note that filterpy's ``residual_resample`` is biased (rlabbe/filterpy issue
290); :func:`residual` here is not.

Examples
--------
>>> import numpy as np
>>> from eigenwalk.filters.resampling import systematic
>>> systematic(np.array([0.5, 0.5, 0.0, 0.0]), rng=0)
array([0, 0, 1, 1])
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from .._random import as_generator
from ..errors import InputError

__all__ = [
    "systematic",
    "stratified",
    "residual",
    "multinomial",
    "RESAMPLERS",
    "Resampler",
    "as_resampler",
    "check_indexes",
]

#: ``f(weights, rng) -> indexes``.
Resampler = Callable[[np.ndarray, np.random.Generator], np.ndarray]


#: Totals of weights used as they are; outside, the weights are rescaled by their largest
#: (N / total, which the schemes compute, stays finite for N up to 10^290).
_TOTAL_RANGE = (1e-290, 1e290)


def _checked(weights: np.ndarray) -> tuple[np.ndarray, float]:
    """``weights`` as a 1-D float array, with its total, after checking that they are valid."""
    w = np.asarray(weights, dtype=float)
    if w.ndim != 1 or w.size == 0:
        raise InputError(f"weights must be a non-empty 1-D array, got shape {w.shape}")
    with np.errstate(over="ignore"):        # an overflowing total is rescaled below
        total = float(np.add.reduce(w))
    # One cheap test on the hot path (NaN fails >= 0, inf makes the total infinite);
    # the specific message is worked out only when it fails.
    if not (_TOTAL_RANGE[0] < total < _TOTAL_RANGE[1] and np.all(w >= 0)):
        if not np.all(np.isfinite(w)):
            bad = int(np.flatnonzero(~np.isfinite(w))[0])
            raise InputError(f"weights must be finite; weights[{bad}] = {w[bad]}")
        if np.any(w < 0):
            bad = int(np.flatnonzero(w < 0)[0])
            raise InputError(f"weights must be non-negative; weights[{bad}] = {w[bad]}")
        if total == 0:
            raise InputError("weights sum to zero; at least one weight must be positive")
        # A total that overflows, or so small that N / total would: only ratios matter.
        w = w / np.max(w)
        total = float(np.add.reduce(w))
    return w, total


def _cumulative(weights: np.ndarray) -> tuple[np.ndarray, int]:
    """Validated cumulative distribution of ``weights`` ending at exactly 1.0.

    Returns the cumulative sum (N,) and the index of the last positive weight, the
    largest index any uniform in [0, 1] may be mapped to.
    """
    w, _ = _checked(weights)
    c = np.cumsum(w)
    c /= c[-1]
    # Trailing zero weights add exactly 0, so c equals 1.0 from the last positive weight on.
    last = int(np.searchsorted(c, 1.0, side="left"))
    return c, last


def _search(c: np.ndarray, last: int, u: np.ndarray) -> np.ndarray:
    """Index i with c[i-1] <= u < c[i] for each uniform u in [0, 1]."""
    # side="right" skips zero-weight particles (c[i] == c[i-1]) for every u.
    idx = np.searchsorted(c, u, side="right")
    return np.minimum(idx, last).astype(np.intp, copy=False)


#: Length of the blocks of :func:`_scaled_cumsum`.
_BLOCK = 8
#: Smallest N for which :func:`_scaled_cumsum` sums in blocks: below some 2000
#: particles its extra numpy calls (about 2 us) cost more than the product saves; the
#: factor of two is a margin for machines where the product is slower.
_BLOCKED_FROM = 2**12
#: Rows per matrix product in :func:`_scaled_cumsum`: 4096 x 8 x 8 = 2^18 multiply-adds,
#: OpenBLAS's default limit for running a GEMM on one thread. Above it OpenBLAS wakes
#: all its threads (unless OPENBLAS_NUM_THREADS=1): on a busy 2-core machine one
#: product for 3 * 10^5 elements then took 16 ms, against 0.3 ms in pieces.
_ROWS_PER_PRODUCT = 4096
#: _UPPER[i, j] = 1 for i <= j: x @ _UPPER holds the running sums of the rows of x.
_UPPER = np.triu(np.ones((_BLOCK, _BLOCK)))
_UPPER.flags.writeable = False


class _Scratch:
    """Buffers re-used by every resampling of N particles in a filter.

    Fresh arrays of N = 10^5 elements come from newly mapped memory when the allocator
    has handed large blocks back to the system between steps, and filling them then
    costs page faults on top of the arithmetic.

    Parameters
    ----------
    n : int
        Number of particles N.
    """

    __slots__ = ("cumulative", "ends", "triangle", "below")

    def __init__(self, n: int) -> None:
        self.cumulative = np.empty(n)
        self.ends = np.empty(n // _BLOCK)
        self.triangle = np.empty((_BLOCK, _BLOCK))
        self.below = np.empty(n, dtype=np.intp)


def _scaled_cumsum(x: np.ndarray, scale: float, start: float,
                   scratch: _Scratch | None = None) -> np.ndarray:
    """``start + scale * cumsum(x)`` for non-negative ``x`` (N,), in blocks of 8 for large N.

    numpy's cumulative sum is a scalar loop in which every element waits for the one
    before (some 2.4 ns an element here, the largest single cost of a resampling).
    From N = ``_BLOCKED_FROM`` on, a matrix product by an upper triangle of ones (BLAS,
    in pieces of ``_ROWS_PER_PRODUCT`` rows) gives the running sums inside blocks of 8,
    numpy accumulates only the N/8 block totals, and one broadcast addition adds them
    back: about 1.6 ns an element at N = 10^5, 40% less.

    The result is non-decreasing and keeps exact ties, as the cumulative sum does: the
    product accumulates every block in one fixed order (the terms of the triangle's
    zeros add exactly 0), the total of block q is the running sum at its end, and each
    later element is that total plus a non-negative running sum (rounding is monotone).
    It is no less accurate than ``np.cumsum`` (its error grows with N / 8 sequential
    additions instead of N): the two differ by tens of units in the last place of N at
    N = 10^5.

    Parameters
    ----------
    x : ndarray, shape (N,)
        Non-negative, finite values; N >= 1.
    scale : float
        Positive factor applied to every element.
    start : float
        Added to every element (after scaling).
    scratch : _Scratch, optional
        Buffers for N; the result is then ``scratch.cumulative``.

    Returns
    -------
    ndarray, shape (N,)
    """
    s = _Scratch(x.size) if scratch is None else scratch
    n = x.size
    m = n // _BLOCK if n >= _BLOCKED_FROM else 0
    head = m * _BLOCK
    carry = start
    if head:
        np.multiply(_UPPER, scale, out=s.triangle)
        rows = x[:head].reshape(m, _BLOCK)
        blocks = s.cumulative[:head].reshape(m, _BLOCK)
        for first in range(0, m, _ROWS_PER_PRODUCT):
            part = slice(first, first + _ROWS_PER_PRODUCT)
            np.matmul(rows[part], s.triangle, out=blocks[part])
        blocks[0] += start
        # ends[q] = y at the end of block q: block 0 ends there already, the later
        # blocks get the end of the block before added
        ends = np.add.accumulate(blocks[:, -1], out=s.ends)
        blocks[1:] += ends[:-1, None]
        carry = float(ends[-1])
    if head < n:
        rest = np.multiply(x[head:], scale, out=s.cumulative[head:])
        rest[0] += carry
        np.add.accumulate(rest, out=rest)
    return s.cumulative


def _from_counts_below(below: np.ndarray) -> np.ndarray:
    """Sorted indices from below[i] = number of points under c[i] (non-decreasing, ends at N).

    Point k goes to #{i : below[i] <= k}: counting the particles at each value of
    ``below`` (one scatter, no dependence between neighbours) and summing the counts up
    gives the indices in two passes over N, where ``np.repeat`` of the offspring counts
    spends a branchy copy loop on every particle (1.5 times slower at N = 10^5).
    Values of ``below`` above N (round-off past the last point) count no point.
    """
    n = below.size
    return np.add.accumulate(np.bincount(below, minlength=n + 1)[:n])


def _sorted_uniforms(n: int, rng: np.random.Generator) -> np.ndarray:
    """The order statistics of n independent uniforms, in O(n) (normalised exponential sums)."""
    sums = np.cumsum(rng.standard_exponential(n + 1))
    return sums[:-1] / sums[-1]


def systematic(weights: np.ndarray, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Systematic resampling: one uniform U, points (U + k) / N for k = 0..N-1.

    Parameters
    ----------
    weights : array_like, shape (N,)
        Non-negative weights with a positive sum.
    rng : numpy.random.Generator, int or None
        Source of the single uniform.

    Returns
    -------
    indexes : ndarray of intp, shape (N,)
        Ancestor indices, sorted ascending.
    """
    w, total = _checked(weights)
    return _systematic_trusted(w, total, as_generator(rng))


def _systematic_trusted(weights: np.ndarray, total: float, rng: np.random.Generator,
                        scratch: _Scratch | None = None) -> np.ndarray:
    """:func:`systematic` for valid weights and their total ``np.add.reduce(weights)``.

    The filter's weights are exponentials of finite log-weights (non-negative, largest
    1) whose total it has computed already: checking them again would cost passes over N
    on every resampling. Gives exactly the indices of :func:`systematic` for the same
    weights and generator state; ``scratch`` holds its intermediate arrays.
    """
    n = weights.size
    offset = rng.random()
    # Point k = (U + k) / N lies below the cumulative weight C_j iff k < y_j = N C_j - U,
    # so particle j has ceil(y_j) points below it: counted in O(N), no search needed.
    scratch = _Scratch(n) if scratch is None else scratch
    y = _scaled_cumsum(weights, n / total, -offset, scratch)
    below = scratch.below
    np.ceil(y, out=below, casting="unsafe")
    # Round-off guard: y ends at N - U only up to round-off, so it may end a hair below
    # N - 1 (U within 2**-53 of 1): from the last positive weight on (trailing zeros
    # keep y exactly constant) every point lies below. Where y ends above N, the counts
    # above N are dropped by _from_counts_below.
    below[int(y.searchsorted(y[-1], side="left")):] = n
    return _from_counts_below(below)


def stratified(weights: np.ndarray, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Stratified resampling: one uniform in each stratum [k/N, (k+1)/N).

    Parameters
    ----------
    weights : array_like, shape (N,)
        Non-negative weights with a positive sum.
    rng : numpy.random.Generator, int or None
        Source of the N uniforms (the k-th one is used in stratum k).

    Returns
    -------
    indexes : ndarray of intp, shape (N,)
        Ancestor indices, sorted ascending.
    """
    c, _ = _cumulative(weights)
    n = c.size
    u = as_generator(rng).random(n)
    # Point k = (k + u_k) / N lies below c iff k < m = floor(N c), or k == m and
    # u_m < N c - m: whole strata below c plus possibly the one c falls in.
    scaled = n * c
    m = np.minimum(np.floor(scaled), n)
    partial = (m < n) & (u[np.minimum(m, n - 1).astype(np.intp)] < scaled - m)
    return _from_counts_below((m + partial).astype(np.intp))


def multinomial(weights: np.ndarray, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Multinomial resampling: N independent draws from the weights.

    Parameters
    ----------
    weights : array_like, shape (N,)
        Non-negative weights with a positive sum.
    rng : numpy.random.Generator, int or None
        Source of the N + 1 exponential variates that give N sorted uniforms.

    Returns
    -------
    indexes : ndarray of intp, shape (N,)
        Ancestor indices, sorted ascending (the draws are exchangeable, and sorted
        uniforms make the search cache-friendly).
    """
    c, last = _cumulative(weights)
    return _search(c, last, _sorted_uniforms(c.size, as_generator(rng)))


def residual(weights: np.ndarray, rng: np.random.Generator | int | None = None) -> np.ndarray:
    """Residual resampling: floor(N w_i) copies of each i, the rest drawn multinomially.

    The remaining R = N - sum_i floor(N w_i) indices are drawn independently with
    probabilities proportional to the residuals N w_i - floor(N w_i), so that every
    index appears N w_i times in expectation.

    Parameters
    ----------
    weights : array_like, shape (N,)
        Non-negative weights with a positive sum.
    rng : numpy.random.Generator, int or None
        Source of the R + 1 exponential variates of the multinomial part.

    Returns
    -------
    indexes : ndarray of intp, shape (N,)
        The deterministic copies (ascending) followed by the R random draws (ascending).
    """
    w, total = _checked(weights)
    n = w.size
    scaled = w * (n / total)
    copies = np.floor(scaled)
    # Round-off in the scaled weights could give one copy too many in all; dropping it
    # changes the counts by far less than the Monte Carlo error.
    fixed = np.repeat(np.arange(n), copies.astype(np.intp))[:n]
    rest = n - fixed.size
    if rest == 0:
        return fixed
    remainder = np.clip(scaled - copies, 0.0, None)
    if not remainder.sum() > 0:
        # Only possible through the round-off above: give the spare draws by the weights.
        remainder = scaled
    rc, rlast = _cumulative(remainder)
    drawn = _search(rc, rlast, _sorted_uniforms(rest, as_generator(rng)))
    return np.concatenate([fixed, drawn])


#: The resampling schemes by name.
RESAMPLERS: dict[str, Resampler] = {
    "systematic": systematic,
    "stratified": stratified,
    "residual": residual,
    "multinomial": multinomial,
}


#: Names of a resampler's second parameter that make it the (weights, rng) form.
_RNG_NAMES = ("rng", "random_state", "generator", "random", "seed")


def as_resampler(resample: str | Callable) -> Resampler:
    """Return a ``f(weights, rng) -> indexes`` function for a name or a callable.

    Parameters
    ----------
    resample : str or callable
        A key of :data:`RESAMPLERS`, a callable ``f(weights, rng)``, or a filterpy-style
        callable ``f(weights)`` (which then draws from its own random source, usually
        numpy's global state, so it is reproducible only through ``numpy.random.seed``).
        A callable that takes one argument and a second with a default is taken for
        ``f(weights)`` unless that second parameter is named ``rng`` (or
        ``random_state``, ``generator``, ``random``, ``seed``). A keyword-only
        parameter of one of these names, ``f(weights, *, rng=None)``, gets the generator
        by keyword.

    Returns
    -------
    callable
        ``f(weights, rng) -> indexes``.

    Raises
    ------
    eigenwalk.InputError
        For an unknown name (the message lists the known ones).
    TypeError
        For something that is neither a string nor a callable of one or two arguments.
    """
    if isinstance(resample, str):
        try:
            return RESAMPLERS[resample]
        except KeyError:
            known = ", ".join(repr(k) for k in RESAMPLERS)
            raise InputError(
                f"unknown resampler {resample!r}; known resamplers are {known}, "
                "or pass a callable f(weights, rng) or f(weights)") from None
    if not callable(resample):
        raise TypeError(
            f"resample must be a resampler name or a callable, not {type(resample).__name__}")
    try:
        signature = inspect.signature(resample)
    except (TypeError, ValueError):
        # Builtins without a signature: assume the documented two-argument form.
        return resample
    def binds(*arguments, **keywords) -> bool:
        try:
            signature.bind(*arguments, **keywords)
        except TypeError:
            return False
        return True

    probe = np.ones(1)
    # f(weights, *, rng=None): the generator goes by keyword (positionally it would be
    # refused, or land in a *args, and calling it f(weights) would leave it unseeded)
    keyword = next((p.name for p in signature.parameters.values()
                    if p.kind is p.KEYWORD_ONLY and p.name in _RNG_NAMES), None)
    if keyword is not None and binds(probe, **{keyword: None}):
        def by_keyword(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
            return resample(weights, **{keyword: rng})

        by_keyword.__name__ = getattr(resample, "__name__", "resample")
        return by_keyword
    takes_one, takes_two = binds(probe), binds(probe, None)
    positional = [p for p in signature.parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    varargs = any(p.kind is p.VAR_POSITIONAL for p in signature.parameters.values())
    # f(weights, n=None) is filterpy's one-argument form with an option, not f(weights, rng)
    if takes_two and (not takes_one or varargs or positional[1].name in _RNG_NAMES):
        return resample
    if not takes_one:
        raise TypeError(
            f"resample callable {getattr(resample, '__name__', resample)!r} must accept "
            f"(weights, rng) or (weights); its signature is {signature}")

    def with_own_rng(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        return resample(weights)

    with_own_rng.__name__ = getattr(resample, "__name__", "resample")
    return with_own_rng


def check_indexes(indexes: object, n: int, source: str) -> np.ndarray:
    """Validate what a resampler returned: N integers in [0, N).

    Parameters
    ----------
    indexes : array_like
        The resampler's output.
    n : int
        Number of particles.
    source : str
        Name of the resampler, quoted in the error.

    Returns
    -------
    ndarray of intp, shape (n,)

    Raises
    ------
    eigenwalk.InputError
        When the shape, the dtype or the range is wrong.
    """
    idx = np.asarray(indexes)
    if idx.shape != (n,):
        raise InputError(f"resampler {source} returned shape {idx.shape}; expected ({n},)")
    if not np.issubdtype(idx.dtype, np.integer):
        raise InputError(f"resampler {source} returned dtype {idx.dtype}; expected integers")
    if n and (idx.min() < 0 or idx.max() >= n):
        raise InputError(
            f"resampler {source} returned indexes outside [0, {n}): "
            f"min {idx.min()}, max {idx.max()}")
    return idx.astype(np.intp, copy=False)
