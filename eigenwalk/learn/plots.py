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
COMPONENT_ANGLES = ("lhumerus.rx", "lradius.rx", "lfemur.rx", "ltibia.rx")


def _figure(width: float, height: float, left: float = 0.2, top: float = 0.6,
            bottom: float = 0.55):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    # fixed margins: constrained layout costs seconds on a grid of small axes; top and
    # bottom in inches, so that titles and axis labels fit a short figure as a tall one
    figure = Figure(figsize=(width, height))
    figure.subplots_adjust(left=left, right=0.98, bottom=bottom / height,
                           top=1 - top / height, hspace=0.25, wspace=0.3)
    FigureCanvasAgg(figure)
    return figure


def _shown(model: LearnedModel, limit: int = 8) -> list[int]:
    # in the model's column order, the order of every learning figure
    wanted = sorted(model.columns.index(n) for n in FIGURE_ANGLES if n in model.columns)
    return wanted or list(range(min(limit, len(model.columns))))


def _of(shown: int, total: int) -> str:
    return f"all {total} angles" if shown == total else f"{shown} of {total} angles"


def plot_snr(model: LearnedModel, path: str | os.PathLike, index: int = 0) -> Path:
    """Figure 2: per-angle SNR curves of sequence ``index`` and their sum, vs period.

    A last panel draws every sequence's summed curve over its own maximum, the spread
    of the periods.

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
    n_angles, n_seqs = len(model.columns), len(model.sequences)
    figure = _figure(7, 1.2 * (len(angles) + 2) + 1.6, top=0.8)
    # the last panel has its own period axis (longer sequences have longer candidates),
    # a gap row apart for the tick labels of the axis above it
    n = len(angles) + 1
    grid = figure.add_gridspec(n + 2, 1, height_ratios=[1] * n + [0.3, 1])
    axes = [figure.add_subplot(grid[0])]
    axes += [figure.add_subplot(grid[i], sharex=axes[0]) for i in range(1, n)]
    axes.append(figure.add_subplot(grid[n + 1]))
    for ax in axes[:n - 1]:
        ax.tick_params(labelbottom=False)
    for ax, a in zip(axes, angles):
        ax.plot(estimate.periods, estimate.snr_per_angle[:, a], lw=1)
        ax.set_ylabel(model.columns[a], rotation=0, ha="right", fontsize=8)
    total, every = axes[-2], axes[-1]
    total.plot(estimate.periods, estimate.snr, color="k", lw=1.5, label="sum")
    total.axvline(estimate.period, color="r", lw=1,
                  label=f"estimated period, {estimate.period} frames")
    total.set_ylabel(f"sum of all\n{n_angles} angles", rotation=0, ha="right", fontsize=8)
    total.legend(fontsize=7, loc="upper left")
    total.set_xlabel("period (frames)")
    # every sequence's sum over its own maximum: how the periods of the training set
    # spread, on one scale whatever the sequences' SNR
    for other in model.estimates:
        every.plot(other.periods, other.snr / other.snr.max(), color="0.6", lw=0.5)
    every.plot(estimate.periods, estimate.snr / estimate.snr.max(), color="k", lw=1.5)
    every.set_ylabel(f"sum / its max,\nall {n_seqs} sequences\n(black: this one)",
                     rotation=0, ha="right", fontsize=8)
    every.set_xlabel("period (frames)")
    figure.supylabel("SNR (signal / noise variance)", fontsize=9)
    seq = model.sequences[index]
    name = f"{seq.subject}_{seq.trial}" if seq.subject and seq.trial else seq.describe()
    figure.suptitle(f"signal-to-noise ratio of sequence {index + 1} of {n_seqs} ({name}), "
                    f"{_of(len(angles), n_angles)} shown\nestimated period "
                    f"{estimate.period} frames (summed SNR {estimate.peak:.4g})", fontsize=9)
    figure.savefig(path, dpi=100)
    return Path(path)


def plot_alignment(model: LearnedModel, path: str | os.PathLike, n_cycles: int = 3) -> Path:
    """Figure 4: every aligned sequence (blue) over ``n_cycles`` with the reference (red).

    Parameters
    ----------
    model : LearnedModel
        Its sequences and alignment are drawn, in degrees, against the aligned phase.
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
    figure = _figure(7, 1.2 * len(angles) + 1.2, top=0.8)
    axes = np.atleast_1d(figure.subplots(len(angles), 1, sharex=True))
    for i, seq in enumerate(model.sequences):
        # unwrapped phase (cycles) of each frame: (t + o) / p
        phase = (np.arange(seq.n_frames) + alignment.offsets[i]) / alignment.periods[i]
        inside = phase < n_cycles
        for ax, a in zip(axes, angles):
            ax.plot(phase[inside], np.degrees(seq.angles[inside, a]), color="tab:blue",
                    lw=0.5, alpha=0.5, label="aligned sequences" if i == 0 else None)
    x = np.linspace(0, n_cycles, 300 * n_cycles)
    reference = np.degrees(alignment.reference(x % 1.0))
    for ax, a in zip(axes, angles):
        ax.plot(x, reference[:, a], color="tab:red", lw=1.5, label="periodic reference")
        ax.set_ylabel(model.columns[a], rotation=0, ha="right", fontsize=8)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[-1].set_xlabel("aligned phase (cycles)")
    figure.supylabel("angle (degrees)", fontsize=9)
    figure.suptitle(f"{len(model.sequences)} aligned sequences and the periodic reference, "
                    f"{_of(len(angles), len(model.columns))} shown\n(final sum of squared "
                    f"residuals {alignment.errors[-1]:.4g} rad², {alignment.n_iter} "
                    f"iterations)", fontsize=9)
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
        Angles drawn (rows, in the prior's column order); default the shoulder, elbow,
        hip and knee flexions.

    Returns
    -------
    pathlib.Path
        ``path``, a PNG file.
    """
    names = list(prior.names)
    shown = sorted(names.index(n) for n in (angles or COMPONENT_ANGLES) if n in names) or \
        list(range(min(4, len(names))))
    q = prior.components.shape[0]
    height = 1.5 * len(shown) + 1.5
    figure = _figure(2.4 * q, height, left=0.08, top=1.0)
    axes = np.asarray(figure.subplots(len(shown), q, sharex=True, squeeze=False))
    phase = np.arange(prior.mean.shape[0]) / prior.mean.shape[0]
    for k in range(q):
        spread = 2 * prior.coef_std[k] * prior.components[k]
        for row, a in enumerate(shown):
            ax = axes[row, k]
            ax.plot(phase, np.degrees(prior.mean[:, a]), color="k", lw=1, label="mean")
            ax.plot(phase, np.degrees(prior.mean[:, a] + spread[:, a]), color="tab:red",
                    lw=0.8, label="mean + 2 sd of the component")
            ax.plot(phase, np.degrees(prior.mean[:, a] - spread[:, a]), color="tab:blue",
                    lw=0.8, label="mean - 2 sd of the component")
            ax.tick_params(labelsize=6)
            if k == 0:
                ax.set_ylabel(f"{names[a]}\n(degrees)", fontsize=7)
        axes[0, k].set_title(f"component {k + 1}", fontsize=8)
        axes[-1, k].set_xlabel("phase (cycles)")
    figure.legend(*axes[0, 0].get_legend_handles_labels(), loc="upper left", ncol=3,
                  fontsize=8, frameon=False, bbox_to_anchor=(0.02, 1 - 0.3 / height))
    figure.suptitle(f"mean cycle and mean +- 2 sd of each of the {q} components, "
                    f"{_of(len(shown), len(names))} shown (degrees)", fontsize=9, x=0.02,
                    ha="left")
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
    figure = _figure(5, 3, left=0.14, top=0.4)
    ax = figure.subplots()
    k = np.arange(1, len(ratio) + 1)
    ax.bar(k, ratio, color="tab:blue", label="component")
    ax.plot(k, np.cumsum(ratio), "o-", color="k", label="cumulative")
    ax.set_xlabel("principal component")
    ax.set_ylabel("explained variance ratio")
    ax.set_title(f"variance of the cycles explained by the {len(ratio)} components",
                 fontsize=9)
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
