"""Make the figures of the docs and the README from the code: ``python docs/make_figures.py``.

Writes small PNGs (each well under 200 kB) to ``docs/_static/`` (or ``--out DIR``):

``snr_curves.png``
    The summed signal-to-noise ratio of a few walks against the candidate period, with
    each estimate marked (as the paper's Figure 2).
``aligned.png``
    One joint angle of every walk against its aligned phase, with the periodic reference
    spline (as Figure 4).
``mean_cycle.png``
    The mean walking cycle of four joint angles with +-2 standard deviations of the first
    two eigencurves (as Figure 5; the README's figure).
``explained_variance.png``
    The fraction of variance each eigencurve explains.

The walks are the CMU training subjects when the CMU data is found
(:func:`eigenwalk.datasets.find_cmu`), else the embedded synthetic walks; ``--small``
uses a few synthetic walks only (what the tests run).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from eigenwalk.datasets import CMU_TRAINING_SUBJECTS, find_cmu, synthetic_walks  # noqa: E402
from eigenwalk.io import CMU_BODY_ANGLES, read_cmu_walks  # noqa: E402
from eigenwalk.learn import FunctionalPCA, align, estimate_period  # noqa: E402

__all__ = ["load_walks", "make_figures", "main"]

#: The angles of the mean-cycle figure: hip and knee flexion, shoulder and elbow.
SHOWN = ("lfemur.rx", "ltibia.rx", "lhumerus.rx", "lradius.rx")
DPI = 80


def load_walks(small: bool = False) -> tuple[list, str]:
    """The walks to learn from and a description of them.

    Parameters
    ----------
    small : bool
        Use six synthetic walks whatever data is present.

    Returns
    -------
    walks : list of MotionSequence
        The 19 body angles of each walk, radians.
    source : str
        Where they come from, for the figure titles.
    """
    folder = None if small else find_cmu()
    if folder is not None:
        walks = read_cmu_walks(folder, subjects=CMU_TRAINING_SUBJECTS, quiet=True)
        return walks, f"CMU walks, {len(walks)} trials of the training subjects"
    walks = synthetic_walks(3 if small else 6, 2 if small else 4, rng=0, include_root=False)
    return walks, f"{len(walks)} synthetic walks"


def _degrees(values: np.ndarray) -> np.ndarray:
    return np.degrees(values)


def make_figures(out: Path, small: bool = False) -> list[Path]:
    """Learn from the walks stage by stage and save the figures.

    Parameters
    ----------
    out : pathlib.Path
        Folder for the PNG files (created if needed).
    small : bool
        As for :func:`load_walks`.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    out.mkdir(parents=True, exist_ok=True)
    walks, source = load_walks(small)
    estimates = [estimate_period(w) for w in walks]
    periods = [e.period for e in estimates]
    alignment = align(walks, periods)
    # A few synthetic subjects vary in few ways: more components would fit noise.
    fpca = FunctionalPCA(n_components=3 if small else 5).fit(walks, periods,
                                                             alignment.offsets)
    written = []

    # Figure 2: SNR against candidate period for a few walks.
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for estimate, walk in list(zip(estimates, walks))[:4]:
        line, = ax.plot(estimate.periods, estimate.snr, lw=1.2,
                        label=f"{walk.subject}_{walk.trial}: {estimate.period} frames")
        ax.axvline(estimate.period, color=line.get_color(), ls=":", lw=1)
    ax.set_xlabel("candidate period (frames at 120 fps)")
    ax.set_ylabel("summed signal / noise")
    ax.set_title("Period estimation", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "snr_curves.png")
    fig.savefig(written[-1], dpi=DPI)
    plt.close(fig)

    # Figure 4: one angle of every walk against its aligned phase.
    column = CMU_BODY_ANGLES.index("lfemur.rx")
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for index, walk in enumerate(walks):
        phase = alignment.phases(index, walk.n_frames)
        ax.plot(phase, _degrees(walk.angles[:, column]), ".", ms=1, alpha=0.4)
    grid = np.linspace(0, 1, 200)
    ax.plot(grid, _degrees(alignment.reference(grid)[:, column]), "k-", lw=2,
            label="reference spline")
    ax.set_xlabel("aligned phase (cycles)")
    ax.set_ylabel("lfemur.rx (degrees)")
    ax.set_title(f"Alignment of {len(walks)} walks", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "aligned.png")
    fig.savefig(written[-1], dpi=DPI)
    plt.close(fig)

    # Figure 5: the mean cycle with +-2 sd along the first two eigencurves.
    scale = fpca.scores_.std(axis=0)
    phase = np.arange(fpca.n_samples) / fpca.n_samples
    fig, axes = plt.subplots(2, 2, figsize=(7, 4.5), sharex=True)
    for ax, name in zip(axes.ravel(), SHOWN):
        a = fpca.names_.index(name)
        ax.plot(phase, _degrees(fpca.mean_[:, a]), "k-", lw=2, label="mean")
        for k, colour in zip(range(2), ("tab:blue", "tab:red")):
            delta = 2 * scale[k] * fpca.components_[k, :, a]
            ax.fill_between(phase, _degrees(fpca.mean_[:, a] - delta),
                            _degrees(fpca.mean_[:, a] + delta), color=colour, alpha=0.25,
                            label=f"mean +- 2 sd of component {k + 1}")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("degrees", fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("phase (cycles)")
    axes[0, 0].legend(fontsize=6, loc="best")
    fig.suptitle(f"Mean walking cycle and eigencurves ({source})", fontsize=10)
    fig.tight_layout()
    written.append(out / "mean_cycle.png")
    fig.savefig(written[-1], dpi=DPI)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4, 2.6))
    ratio = fpca.explained_variance_ratio_
    ax.bar(np.arange(1, ratio.size + 1), ratio, color="tab:gray")
    ax.plot(np.arange(1, ratio.size + 1), np.cumsum(ratio), "k.-", label="cumulative")
    ax.set_xlabel("component")
    ax.set_ylabel("explained variance")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7)
    fig.tight_layout()
    written.append(out / "explained_variance.png")
    fig.savefig(written[-1], dpi=DPI)
    plt.close(fig)
    return written


def main(argv: list[str] | None = None) -> int:
    """Command line of the script; returns the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "_static",
                        help="folder for the PNG files (default: docs/_static)")
    parser.add_argument("--small", action="store_true",
                        help="a few synthetic walks only, for a quick check")
    args = parser.parse_args(argv)
    for path in make_figures(args.out, small=args.small):
        print(f"{path} ({path.stat().st_size / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
