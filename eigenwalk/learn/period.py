"""Cycle length of a periodic motion: folding, signal-to-noise ratio, period estimate.

Section 3.2 of Ormoneit et al.: for a candidate period ``p`` the sequence is folded onto
the phases ``k = t mod p``; the phase means form the candidate's mean cycle. The signal is
the mean square of that cycle, the noise the variance left around it (with the number of
phase means as lost degrees of freedom), and the period is the candidate whose summed
signal-to-noise ratio is largest.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from .._numbers import frame_rate
from .._warnings import warn
from ..errors import InputError
from ..motion import MotionSequence
from .align import check_observed

__all__ = ["snr_curve", "estimate_period", "PeriodEstimate", "DEFAULT_PERIODS",
           "DEFAULT_PERIOD_SECONDS", "default_periods", "candidate_periods"]

#: Default span of candidate periods in seconds, both ends included: the paper's 50 to
#: 250 frames at CMU's 120 frames/s (0.42 s to 2.08 s), which hold a walking cycle.
DEFAULT_PERIOD_SECONDS = (50 / 120, 250 / 120)

#: The default candidate periods in frames at 120 frames/s. Sequences get
#: :func:`default_periods` of their own frame rate; a plain array, which has none, these.
DEFAULT_PERIODS = range(50, 251)

#: A sub-multiple ``p / j`` of the best candidate replaces it when the fraction of the
#: variance its phase means explain is at least this fraction of the best candidate's.
#: The SNR itself cannot decide: a multiple ``j p`` folds the data as well as ``p`` or
#: better (a period that is not a whole number of frames drifts at ``p`` but not at
#: ``2 p``; with little noise ``p`` scores a small fraction of ``2 p``), yet ``p`` still
#: explains nearly all that ``2 p`` does over a few cycles (0.98 of it on synthetic
#: walks). Over many cycles the drift blurs the fold at every whole period near ``p``
#: (0.74 of what 201 frames explain at 100 and 101 after 60 cycles of 100.5, 0.31-0.36 at
#: 27 and 28 after 30 of 27.5), so ``p / j`` that is not a whole number is also folded at
#: that length, its phases in ``round(p / j)`` bins, without drift (0.98-1.0 of the
#: multiple's on synthetic walks of 10-60 cycles). Half a walking cycle (left and right
#: swapped) explains at most 0.4 of what the period does on the CMU training walks (0.2
#: on synthetic ones, 0.08 folded so at half an odd period).
#: The fraction counts what the phase means explain beyond their own noise (the noise
#: variance once per phase, at least 0), and none is replaced where the best candidate's
#: is 0: pure noise explains p / T of itself at candidate ``p`` of T frames, twice as much
#: at ``2 p``. Without that, 6 angles with white noise 1.4 and 2.0 times the cycle's RMS
#: over 5 cycles of 90-140 frames got ``2 p`` in 27 and 30 of 40 walks (35 at 2.0 over 10
#: cycles); now none (2 of those 40 at 2.0 get a period 4% off, the maximiser just below
#: ``2 p`` at the end of the candidates), and the 44 CMU training walks keep their
#: periods at 120, 60 and 30 frames/s.
MULTIPLE_RATIO = 0.8

#: ... and when the best candidate's cycle (its phase means) repeats j times within it:
#: the part of the cycle outside the harmonics that a period of best / j allows is at most
#: this fraction of the cycle's energy, or at most :data:`REPEAT_NOISE_RATIO` times what the
#: noise of the phase means puts there. Without this test an angle whose second harmonic
#: dominates had half its period taken: 0.45 sin(2 pi t / 100) + sin(4 pi t / 100) with
#: noise 0.02 gave 50 frames (its phase means at 50 explain 0.83 of what those at 100 do);
#: the CMU foot angle lfoot.rx alone gave half the period in 5 of the 44 training walks
#: (1 with the test). A period that is not a whole number of frames still passes: its
#: multiple's cycle is the period's cycle repeated, up to a fraction of a frame of drift
#: (at most 1.3e-3 of the energy outside the allowed harmonics on synthetic walks of 4-40
#: cycles of 54.2-120.7 frames; with the fold at a fractional ``p / j`` of
#: :data:`MULTIPLE_RATIO`, no multiple is returned for 10-60 cycles of 90-140 frames nor
#: for 10-30 cycles of 22-35). Where no angle is observed at every phase of the
#: multiple, as after random frame dropout, each angle is tested at its observed phases.
REPEAT_FRACTION = 0.01

#: See :data:`REPEAT_FRACTION`; about 1 for a cycle that repeats exactly plus noise.
REPEAT_NOISE_RATIO = 10.0

#: An angle dominated by its second harmonic folds nearly perfectly at multiples of half
#: the period, and one of them that is close to whole frames, 3/2 of the period, can
#: carry the summed SNR although the other angles hardly fold there: its sub-multiples
#: are then half the period or less. A fraction k/j of the SNR's maximiser (k >= 2)
#: whose residual noise variances are smaller by this factor or more (geometric mean over
#: the angles) is taken instead. The true period left 5.2-8.5 times less noise than the
#: maximiser where one angle is a pure second harmonic and one a fundamental at 15 times
#: the noise, and 1.6-7.0 times less in 6 of 10 random three-angle cases that gave 3/2 of
#: the period (the other 4 have fundamentals of a few per cent of the variance). No fraction
#: came near on the 44 CMU training walks at 120, 60 and 30 frames/s (its noise was 1.7
#: times the maximiser's or more) nor on the synthetic walks (45 times or more).
FRACTION_GAIN = 1.25

# Largest denominator j of the fractions k/j tried (2/3 ... 5/6).
_MOST_PARTS = 6

#: An angle's ratio at a candidate counts only with at least this fraction of the
#: candidate's phases as residual degrees of freedom (observed frames minus observed
#: phases); a complete sequence of two cycles has one per phase.
MIN_DOF_FRACTION = 0.25

#: Mean per-angle ratio at the estimated period below which the sequence is warned about
#: as perhaps not periodic: its folded cycle then varies less than the noise around it.
#: White noise gives about 1 / (number of cycles), at most 1/2 (0.13-0.54 measured), and
#: the 44 CMU training walks 1.7 (10_04) to 91. When the multiple that the estimate
#: replaced folds above it, the warning says instead that the cycle drifts against the
#: estimate (30 cycles of 27.5 frames at 28: 0.53, at 55 far above).
WEAK_RATIO = 1.0

# How near (as a fraction of it) a period must lie to another to stand for it: the local
# maximum around a sub-multiple best / j (seldom a whole number of frames) and the whole
# periods just beyond the requested range are looked for this near. One value for both,
# so that the documented "within 3%" holds for each.
_NEAR = 0.03


def _as_array(seq: MotionSequence | np.ndarray) -> tuple[np.ndarray, tuple[str, ...], str]:
    if isinstance(seq, MotionSequence):
        return seq.angles, seq.names, seq.describe()
    z = np.asarray(seq, dtype=np.float64)
    if z.ndim == 1:
        z = z[:, None]
    if z.ndim != 2:
        raise InputError(f"seq must be a MotionSequence or a (T, m) array, got shape {z.shape}")
    if np.isinf(z).any():
        raise InputError("seq contains +-inf; use NaN for missing values")
    return z, tuple(f"column {a}" for a in range(z.shape[1])), "sequence"


def default_periods(fps: float) -> range:
    """The default candidate periods in whole frames at a frame rate.

    Parameters
    ----------
    fps : float
        Frames per second, > 0.

    Returns
    -------
    range
        The whole frames within :data:`DEFAULT_PERIOD_SECONDS` (at least 2): 50..250 at
        120 frames/s, 13..62 at 30.

    Examples
    --------
    >>> default_periods(120), default_periods(30)
    (range(50, 251), range(13, 63))
    """
    rate = frame_rate(fps)
    low, high = DEFAULT_PERIOD_SECONDS
    # the tolerance keeps 50 / 120 * 120 = 50.000000000000007 a candidate
    first = max(2, math.ceil(low * rate - 1e-9))
    last = max(first, math.floor(high * rate + 1e-9))
    return range(first, last + 1)


def _periods_for(seq, periods: Iterable[int] | None) -> Iterable[int]:
    """``periods``, or the default candidates at ``seq``'s frame rate when None."""
    if periods is not None:
        return periods
    return default_periods(seq.fps) if isinstance(seq, MotionSequence) else DEFAULT_PERIODS


def candidate_periods(n_frames: int, periods: Iterable[int] = DEFAULT_PERIODS,
                      where: str = "sequence") -> np.ndarray:
    """The candidate periods that fit at least two full cycles into ``n_frames``.

    Parameters
    ----------
    n_frames : int
        Sequence length T in frames.
    periods : iterable of int
        Requested candidates in frames, each >= 2 (default :data:`DEFAULT_PERIODS`, the
        120 fps range: this function knows no frame rate; see :func:`default_periods`).
    where : str
        Name of the sequence, for the error message.

    Returns
    -------
    ndarray of int, shape (P,)
        The sorted, unique candidates ``p`` with ``2 p <= n_frames``.

    Raises
    ------
    InputError
        If a candidate is not an integer >= 2, or none is left.
    """
    requested = np.asarray(list(periods))
    if requested.size == 0:
        raise InputError("periods is empty; give candidate periods in frames, e.g. 50:250")
    if (not np.issubdtype(requested.dtype, np.number) or not np.isfinite(requested).all()
            or np.any(requested != np.round(requested))):
        raise InputError(f"periods must be integers (frames), got {requested[:5]}...")
    requested = np.unique(requested.astype(np.int64))
    if requested[0] < 2:
        raise InputError(f"periods must be >= 2 frames, got {requested[0]}")
    usable = requested[2 * requested <= n_frames]
    if usable.size == 0:
        raise InputError(
            f"{where} has {n_frames} frames, too short for two full cycles of any candidate "
            f"period {requested[0]}..{requested[-1]}; it needs at least {2 * requested[0]} "
            f"frames or shorter candidate periods")
    return usable


def _fold_matrix(n_frames: int, periods: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """Sparse (sum(periods), T) matrix whose row ``start[p] + k`` sums frames t = k mod p.

    Built directly in CSR form: row (p, k) holds frames k, k + p, k + 2p, ... < T.
    Indices are int32 (half the memory traffic of int64) while they fit.
    """
    starts = np.concatenate([[0], np.cumsum(periods)[:-1]])
    n_rows = int(periods.sum())
    nnz = int(periods.size) * n_frames
    itype = np.int32 if max(nnz, n_rows, n_frames) < 2 ** 31 - 1 else np.int64
    row_period = np.repeat(periods.astype(itype), periods)
    row_phase = np.arange(n_rows, dtype=itype) - np.repeat(starts.astype(itype), periods)
    row_counts = (n_frames - row_phase + row_period - 1) // row_period
    indptr = np.zeros(n_rows + 1, dtype=itype)
    np.cumsum(row_counts, out=indptr[1:])
    entry_row = np.repeat(np.arange(n_rows, dtype=itype), row_counts)
    within = np.arange(nnz, dtype=itype) - indptr[entry_row]
    indices = row_phase[entry_row] + within * row_period[entry_row]
    fold = sp.csr_matrix((np.ones(nnz), indices, indptr), shape=(n_rows, n_frames))
    return fold, starts


class _Folding(NamedTuple):
    """Every candidate's fold: per candidate and angle (P, m) the ``snr`` (NaN where
    undefined), the ``explained`` fraction of the variance (beyond the noise of the
    phase means, see :data:`MULTIPLE_RATIO`) and the ``noise``; per phase
    row (sum of periods, m) the ``sums`` of the centred angles and their ``counts``;
    candidate i owns rows ``starts[i]`` to ``starts[i] + periods[i]``; per angle (m,) the
    ``total`` sum of squares of the centred angle."""

    snr: np.ndarray
    explained: np.ndarray
    noise: np.ndarray
    sums: np.ndarray
    counts: np.ndarray
    starts: np.ndarray
    periods: np.ndarray
    total: np.ndarray


def _repeating_basis(period: int, j: int) -> np.ndarray:
    """(period, d) basis of the cycles over ``period`` phases that repeat j times: the
    constant, and the cosines and sines of the harmonics h > 0 divisible by j (less a sine
    that vanishes at every phase, h = period / 2)."""
    phase = 2.0 * np.pi * np.arange(period)[:, None] / period
    harmonics = np.arange(j, period // 2 + 1, j)
    sines = harmonics[2 * harmonics != period]
    return np.hstack([np.ones((period, 1)), np.cos(phase * harmonics),
                      np.sin(phase * sines)])


def _off_harmonic(means: np.ndarray, counts: np.ndarray, j: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per angle, from phase ``means`` and ``counts`` (period, m): the energy of the
    phase means outside the cycles that repeat j times, their energy, and what pure noise
    of unit variance would put outside (NaN for an angle too sparsely observed to tell).

    An angle observed at every phase takes the harmonics of its spectrum that are not
    divisible by j (:data:`REPEAT_FRACTION`). Another one is fitted, at its observed
    phases only, with the harmonics that are (least squares): a phase without
    observations has no mean, and entered as 0 it put energy at every harmonic, so that
    the multiple of a period with random frame dropout stood (30% of the frames dropped
    from a sinusoid and its second harmonic of 100 frames, 5 cycles: 200 frames in 18 of
    40 cases). Its ``d`` coefficients cost as many degrees of freedom; with fewer than
    :data:`MIN_DOF_FRACTION` of those of a complete cycle (period - d) left, it is NaN.
    """
    period, m = means.shape
    off, energy, expected = np.zeros(m), np.zeros(m), np.full(m, np.nan)
    seen = counts > 0
    inverse = np.divide(1.0, counts, out=np.zeros_like(counts), where=seen)
    complete = seen.all(axis=0)
    if complete.any():
        # each harmonic's share of sum_k means_k^2 (Parseval, real FFT)
        spectrum = np.abs(np.fft.rfft(means[:, complete], axis=0)) ** 2 / period
        spectrum[1:(period + 1) // 2] *= 2.0
        off[complete] = spectrum[np.arange(spectrum.shape[0]) % j != 0].sum(axis=0)
        energy[complete] = spectrum.sum(axis=0)
        # pure noise puts its share (1 - 1/j) of the variance of the phase means,
        # sum_k noise / n_k, outside
        expected[complete] = (1.0 - 1.0 / j) * inverse[:, complete].sum(axis=0)
    holed = np.flatnonzero(~complete)
    if holed.size:
        basis = _repeating_basis(period, j)
        d = basis.shape[1]
        for a in holed:
            rows = seen[:, a]
            n = int(rows.sum())
            if n - d < max(1.0, MIN_DOF_FRACTION * (period - d)):
                continue
            y = means[rows, a]
            energy[a] = y @ y
            # least squares at the observed phases with the cycles that repeat
            fit = np.linalg.lstsq(basis[rows], y, rcond=None)[0]
            residual = y - basis[rows] @ fit
            off[a] = residual @ residual
            # the residual keeps (n - d) / n of the noise (1 - 1/j when complete)
            expected[a] = (1.0 - d / n) * inverse[rows, a].sum()
    return off, energy, expected


def _repeats_within(folding: _Folding, index: int, j: int) -> bool:
    """Whether the cycle of candidate ``index`` is j repetitions of one of period / j
    frames, up to :data:`REPEAT_FRACTION` of its energy or :data:`REPEAT_NOISE_RATIO` times
    the noise of its phase means (see :data:`REPEAT_FRACTION`).

    A cycle of period / j frames (a whole number or not) sampled over ``period`` frames has
    energy only in the harmonics h of the longer cycle with h divisible by j. Only angles
    observed at every phase are tested, when there are any; otherwise each angle at the
    phases it is observed at (see :func:`_off_harmonic`).
    """
    rows = slice(folding.starts[index], folding.starts[index] + folding.periods[index])
    counts = folding.counts[rows]
    noise = folding.noise[index]
    sums = folding.sums[rows]
    complete = (counts > 0).all(axis=0)
    if complete.any():
        counts, noise, sums = counts[:, complete], noise[complete], sums[:, complete]
    means = np.divide(sums, counts, out=np.zeros_like(counts), where=counts > 0)
    off, energy, expected = _off_harmonic(means, counts, j)
    tested = np.isfinite(expected)
    if not tested.any():
        return False
    off, energy, expected = off[tested], energy[tested], expected[tested]
    noise = noise[tested]
    if off.sum() <= REPEAT_FRACTION * energy.sum():
        return True
    used = (noise > 0) & (energy > 0)
    if not used.any():
        return False
    ratio = np.sum(off[used] / noise[used]) / np.sum(expected[used])
    return bool(ratio <= REPEAT_NOISE_RATIO)


def _explained_at(folding: _Folding, index: int, j: int) -> float:
    """The variance fraction (mean over angles, beyond the noise of the phase means, as
    ``folding.explained``) that phase means explain at period / j frames of candidate
    ``index``, a whole number or not: the phases ``t mod (period / j)`` in
    ``round(period / j)`` bins of equal width (at a whole period / j, its fold). Each
    bin gathers whole phases of the candidate, whose phase ``t mod period`` fixes
    ``t mod (period / j)``.

    A period that is not a whole number of frames drifts at the whole periods near it,
    one frame every 1 / (its fractional part) cycles, and over many cycles their fold is
    blurred; here it does not drift, as at its whole multiple (see
    :data:`MULTIPLE_RATIO`)."""
    period = int(folding.periods[index])
    rows = slice(folding.starts[index], folding.starts[index] + period)
    shorter = period / j
    n_bins = max(1, int(round(shorter)))
    bins = np.minimum((np.mod(np.arange(period), shorter) * (n_bins / shorter)).astype(
        np.int64), n_bins - 1)
    gather = np.zeros((n_bins, period))
    gather[bins, np.arange(period)] = 1.0
    sums, counts = gather @ folding.sums[rows], gather @ folding.counts[rows]
    explained = np.sum(np.divide(sums * sums, counts, out=np.zeros_like(sums),
                                 where=counts > 0), axis=0)
    # less the noise of the bins' means, as folding.explained
    explained = np.maximum(explained - (counts > 0).sum(axis=0) * folding.noise[index], 0.0)
    total = folding.total
    return float(np.mean(np.where(total > 0, explained / np.where(total > 0, total, 1.0),
                                  0.0)))


def _fold_statistics(z: np.ndarray, periods: np.ndarray) -> _Folding:
    """Fold ``z`` at every candidate period (see :class:`_Folding`)."""
    observed = ~np.isnan(z)
    n_obs = observed.sum(axis=0)
    centred = np.where(observed, z, 0.0)
    means = centred.sum(axis=0) / np.maximum(n_obs, 1)
    centred = np.where(observed, centred - means, 0.0)
    # a constant angle must have exactly zero variance, not the rounding of its centring
    spread = np.nanmax(np.where(observed, z, -np.inf), axis=0) - \
        np.nanmin(np.where(observed, z, np.inf), axis=0)
    centred[:, spread <= 1e-12 * np.maximum(1.0, np.abs(means))] = 0.0
    fold, starts = _fold_matrix(z.shape[0], periods)
    m = z.shape[1]
    sums = fold @ centred                                     # (sum p, m) phase sums
    # frames per phase: the row lengths, except in columns with missing values
    counts = np.repeat(np.diff(fold.indptr).astype(np.float64)[:, None], m, axis=1)
    holed = np.flatnonzero(~observed.all(axis=0))
    if holed.size:
        counts[:, holed] = fold @ observed[:, holed].astype(np.float64)
    inverse = np.divide(1.0, counts, out=np.zeros_like(counts), where=counts > 0)
    # per-phase terms zbar**2, n zbar**2 and [phase observed], reduced to one value per
    # period in a single pass
    terms = np.empty((sums.shape[0], 3 * m))
    np.multiply(sums * sums, inverse, out=terms[:, m:2 * m])
    np.multiply(terms[:, m:2 * m], inverse, out=terms[:, :m])
    np.greater(counts, 0, out=terms[:, 2 * m:], casting="unsafe")
    reduced = np.add.reduceat(terms, starts, axis=0)
    signal_sum, explained_sum, n_phases = (reduced[:, :m], reduced[:, m:2 * m],
                                           reduced[:, 2 * m:])
    total = (centred ** 2).sum(axis=0)
    dof = n_obs[None, :] - n_phases
    signal = signal_sum / np.maximum(n_phases, 1.0)
    residual = np.maximum(total[None, :] - explained_sum, 0.0)
    # a noiseless periodic angle has zero residual; floor the noise at a tiny fraction of
    # its variance so that its ratio is large but finite
    floor = 1e-12 * total[None, :] / np.maximum(n_obs[None, :], 1)
    noise = np.maximum(residual / np.where(dof > 0, dof, 1.0), floor)
    snr = np.where(total[None, :] > 0, signal / np.where(noise > 0, noise, 1.0), 0.0)
    # each phase mean carries its noise, which adds about the noise variance per phase to
    # explained_sum: pure noise "explains" p / T of itself at candidate p, so a multiple
    # explains more than its period at low signal-to-noise; the fraction counts the part
    # beyond that (see MULTIPLE_RATIO)
    beyond = np.maximum(explained_sum - n_phases * noise, 0.0)
    fraction = np.where(total[None, :] > 0,
                        beyond / np.where(total > 0, total, 1.0)[None, :], 0.0)
    # With few residual degrees of freedom (an angle occluded for most of a short
    # sequence) the noise is a chi-square of a few terms, by chance tiny, and one such
    # ratio would outweigh all the others.
    enough = dof >= np.maximum(1.0, MIN_DOF_FRACTION * n_phases)
    return _Folding(np.where(enough, snr, np.nan), fraction, noise, sums, counts, starts,
                    periods, total)


def _checked(seq, periods) -> tuple[np.ndarray, tuple[str, ...], np.ndarray, str]:
    z, names, where = _as_array(seq)
    usable = candidate_periods(z.shape[0], _periods_for(seq, periods), where)
    check_observed(z, names, where)
    return z, names, usable, where


def snr_curve(seq: MotionSequence | np.ndarray, periods: Iterable[int] | None = None,
              *, per_angle: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Signal-to-noise ratio of folding ``seq`` at each candidate period.

    For candidate ``p`` and angle ``a`` (centred on its observed mean), with
    ``zbar(k)`` the mean of the observed frames ``t`` with ``t mod p == k``:
    ``signal = mean_k zbar(k)**2`` over the phases that have an observation,
    ``noise = sum_t (z(t) - zbar(t mod p))**2 / (n_observed - n_phases)`` and the ratio is
    ``signal / noise``. NaN entries are missing and left out of every sum.

    Only candidates with at least two full cycles in the sequence (``2 p <= T``) are
    kept: with fewer, each phase mean rests on a single frame and the noise is undefined.

    Parameters
    ----------
    seq : MotionSequence or array_like, shape (T, m)
        Angles in radians (any unit works: the ratio is scale free), NaN = missing.
    periods : iterable of int, optional
        Candidate periods in frames; default :func:`default_periods` at the sequence's
        frame rate (50..250 at 120 frames/s; :data:`DEFAULT_PERIODS` for an array).
    per_angle : bool
        False (default): return the ratio summed over angles, the paper's eq. (1).
        True: return one curve per angle.

    Returns
    -------
    periods : ndarray of int, shape (P,)
        The candidates used (sorted, ``2 p <= T``).
    snr : ndarray, shape (P,) or (P, m)
        Summed ratio, or per-angle ratios (NaN where an angle has too few observations
        for a candidate: fewer residual degrees of freedom, observed frames minus observed
        phases, than a quarter of its observed phases (:data:`MIN_DOF_FRACTION`), or none;
        such entries count as 0 in the sum). An angle with zero variance has ratio 0.

    Raises
    ------
    InputError
        If no candidate leaves two full cycles, or an angle has no observation at all.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(600)
    >>> z = np.sin(2 * np.pi * t / 120)[:, None]
    >>> p, snr = snr_curve(z, range(50, 251))
    >>> int(p[np.argmax(snr)])
    120
    """
    z, _, usable, _ = _checked(seq, periods)
    snr = _fold_statistics(z, usable).snr
    if per_angle:
        return usable, snr
    return usable, np.nansum(snr, axis=1)


@dataclass(frozen=True)
class PeriodEstimate:
    """Result of :func:`estimate_period`.

    Attributes
    ----------
    period : int
        Estimated cycle length in frames.
    periods : ndarray of int, shape (P,)
        Candidates evaluated.
    snr : ndarray, shape (P,)
        Summed signal-to-noise ratio of each candidate.
    snr_per_angle : ndarray, shape (P, m)
        Ratio of each candidate and angle.
    names : tuple of str
        Angle names (m,).
    best : int
        The candidate with the largest summed ratio (``period`` or a multiple of it).
    at_limit : bool
        True when ``period`` is the longest candidate that fits two cycles while longer
        ones were asked for: the sequence may hold fewer than two of its true cycles
        (:func:`estimate_period` warns).
    at_edge : bool
        True when ``period`` is the shortest or the longest of two or more requested
        candidates and a whole period just beyond that end (within 3%) folds the data
        better: the true cycle may lie outside the range asked for
        (:func:`estimate_period` warns).
    """

    period: int
    periods: np.ndarray
    snr: np.ndarray
    snr_per_angle: np.ndarray
    names: tuple[str, ...]
    best: int
    at_limit: bool = False
    at_edge: bool = False

    @property
    def peak(self) -> float:
        """Summed ratio at the estimated period."""
        return float(self.snr[np.searchsorted(self.periods, self.period)])


def _spacing(periods: np.ndarray, centre: float) -> float:
    """The gap between the candidates on either side of ``centre`` (at either end of the
    candidates, the gap of the last two; 1 for a single candidate)."""
    if periods.size < 2:
        return 1.0
    index = int(np.clip(np.searchsorted(periods, centre), 1, periods.size - 1))
    return float(periods[index] - periods[index - 1])


def _near(periods: np.ndarray, snr: np.ndarray, centre: float, half_width: float) -> int:
    """The candidate of largest ``snr`` within ``half_width`` of ``centre``; -1 when none
    lies that near."""
    near = np.flatnonzero(np.abs(periods - centre) <= half_width)
    if near.size == 0:
        return -1
    return int(near[np.argmax(snr[near])])


def _half_width(centre: float) -> float:
    """How far from ``centre`` a period may lie to stand for it: :data:`_NEAR` of it, and
    at least 1 frame (which that fraction of a short cycle is less than)."""
    return max(1.0, _NEAR * centre)


def _best_fold(z: np.ndarray, periods: np.ndarray) -> tuple[int, float, float] | None:
    """Fold ``z`` afresh at the whole ``periods`` (not candidates of its folding) that fit
    two cycles: the one of largest summed SNR, that sum and its variance fraction (mean
    over angles); None when none fits."""
    periods = periods[2 * periods <= z.shape[0]]
    if periods.size == 0:
        return None
    folding = _fold_statistics(z, periods)
    scores = np.nansum(folding.snr, axis=1)
    index = int(np.argmax(scores))
    return int(periods[index]), float(scores[index]), float(folding.explained[index].mean())


def _local_max(periods: np.ndarray, snr: np.ndarray, centre: float) -> int:
    """The candidate of largest ``snr`` near ``centre`` (:func:`_half_width`), or within
    the local spacing of the candidates where that is wider: on a grid coarser than
    :data:`_NEAR` (every 10th frame, say) the nearest candidates to ``centre`` lie further
    off, and a multiple of the period was returned for want of them. -1 when there is
    none."""
    return _near(periods, snr, centre, max(_half_width(centre), _spacing(periods, centre)))


def _explained_near(z: np.ndarray, periods: np.ndarray, snr: np.ndarray,
                    explained: np.ndarray, centre: float) -> float:
    """The variance fraction (mean over angles) explained at the SNR's local maximum
    near ``centre`` (:func:`_half_width`), folding at those whole periods afresh where no
    candidate lies that near (a coarse grid): a candidate a few frames off the cycle
    drifts through the sequence and explains far less (true periods of 104-127 frames on
    a grid of every 10th frame gave their doubles)."""
    half_width = _half_width(centre)
    index = _near(periods, snr, centre, half_width)
    if index >= 0:
        return float(explained[index])
    fine = _best_fold(z, np.arange(max(2, math.ceil(centre - half_width)),
                                   math.floor(centre + half_width) + 1))
    return 0.0 if fine is None else fine[2]


def _warn_if_at_edge(z: np.ndarray, where: str, requested: np.ndarray, period: int,
                     peak: float) -> bool:
    """Whether a whole period just outside the ``requested`` candidates (within
    :func:`_half_width` of the end that ``period`` is at, rounded up to whole frames)
    folds ``z`` to a summed SNR above ``peak``, with a ``UserWarning`` naming it; False
    when ``period`` is at neither end of two or more candidates, or nothing there scores
    higher or fits two cycles. A cycle beyond the range makes the SNR rise up to its
    end: true 127 frames asked for 50..120 gave 120 with no word."""
    requested = np.unique(np.asarray(requested).astype(np.int64))
    if requested.size < 2 or requested[0] < period < requested[-1]:
        return False
    reach = math.ceil(_half_width(period))
    shortest = period == requested[0]
    if shortest:
        beyond = np.arange(max(2, period - reach), period)
    else:
        beyond = np.arange(period + 1, period + reach + 1)
    outside = _best_fold(z, beyond)
    if outside is None or outside[1] <= peak:
        return False
    warn(
        f"{where}: the estimated period ({period} frames) is the "
        f"{'shortest' if shortest else 'longest'} candidate asked for ({requested[0]}.."
        f"{requested[-1]}), and the data fold better at {outside[0]} frames, outside that "
        f"range: the true cycle may lie there; widen the candidate periods")
    return True


def _fraction_with_less_noise(periods: np.ndarray, snr: np.ndarray, noise: np.ndarray,
                           best: int) -> int:
    """The candidate to look for sub-multiples from: ``best``, unless the SNR's local
    maximum near a fraction k/j of it (2 <= k < j <= 6, coprime) leaves less residual
    noise: its per-angle noise variances, over those of ``best``, have a geometric mean
    of at most 1 / :data:`FRACTION_GAIN` (the least such)."""
    chosen, least = best, -math.log(FRACTION_GAIN)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(3, _MOST_PARTS + 1):
            for k in range(2, j):
                if math.gcd(k, j) != 1:
                    continue
                centre = periods[best] * k / j
                candidate = _local_max(periods, snr, centre)
                if candidate < 0:
                    continue
                ratio = np.log(noise[candidate] / noise[best])
                change = float(np.mean(ratio[np.isfinite(ratio)])) if np.isfinite(
                    ratio).any() else 0.0
                if change <= least:
                    chosen, least = candidate, change
    return chosen


def estimate_period(seq: MotionSequence | np.ndarray,
                    periods: Iterable[int] | None = None) -> PeriodEstimate:
    """Estimate the cycle length of ``seq`` as the maximiser of the summed SNR curve.

    A multiple ``j p`` of the true period folds the data as well as ``p`` does, so its
    ratio is about as high, or higher (each phase mean rests on fewer frames, and a
    period that is not a whole number of frames folds better at a multiple).
    The maximiser ``best`` is therefore replaced by its sub-multiple of largest ``j``
    (the SNR's local maximum within 3% of ``best / j``, or within the spacing of the
    candidates around it where that is wider) whose phase means explain at
    least :data:`MULTIPLE_RATIO` (0.8) of the variance fraction (mean over angles) that
    the maximiser's explain, each beyond the noise variance per phase that its phase
    means carry (which would favour the longer candidate at low signal-to-noise), and
    none where the maximiser's explain nothing beyond it (or the phase means at
    ``best / j`` itself, binned into ``round(best / j)`` phases, where that is no whole
    number: the whole periods near a fractional one drift through many cycles and fold
    worse), provided the maximiser's
    cycle is j repetitions of a shorter one (see :data:`REPEAT_FRACTION`; an angle
    dominated by its second harmonic would otherwise get half its period; where no angle
    is observed at every phase of the maximiser, as after random frame dropout, each is
    tested at its observed phases).
    Before that, a fraction ``k / j`` of ``best`` whose residual noise is
    :data:`FRACTION_GAIN` (1.25) times smaller or more takes its place (a second
    harmonic can make 3/2 of the period the maximiser).

    Parameters
    ----------
    seq : MotionSequence or array_like, shape (T, m)
        Angles, NaN = missing.
    periods : iterable of int, optional
        Candidate periods in frames; default :func:`default_periods` at the sequence's
        frame rate (0.42 s to 2.08 s: 50..250 at 120 frames/s; :data:`DEFAULT_PERIODS`
        for an array). Only those with two full cycles in the sequence are used (see
        :func:`snr_curve`).

    Returns
    -------
    PeriodEstimate
        The period (frames), the candidates and the summed and per-angle SNR curves.

    Raises
    ------
    InputError
        As :func:`snr_curve`, and when no angle varies.

    Warns
    -----
    UserWarning
        When the estimate is the longest candidate that fits two cycles while longer ones
        were asked for (``PeriodEstimate.at_limit``): a sequence shorter than two of its
        cycles gives that limit, as the summed ratio rises up to it. When it is the
        shortest or the longest of the requested candidates and a period just beyond
        that end scores higher (``PeriodEstimate.at_edge``): the cycle may lie outside
        them. Also when the mean
        per-angle ratio at the estimate is below :data:`WEAK_RATIO` (the sequence may not
        be periodic: white noise gets a period too), or, where the multiple of the
        estimate that maximised the ratio is above it, that the cycle drifts against the
        estimate (a period that is not a whole number of frames, over many cycles).
    """
    periods = list(_periods_for(seq, periods))
    z, names, usable, where = _checked(seq, periods)
    folding = _fold_statistics(z, usable)
    per_angle = folding.snr
    total = np.nansum(per_angle, axis=1)
    if not np.any(total > 0):
        raise InputError(f"{where}: no angle varies (every column is constant "
                         f"where observed), so it has no period")
    explained = folding.explained.mean(axis=1)
    best = int(np.argmax(total))
    start = _fraction_with_less_noise(usable, total, folding.noise, best)
    chosen = start
    for j in range(2, int(usable[start] // usable[0]) + 1):
        centre = usable[start] / j
        candidate = _local_max(usable, total, centre)
        if candidate < 0:
            continue
        needed = MULTIPLE_RATIO * explained[start]
        if needed > 0 and ((_explained_near(z, usable, total, explained, centre) >= needed
                or (usable[start] % j and _explained_at(folding, start, j) >= needed))
                and _repeats_within(folding, start, j)):
            chosen = candidate
    at_limit = bool(chosen == usable.size - 1 and max(periods) > usable[-1])
    if at_limit:
        # A cycle longer than half the sequence folds best at the longest candidate that
        # fits two cycles: the ratio rises up to that limit. A cycle of exactly that
        # length looks the same, so this is a warning, not an error.
        warn(
            f"{where}: the estimated period is the longest candidate that fits "
            f"two cycles into its {z.shape[0]} frames ({usable[-1]}); the true cycle may "
            f"be longer than half the sequence. Leave it out unless it holds two whole "
            f"cycles (candidate periods up to {usable[-1]} frames accept it silently)")
    at_edge = _warn_if_at_edge(z, where, periods, int(usable[chosen]),
                               float(total[chosen]))
    weak = float(np.nanmean(per_angle[chosen]))
    folded = float(np.nanmean(per_angle[start]))
    if weak < WEAK_RATIO <= folded:
        # the multiple it stands for folds well: the sequence is periodic, but the whole
        # period drifts through it (30 cycles of 27.5 frames, say)
        warn(
            f"{where}: at the estimated period ({usable[chosen]} frames) the folded cycle "
            f"varies less than the noise around it (mean ratio {weak:.2f} per angle, below "
            f"{WEAK_RATIO:g}), while its multiple {usable[start]} folds it well "
            f"({folded:.2f}): the cycle drifts against the estimate over the "
            f"{z.shape[0] / usable[chosen]:.0f} cycles (a period that is not a whole "
            f"number of frames, or a changing pace); estimate the period on shorter "
            f"pieces of the sequence")
    elif weak < WEAK_RATIO:
        warn(
            f"{where}: at the estimated period ({usable[chosen]} frames) the "
            f"folded cycle varies less than the noise around it (mean ratio {weak:.2f} per "
            f"angle, below {WEAK_RATIO:g}; white noise gives about 1 / the number of "
            f"cycles): the sequence may not be periodic")
    return PeriodEstimate(period=int(usable[chosen]), periods=usable, snr=total,
                          snr_per_angle=per_angle, names=names, best=int(usable[best]),
                          at_limit=at_limit, at_edge=at_edge)
