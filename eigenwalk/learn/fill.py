"""Gap filling of motion capture from the functional PCA of its own cycles."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..errors import InputError
from ..motion import MotionSequence
from .pipeline import LearnedModel, fit_model

__all__ = ["fill_missing", "reconstruct"]

_BLENDS = ("linear", "none")


def reconstruct(model: LearnedModel, index: int) -> np.ndarray:
    """The FPCA reconstruction of sequence ``index`` at its own frames, shape (T_i, m).

    Frame ``t`` lies in cycle ``k = (t + o) // p`` at phase ``u = ((t + o) mod p) / p``;
    the value is that cycle's rank-q fit (mean plus scores times eigencurves) at phase
    ``u``, interpolated linearly between the ``n_samples`` phase samples (periodically,
    past the last sample back to the first). A cycle not in the design matrix (no
    observation at all, or fewer than ``min_observed`` of its entries) uses the mean
    scores of the sequence's other cycles; a sequence none of whose cycles is in it (which
    :meth:`FunctionalPCA.fit` warns of) is NaN.

    Parameters
    ----------
    model : LearnedModel
        From :func:`~eigenwalk.learn.fit_model`.
    index : int
        The sequence, in the order given to :func:`~eigenwalk.learn.fit_model`.

    Returns
    -------
    ndarray, shape (T_i, m)
        Reconstructed angles (radians) of every frame, in ``model.columns`` order, on
        the branch the model was learned on (``model.sequences``; subtract
        ``model.shift(index)`` for the sequence's own).
    """
    fpca = model.fpca
    seq = model.sequences[index]
    p, o = int(fpca.periods_[index]), int(fpca.offsets_[index])
    n_t = fpca.mean_.shape[0]
    rows = np.flatnonzero(fpca.cycles_[:, 0] == index)
    cycle_of_row = fpca.cycles_[rows, 1]
    shifted = np.arange(seq.n_frames) + o
    cycle = shifted // p
    position = (shifted % p) / p * n_t
    n_k = int(fpca.n_cycles_[index])
    scores = np.empty((n_k, fpca.scores_.shape[1]))
    scores[:] = fpca.scores_[rows].mean(axis=0)
    scores[cycle_of_row] = fpca.scores_[rows]
    curves = fpca.inverse_transform(scores)                   # (K, T, m)
    low = np.floor(position).astype(np.int64)
    frac = (position - low)[:, None]
    high = (low + 1) % n_t
    return (1 - frac) * curves[cycle, low] + frac * curves[cycle, high]


def _blend(values: np.ndarray, fit: np.ndarray) -> np.ndarray:
    """Fill NaN runs of each column with ``fit`` plus the residual interpolated across the run.

    The residual (observed - fit) at the last observed frame before a gap and the first
    after it is interpolated linearly over the gap, so the filled curve joins the
    observations continuously; a gap at either end of the sequence carries the one
    residual it has as a constant; a column with no observation gets the fit alone.
    """
    out = values.copy()
    frames = np.arange(values.shape[0])
    for a in range(values.shape[1]):
        seen = ~np.isnan(values[:, a])
        if seen.all():
            continue
        if not seen.any():
            out[:, a] = fit[:, a]
            continue
        residual = values[seen, a] - fit[seen, a]
        # np.interp holds the end values constant outside the observed range
        out[~seen, a] = fit[~seen, a] + np.interp(frames[~seen], frames[seen], residual)
    return out


def fill_missing(seqs: Sequence[MotionSequence], n_components: int = 5,
                 periods: Iterable[int] | None = None, *,
                 columns: Sequence[str] | None = None, blend: str = "linear",
                 n_samples: int = 100, n_fourier: int = 20, n_knots: int = 20,
                 tol: float = 1e-6, quiet: bool | None = None,
                 max_iter: int | None = None) -> list[MotionSequence]:
    """Fill the missing entries of cyclic motion sequences from their functional PCA.

    Runs period estimation, alignment and :class:`~eigenwalk.learn.FunctionalPCA` on all
    of ``seqs`` together and fills each missing entry from the rank-q reconstruction of
    its cycle, mapped back from the reference phase to the sequence's own frames (see
    :func:`reconstruct`). Observed entries are returned unchanged.

    Parameters
    ----------
    seqs : list of MotionSequence
        Sequences of one cyclic motion (radians, NaN = missing); more sequences give a
        better model.
    n_components, periods, columns, n_samples, n_fourier, n_knots, tol, quiet, max_iter
        As for :func:`~eigenwalk.learn_prior`.
    blend : {"linear", "none"}
        "linear" (default): add to the reconstruction the residual (observed minus
        reconstruction) at the two ends of each gap, interpolated linearly across it, so
        that a filled run joins its observed neighbours without a jump; at the ends of a
        sequence the single neighbouring residual is held constant. "none": the
        reconstruction alone.

    Returns
    -------
    list of MotionSequence
        One per input, same columns and metadata. The modelled ``columns`` have no NaN
        left; other columns (by default the root and any non-body angles) are returned
        as they were, NaN included.

    Raises
    ------
    InputError
        As :func:`~eigenwalk.learn_prior`; a modelled column with no observed value in a
        sequence; an unknown ``blend``.
    """
    if blend not in _BLENDS:
        raise InputError(f"blend must be one of {_BLENDS}, got {blend!r}")
    model = fit_model(seqs, n_components, periods, columns=columns, n_samples=n_samples,
                      n_fourier=n_fourier, n_knots=n_knots, tol=tol, quiet=quiet,
                      max_iter=max_iter)
    filled = []
    for i, seq in enumerate(seqs):
        # the input's own values, and the fit moved back onto their branch (the model
        # may have learned this sequence shifted by whole turns)
        values = seq.select(model.columns).angles
        fit = reconstruct(model, i) - model.shift(i)
        if blend == "linear":
            new = _blend(values, fit)
        else:
            new = np.where(np.isnan(values), fit, values)
        angles = np.array(seq.angles)
        angles[:, [seq.index(c) for c in model.columns]] = new
        filled.append(seq.with_angles(angles))
    return filled
