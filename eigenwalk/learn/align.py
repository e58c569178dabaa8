"""Joint alignment of cyclic sequences: periodic regression spline reference and offsets.

Section 3.2 (Figure 3) of Ormoneit et al.: given each sequence's period ``p(i)``, find
integer offsets ``o(i)`` and one periodic reference curve ``r_a`` per angle minimising

    sum_i sum_a sum_{t observed} [z_{i,a}(t) - r_a(((t + o(i)) mod p(i)) / p(i))]**2

by alternating a linear least-squares fit of the reference (offsets fixed) with an
exhaustive search of each offset (reference fixed). Neither step can raise the error.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided
import scipy.sparse as sp

from .._numbers import positive, whole
from ..errors import InputError
from ..motion import MotionSequence
from ._iterations import warn_not_converged

__all__ = ["align", "Alignment", "PeriodicSpline", "periodic_basis"]


def bspline_weights(f: np.ndarray, nu: int) -> np.ndarray:
    """Uniform cubic B-spline weights (..., 4) of the four active basis functions.

    ``f`` in [0, 1) is the position inside a knot interval; ``nu`` is the derivative
    order with respect to ``f``.
    """
    if nu == 0:
        w = [(1 - f) ** 3, 3 * f ** 3 - 6 * f ** 2 + 4, -3 * f ** 3 + 3 * f ** 2 + 3 * f + 1,
             f ** 3]
    elif nu == 1:
        w = [-3 * (1 - f) ** 2, 9 * f ** 2 - 12 * f, -9 * f ** 2 + 6 * f + 3, 3 * f ** 2]
    elif nu == 2:
        w = [6 * (1 - f), 18 * f - 12, -18 * f + 6, 6 * f]
    else:
        raise InputError(f"derivative order nu must be 0, 1 or 2, got {nu}")
    return np.stack(w, axis=-1) / 6.0


def periodic_basis(x: np.ndarray, n_knots: int, nu: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Periodic uniform cubic B-spline basis on [0, 1) with ``n_knots`` equal intervals.

    Parameters
    ----------
    x : array_like, shape (N,)
        Phases; taken modulo 1.
    n_knots : int
        Number of knots (= basis functions = intervals), >= 4.
    nu : int
        Derivative order (0, 1, 2) with respect to ``x``.

    Returns
    -------
    index : ndarray of int, shape (N, 4)
        The basis functions that are non-zero at each ``x``.
    weight : ndarray, shape (N, 4)
        Their values (or derivatives) there.
    """
    u = np.mod(np.asarray(x, dtype=np.float64), 1.0) * n_knots
    cell = np.floor(u)
    f = u - cell
    cell = cell.astype(np.int64) % n_knots
    index = (cell[..., None] + np.arange(4)) % n_knots
    return index, bspline_weights(f, nu) * float(n_knots) ** nu


class PeriodicSpline:
    """A periodic cubic spline per angle on the phase interval [0, 1).

    Uniform knots at ``j / n_knots``; the value and its first and second derivatives are
    continuous everywhere, across the wrap from 1 back to 0 included.

    Parameters
    ----------
    coefficients : array_like, shape (n_knots, m)
        B-spline coefficients, one column per angle.

    Examples
    --------
    >>> import numpy as np
    >>> spline = PeriodicSpline(np.ones((8, 2)))
    >>> spline([0.0, 0.5]).round(12).tolist()
    [[1.0, 1.0], [1.0, 1.0]]
    """

    def __init__(self, coefficients: np.ndarray) -> None:
        c = np.asarray(coefficients, dtype=np.float64)
        if c.ndim == 1:
            c = c[:, None]
        if c.ndim != 2 or c.shape[0] < 4:
            raise InputError(f"coefficients must be (n_knots >= 4, m), got shape {c.shape}")
        self.coefficients = c

    @property
    def n_knots(self) -> int:
        """Number of knots (basis functions)."""
        return self.coefficients.shape[0]

    def __call__(self, x: np.ndarray, nu: int = 0) -> np.ndarray:
        """Values at phases ``x`` (any shape; taken modulo 1), shape ``x.shape + (m,)``.

        ``nu`` = 1 or 2 gives the derivatives with respect to the phase (per cycle).
        """
        x = np.asarray(x, dtype=np.float64)
        index, weight = periodic_basis(x.ravel(), self.n_knots, nu)
        values = np.einsum("nk,nkm->nm", weight, self.coefficients[index])
        return values.reshape(x.shape + (self.coefficients.shape[1],))


@dataclass(frozen=True)
class Alignment:
    """Result of :func:`align`.

    Attributes
    ----------
    offsets : ndarray of int, shape (n,)
        ``o(i)`` in frames, ``0 <= o(i) < p(i)``; ``o(0) = 0`` fixes the common phase.
        Frame ``t`` of sequence ``i`` has phase ``((t + o(i)) mod p(i)) / p(i)``.
    periods : ndarray of int, shape (n,)
        The periods used, frames.
    reference : PeriodicSpline
        The reference cycle ``r_a(phase)`` of every angle (radians).
    errors : ndarray, shape (n_iter + 1,)
        Sum of squared residuals (rad^2) after the first reference fit and after every
        iteration; non-increasing.
    n_iter : int
        Offset updates performed.
    converged : bool
        Whether the relative improvement fell below ``tol`` within ``max_iter``.
    names : tuple of str
        Angle names (m,).
    """

    offsets: np.ndarray
    periods: np.ndarray
    reference: PeriodicSpline
    errors: np.ndarray
    n_iter: int
    converged: bool
    names: tuple[str, ...]

    def phases(self, index: int, n_frames: int) -> np.ndarray:
        """Phase of every frame of one aligned sequence.

        Parameters
        ----------
        index : int
            The sequence, in the order given to :func:`align`.
        n_frames : int
            Its length T in frames.

        Returns
        -------
        ndarray, shape (n_frames,)
            ``((t + o) mod p) / p`` in [0, 1), cycles.
        """
        p = int(self.periods[index])
        return ((np.arange(n_frames) + int(self.offsets[index])) % p) / p


def check_sequence_list(seqs) -> None:
    """Refuse what is not a non-empty list (or tuple) of MotionSequence: one sequence, a
    generator (which has no length, and would be used up by the first stage), others."""
    if isinstance(seqs, MotionSequence) or not isinstance(seqs, Sequence) or len(seqs) == 0:
        hint = ("; pass list(...)" if not isinstance(seqs, (MotionSequence, Sequence))
                else "")
        raise InputError(f"seqs must be a non-empty list of MotionSequence, got "
                         f"{type(seqs).__name__}{hint}")
    for index, seq in enumerate(seqs):
        if not isinstance(seq, MotionSequence):
            raise InputError(f"seqs must be a list of MotionSequence; item {index} is a "
                             f"{type(seq).__name__}")


def check_observed(angles: np.ndarray, names: Sequence[str], where: str,
                   index: int | None = None) -> None:
    """Refuse a sequence without frames, or with a column that has no observed value.

    The one wording of this check for the period estimate, the alignment, the FPCA and
    :func:`~eigenwalk.learn.learn_prior`, which each had their own.

    Parameters
    ----------
    angles : ndarray
        The sequence's values (T, m), NaN where missing.
    names : sequence of str
        The m column names, as the message gives them.
    where : str
        What the message calls the sequence (its ``describe()``, or "sequence").
    index : int, optional
        Its position in the list passed in, added as "(item N of seqs)": several
        sequences without a name are all called "sequence".

    Raises
    ------
    InputError
        Naming the sequence, and the columns without an observed value.
    """
    if index is not None:
        where = f"{where} (item {index} of seqs)"
    if angles.shape[0] == 0:
        raise InputError(f"{where} has no frames: it holds no cycle to learn from")
    empty = np.flatnonzero(np.isnan(angles).all(axis=0))
    if empty.size:
        raise InputError(f"{where}: column(s) {[names[a] for a in empty]} have no "
                         f"observed value; select other columns or fill them first")


def check_sequences(seqs: Sequence[MotionSequence], periods
                    ) -> tuple[list[np.ndarray], np.ndarray]:
    """The angle arrays of ``seqs`` and their periods as integers, checked for the
    alignment and the FPCA: the same columns in every sequence, one whole period >= 2
    frames per sequence, at most its frame count.

    Raises
    ------
    InputError
        Naming the sequence or the periods at fault.
    """
    check_sequence_list(seqs)
    names = seqs[0].names
    for seq in seqs[1:]:
        if seq.names != names:
            raise InputError(f"{seq.describe()} has columns {seq.names[:4]}... but "
                             f"{seqs[0].describe()} has {names[:4]}...; select the same "
                             f"columns in every sequence")
    periods = np.asarray(periods)
    if periods.dtype.kind not in "iuf" or periods.shape != (len(seqs),) \
            or not np.all(np.isfinite(periods)) or np.any(periods != np.round(periods)) \
            or np.any(periods < 2):
        raise InputError(f"periods must be {len(seqs)} integers >= 2 (one per sequence), "
                         f"got {periods!r}")
    periods = periods.astype(np.int64)
    for seq, period in zip(seqs, periods):
        if period > seq.n_frames:
            raise InputError(f"{seq.describe()} has {seq.n_frames} frames, less than one "
                             f"cycle of its period {period}")
    for seq in seqs:
        check_observed(seq.angles, names, seq.describe())
    return [seq.angles for seq in seqs], periods


class _Folded:
    """The data of one sequence folded at its period: all that the objective depends on.

    Frame t has phase index ``(t mod p + o) mod p``, so for any offset the residual sums
    only need the per-phase sums ``values`` (p, m), counts ``counts`` (p, m) and the
    sum of squares ``total`` of the observed entries.
    """

    def __init__(self, z: np.ndarray, p: int) -> None:
        observed = ~np.isnan(z)
        filled = np.where(observed, z, 0.0)
        phase = np.arange(z.shape[0]) % p
        self.period = p
        self.values = np.zeros((p, z.shape[1]))
        self.counts = np.zeros((p, z.shape[1]))
        np.add.at(self.values, phase, filled)
        np.add.at(self.counts, phase, observed.astype(np.float64))
        self.total = float((filled ** 2).sum())
        # for the offset search: [values, counts] side by side
        self.stacked = np.concatenate([self.values, self.counts], axis=1)

    def shifted(self, offset: int) -> tuple[np.ndarray, np.ndarray]:
        """Per-phase sums and counts indexed by the aligned phase index (p, m) each."""
        return np.roll(self.values, offset, axis=0), np.roll(self.counts, offset, axis=0)


class _Design:
    """Spline basis at every sequence's phase grid j / p(i), stacked; fixed over iterations."""

    def __init__(self, periods: np.ndarray, n_knots: int) -> None:
        x = np.concatenate([np.arange(p) / p for p in periods])
        index, weight = periodic_basis(x, n_knots)
        n = x.size
        self.n_knots = n_knots
        self.basis = sp.csr_matrix((weight.ravel(), index.ravel(), np.arange(0, 4 * n + 1, 4)),
                                   shape=(n, n_knots))
        pair = (index[:, :, None] * n_knots + index[:, None, :]).reshape(n, 16)
        outer = (weight[:, :, None] * weight[:, None, :]).reshape(n, 16)
        # row j holds the outer product B(x_j)' B(x_j), flattened: the Gram matrix of an
        # angle is the count-weighted sum of these rows
        self.outer = sp.csr_matrix((outer.ravel(), pair.ravel(), np.arange(0, 16 * n + 1, 16)),
                                   shape=(n, n_knots * n_knots)).T.tocsr()

    def fit(self, values: np.ndarray, counts: np.ndarray) -> PeriodicSpline:
        """Least-squares coefficients per angle; minimum-norm where a knot has no data."""
        m = values.shape[1]
        gram = (self.outer @ counts).T.reshape(m, self.n_knots, self.n_knots)
        rhs = self.basis.T @ values
        coefficients = np.einsum("aij,ja->ia", np.linalg.pinv(gram, hermitian=True), rhs)
        return PeriodicSpline(coefficients)


def _stack(folded: list[_Folded], offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    parts = [f.shifted(int(o)) for f, o in zip(folded, offsets)]
    return (np.concatenate([v for v, _ in parts]), np.concatenate([c for _, c in parts]))


def _error(folded: list[_Folded], values: np.ndarray, counts: np.ndarray,
           grid: np.ndarray) -> float:
    total = sum(f.total for f in folded)
    return float(total - 2 * np.sum(values * grid) + np.sum(counts * grid ** 2))


def _offset_errors(folded: _Folded, grid: np.ndarray) -> np.ndarray:
    """Squared error (p,) of every offset o = 0..p-1 of one sequence against the reference.

    ``grid`` (p, m) is the reference at the phases j / p. With ``C[k, j]`` the cross
    products of the per-phase sums and counts with ``-2 r_j`` and ``r_j**2``, the error of
    offset o is ``total + sum_k C[k, (k + o) mod p]``.
    """
    p = folded.period
    cross = folded.stacked @ np.concatenate([-2.0 * grid, grid ** 2], axis=1).T
    # entry [k, o] of a view into [cross, cross] is cross[k, (k + o) mod p]: step one row
    # and one column at a time (no copy, no index arrays)
    doubled = np.concatenate([cross, cross], axis=1)
    wrapped = as_strided(doubled, shape=(p, p),
                         strides=(doubled.strides[0] + doubled.strides[1], doubled.strides[1]),
                         writeable=False)
    return folded.total + wrapped.sum(axis=0)


def _first_sequence_grid(folded: list[_Folded], design: "_Design",
                         starts: np.ndarray) -> np.ndarray:
    """The reference fitted to the first sequence alone, at every sequence's phase grid."""
    values, counts = _stack(folded, np.zeros(len(folded), dtype=np.int64))
    # only the first sequence's rows of the stacked phase sums count
    values[starts[1]:] = 0.0
    counts[starts[1]:] = 0.0
    return design.basis @ design.fit(values, counts).coefficients


def _improve_offsets(folded: list[_Folded], grid: np.ndarray, starts: np.ndarray,
                     offsets: np.ndarray) -> None:
    """Move every offset but the first (in place) to its least error against ``grid``."""
    for i in range(1, len(folded)):
        candidate = _offset_errors(folded[i], grid[starts[i]:starts[i + 1]])
        best = int(np.argmin(candidate))
        # move only on a clear gain: rounding must not swap equal offsets
        if candidate[best] < candidate[offsets[i]] - 1e-12 * max(folded[i].total, 1.0):
            offsets[i] = best


def align(seqs: Sequence[MotionSequence], periods: Sequence[int], n_knots: int = 20,
          tol: float = 1e-6, max_iter: int = 500) -> Alignment:
    """Align sequences to one periodic reference by alternating least squares.

    Start from the first sequence: fit the reference (a periodic cubic regression spline
    per angle with ``n_knots`` uniform knots on [0, 1)) to it alone and choose every other
    offset ``o(i)`` in ``0..p(i)-1`` minimising that sequence's squared error against it.
    Then alternate: refit the reference to all sequences, choose each offset again; stop
    when the relative improvement of the total error is below ``tol``. The first
    sequence's offset stays 0: it fixes the phase origin that the problem leaves free.

    The paper (and the design notes) start from all offsets 0 instead. That start fits the
    first reference to sequences that are out of phase with each other, a blur; the other
    sequences then settle on a consensus of their own, shifted from the first sequence,
    which whole-frame moves of one offset at a time cannot undo. On synthetic sets of six
    sequences with planted offsets (four random smooth angles, noise 0.01) it ended at
    twice the planted offsets' error or more in 20 of 20 sets, against 0 of 20 from the
    first sequence; on the 44 CMU training walks at 8295 against 8257 (squared radians),
    with every other walk 5-8 frames off the first.

    Parameters
    ----------
    seqs : list of MotionSequence
        Sequences with the same columns (angles in radians, NaN = missing).
    periods : sequence of int, length n
        Period of each sequence in frames (e.g. from :func:`estimate_period`).
    n_knots : int
        Knots of the periodic reference spline (>= 4); default 20.
    tol : float
        Relative improvement below which the iteration stops.
    max_iter : int
        Most offset updates (default 500; the CMU training walks take 3 from the first
        sequence's start, and took about 90 from all offsets 0, each iteration moving a
        few offsets by a frame or two).

    Returns
    -------
    Alignment
        Offsets (frames), the reference spline, and the error of every iteration.

    Raises
    ------
    InputError
        Different columns, a period that is not an integer >= 2, an angle with no
        observation, or bad ``n_knots``/``tol``/``max_iter``.

    Warns
    -----
    UserWarning
        When ``max_iter`` updates did not bring the improvement below ``tol``
        (``Alignment.converged`` is False).
    """
    data, periods = check_sequences(seqs, periods)
    if whole(n_knots) is None or n_knots < 4:
        raise InputError(f"n_knots must be an integer >= 4, got {n_knots!r}")
    if not positive(tol):
        raise InputError(f"tol must be a number > 0, got {tol!r}")
    if whole(max_iter) is None or max_iter < 1:
        raise InputError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    n_knots = int(n_knots)
    folded = [_Folded(z, int(p)) for z, p in zip(data, periods)]
    design = _Design(periods, n_knots)
    starts = np.concatenate([[0], np.cumsum(periods)])

    def refit(trial: np.ndarray) -> tuple[PeriodicSpline, np.ndarray, float]:
        values, counts = _stack(folded, trial)
        fitted = design.fit(values, counts)
        at_grid = design.basis @ fitted.coefficients      # the spline at every j / p(i)
        return fitted, at_grid, _error(folded, values, counts, at_grid)

    offsets = np.zeros(len(data), dtype=np.int64)
    _improve_offsets(folded, _first_sequence_grid(folded, design, starts), starts, offsets)
    reference, grid, error = refit(offsets)
    errors = [error]
    converged = False
    n_iter = 0
    while n_iter < max_iter:
        n_iter += 1
        _improve_offsets(folded, grid, starts, offsets)
        reference, grid, error = refit(offsets)
        errors.append(error)
        previous, current = errors[-2], errors[-1]
        if previous <= 0 or (previous - current) <= tol * previous:
            converged = True
            break
    if not converged:
        warn_not_converged("alignment", max_iter, "offset updates", errors, tol)
    return Alignment(offsets=offsets, periods=periods, reference=reference,
                     errors=np.asarray(errors), n_iter=n_iter, converged=converged,
                     names=seqs[0].names)
