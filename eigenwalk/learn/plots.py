"""Figures of a learned model, after the paper's Figures 2 and 4, plus the eigencurves.

Drawn with matplotlib's object interface on an Agg canvas (no pyplot state, no display).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .pipeline import LearnedModel

if TYPE_CHECKING:
    from ..prior import CyclicPrior

__all__ = ["plot_snr", "plot_alignment", "plot_components", "plot_explained_variance",
           "write_plots"]

#: Angles shown in the SNR and alignment figures (the paper's Figure 2 set, CMU names).
FIGURE_ANGLES = ("lhumerus.rx", "lhumerus.ry", "lhumerus.rz", "lradius.rx", "lfemur.rx",
                 "lfemur.ry", "lfemur.rz", "ltibia.rx")
#: Angles shown per component in the eigencurve figure (the large sagittal ones).
COMPONENT_ANGLES = ("lfemur.rx", "ltibia.rx", "lhumerus.rx", "lradius.rx")


def _figure(width: float, height: float, left: float = 0.2):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # fixed margins: constrained layout costs seconds on a grid of small axes
    figure = Figure(figsize=(width, height))
    figure.subplots_adjust(left=left, right=0.98, bottom=0.08, top=0.93, hspace=0.25,
                           wspace=0.3)
    FigureCanvasAgg(figure)
    return figure


def _shown(model: LearnedModel, limit: int = 8) -> list[int]:
    wanted = [model.columns.index(n) for n in FIGURE_ANGLES if n in model.columns]
    return wanted or list(range(min(limit, len(model.columns))))


def plot_snr(model: LearnedModel, path: str | os.PathLike, index: int = 0) -> Path:
    """Figure 2: per-angle SNR curves of sequence ``index`` and their sum, vs period.

    Parameters
    ----------
    model : LearnedModel
        From :func:`~eigenwalk.learn.fit_model`; its period estimates are drawn.
    path : str or path-like
        PNG file to write.
    index : int
        The sequence whose curves are drawn (default the first).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    estimate = model.estimates[index]
    angles = _shown(model)
    figure = _figure(7, 1.2 * (len(angles) + 1))
    axes = figure.subplots(len(angles) + 1, 1, sharex=True)
    for ax, a in zip(axes, angles):
        ax.plot(estimate.periods, estimate.snr_per_angle[:, a], lw=1)
        ax.set_ylabel(model.columns[a], rotation=0, ha="right", fontsize=8)
    axes[-1].plot(estimate.periods, estimate.snr, color="k", lw=1.5)
    axes[-1].axvline(estimate.period, color="r", lw=1)
    axes[-1].set_ylabel("sum", rotation=0, ha="right", fontsize=8)
    axes[-1].set_xlabel("candidate period (frames)")
    seq = model.sequences[index]
    name = f"{seq.subject}_{seq.trial}" if seq.subject and seq.trial else seq.describe()
    figure.suptitle(f"signal-to-noise ratio, {name}: period {estimate.period} "
                    f"frames (SNR {estimate.peak:.4g})", fontsize=9)
    figure.savefig(path, dpi=100)
    return Path(path)


def plot_alignment(model: LearnedModel, path: str | os.PathLike, n_cycles: int = 3) -> Path:
    """Figure 4: every aligned sequence (blue) over ``n_cycles`` with the reference (red).

    Parameters
    ----------
    model : LearnedModel
        Its sequences (radians) and alignment are drawn against the aligned phase.
    path : str or path-like
        Where the PNG goes.
    n_cycles : int
        Aligned cycles shown (phase 0 to ``n_cycles``).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    alignment = model.alignment
    angles = _shown(model)
    figure = _figure(7, 1.2 * len(angles))
    axes = np.atleast_1d(figure.subplots(len(angles), 1, sharex=True))
    for i, seq in enumerate(model.sequences):
        # unwrapped phase (cycles) of each frame: (t + o) / p
        phase = (np.arange(seq.n_frames) + alignment.offsets[i]) / alignment.periods[i]
        inside = phase < n_cycles
        for ax, a in zip(axes, angles):
            ax.plot(phase[inside], seq.angles[inside, a], color="tab:blue", lw=0.5,
                    alpha=0.5)
    x = np.linspace(0, n_cycles, 300 * n_cycles)
    reference = alignment.reference(x % 1.0)
    for ax, a in zip(axes, angles):
        ax.plot(x, reference[:, a], color="tab:red", lw=1.5)
        ax.set_ylabel(model.columns[a], rotation=0, ha="right", fontsize=8)
    axes[-1].set_xlabel("aligned phase (cycles)")
    figure.suptitle(f"{len(model.sequences)} aligned sequences and the periodic reference "
                    f"(final error {alignment.errors[-1]:.4g} rad², "
                    f"{alignment.n_iter} iterations)", fontsize=9)
    figure.savefig(path, dpi=100)
    return Path(path)


def plot_components(prior: CyclicPrior, path: str | os.PathLike,
                    angles: tuple[str, ...] | None = None) -> Path:
    """Mean cycle with mean +- 2 sd of each eigencurve (one column per component).

    Parameters
    ----------
    prior : CyclicPrior
        The learned prior (angles drawn in degrees).
    path : str or path-like
        Target image file (PNG).
    angles : tuple of str, optional
        Angles drawn (rows); default the hip, knee, shoulder and elbow flexions.

    Returns
    -------
    pathlib.Path
        ``path``, a PNG file.
    """
    names = list(prior.names)
    shown = [names.index(n) for n in (angles or COMPONENT_ANGLES) if n in names] or \
        list(range(min(4, len(names))))
    q = prior.components.shape[0]
    figure = _figure(2.4 * q, 1.5 * len(shown) + 0.6, left=0.08)
    axes = np.asarray(figure.subplots(len(shown), q, sharex=True, squeeze=False))
    phase = np.arange(prior.mean.shape[0]) / prior.mean.shape[0]
    for k in range(q):
        spread = 2 * prior.coef_std[k] * prior.components[k]
        for row, a in enumerate(shown):
            ax = axes[row, k]
            ax.plot(phase, np.degrees(prior.mean[:, a]), color="k", lw=1)
            ax.plot(phase, np.degrees(prior.mean[:, a] + spread[:, a]), color="tab:red", lw=0.8)
            ax.plot(phase, np.degrees(prior.mean[:, a] - spread[:, a]), color="tab:blue",
                    lw=0.8)
            ax.tick_params(labelsize=6)
            if k == 0:
                ax.set_ylabel(f"{names[a]}\n(deg)", fontsize=7)
        axes[0, k].set_title(f"component {k + 1}\nmean +- 2 sd", fontsize=8)
        axes[-1, k].set_xlabel("phase (cycles)")
    figure.savefig(path, dpi=100)
    return Path(path)


def plot_explained_variance(model: LearnedModel, path: str | os.PathLike) -> Path:
    """Bar chart of the explained variance ratio of each component and its running sum.

    Parameters
    ----------
    model : LearnedModel
        From :func:`~eigenwalk.learn.fit_model`.
    path : str or path-like
        Target image file (PNG).

    Returns
    -------
    pathlib.Path
        ``path``, a PNG file.
    """
    ratio = model.fpca.explained_variance_ratio_
    figure = _figure(5, 3, left=0.14)
    ax = figure.subplots()
    k = np.arange(1, len(ratio) + 1)
    ax.bar(k, ratio, color="tab:blue", label="component")
    ax.plot(k, np.cumsum(ratio), "o-", color="k", label="cumulative")
    ax.set_xlabel("component")
    ax.set_ylabel("explained variance ratio")
    ax.set_ylim(0, 1)
    ax.set_xticks(k)
    ax.legend(fontsize=8)
    figure.savefig(path, dpi=100)
    return Path(path)


def write_plots(model: LearnedModel, prior: CyclicPrior,
                folder: str | os.PathLike) -> list[Path]:
    """All four figures as PNG files in ``folder`` (created).

    Parameters
    ----------
    model : LearnedModel
        From :func:`~eigenwalk.learn.fit_model`.
    prior : CyclicPrior
        The prior built from ``model``.
    folder : str or path-like
        Output folder, created if absent.

    Returns
    -------
    list of pathlib.Path
        ``snr.png``, ``alignment.png``, ``components.png``, ``explained_variance.png``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [plot_snr(model, folder / "snr.png"),
            plot_alignment(model, folder / "alignment.png"),
            plot_components(prior, folder / "components.png"),
            plot_explained_variance(model, folder / "explained_variance.png")]
