"""Readers and writers of motion data; every reader returns a :class:`~eigenwalk.MotionSequence`.

On disk angles are usually degrees and lengths file units; in memory they are radians and
metres, converted in :mod:`eigenwalk.io._units` only.

- :func:`read_asf` / :func:`read_amc`: CMU (Acclaim) skeletons and motions;
  :func:`read_cmu_walks` reads a CMU folder; :data:`CMU_BODY_ANGLES` names the paper's
  19 joint angles.
"""

from __future__ import annotations

from .amc import CMU_FPS, read_amc
from .asf import Bone, Skeleton, read_asf
from .cmu import CMU_BODY_ANGLES, CMU_ROOT_COLUMNS, read_cmu_walks

__all__ = [
    "Bone",
    "Skeleton",
    "read_asf",
    "read_amc",
    "read_cmu_walks",
    "CMU_BODY_ANGLES",
    "CMU_ROOT_COLUMNS",
    "CMU_FPS",
]
