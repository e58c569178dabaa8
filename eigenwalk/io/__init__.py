"""Readers and writers of motion data; every reader returns a :class:`~eigenwalk.MotionSequence`.

On disk angles are usually degrees and lengths file units; in memory they are radians and
metres, converted in :mod:`eigenwalk.io._units` only.

- :func:`read_asf` / :func:`read_amc`: CMU (Acclaim) skeletons and motions;
  :func:`read_cmu_walks` reads a CMU folder; :data:`CMU_BODY_ANGLES` names the paper's
  19 joint angles.
- :func:`read_bvh`: BVH files (the cgspeed CMU conversion's added T-pose frame is
  dropped by default).
- :func:`read_csv` / :func:`write_csv` and :func:`load_npz` / :func:`save_npz`: the
  project's own exact round-trip formats.
- :func:`read_motion`: any of these by file extension.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from .._numbers import frame_rate, same_rate
from ..errors import ParseError
from ..motion import MotionSequence
from .amc import CMU_FPS, read_amc
from .asf import Bone, Skeleton, read_asf
from .bvh import CMU_LENGTH_SCALE, read_bvh
from .cmu import CMU_BODY_ANGLES, CMU_ROOT_COLUMNS, read_cmu_walks
from .npz import load_npz, save_npz
from .table import read_csv, write_csv

__all__ = [
    "Bone",
    "Skeleton",
    "read_asf",
    "read_amc",
    "read_cmu_walks",
    "read_bvh",
    "read_csv",
    "write_csv",
    "load_npz",
    "save_npz",
    "read_motion",
    "CMU_BODY_ANGLES",
    "CMU_ROOT_COLUMNS",
    "CMU_FPS",
    "CMU_LENGTH_SCALE",
]


def read_motion(path: str | os.PathLike, *, missing_value: float | None = None,
                label: str | None = None, fps: float | None = None) -> MotionSequence:
    """Read one motion file, choosing the reader by extension.

    Parameters
    ----------
    path : str or path-like
        ``.amc`` (its ``SS.asf`` beside it), ``.bvh``, ``.csv`` or ``.npz``.
    missing_value : float, optional
        For AMC only (see :func:`read_amc`: a finite number, or None); given for another
        format it is an error, since those write missing values as NaN already.
    label : str, optional
        Motion class recorded on the sequence (kept from the file when None).
    fps : float, optional
        For AMC, which states no frame rate (default :data:`CMU_FPS`, 120), and for a CSV
        file without the metadata line (see :func:`read_csv`; one with it must agree).
        BVH and NPZ files state theirs, which it must agree with (as ``learn --fps``).

    Returns
    -------
    MotionSequence
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if missing_value is not None and suffix != ".amc":
        raise ParseError(f"missing_value applies to AMC files only, not {suffix}", path)
    if suffix in (".bvh", ".npz"):
        seq = read_bvh(path, label=label) if suffix == ".bvh" else load_npz(path)
        if fps is not None and not same_rate(seq.fps, frame_rate(fps)):
            raise ParseError(f"fps {fps!r} disagrees with the {seq.fps:g} frames/s the "
                             f"{suffix} file states (leave fps out to read it at its own)",
                             path)
        if suffix == ".npz" and label is not None:
            seq = dataclasses.replace(seq, label=label)
        return seq
    if suffix == ".amc":
        return read_amc(path, missing_value=missing_value, label=label,
                        **({} if fps is None else {"fps": fps}))
    if suffix == ".csv":
        return read_csv(path, fps=fps, label=label)
    raise ParseError(f"unknown motion file type {suffix!r} (expected .amc, .bvh, .csv or "
                     ".npz)", path)
