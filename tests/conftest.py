"""Shared fixtures: where the real data lies, and skipping cleanly when it is absent."""

from __future__ import annotations

import os

# A multi-threaded BLAS on this 2-core machine (and on CI) slows the small matrix
# products of learning 10-15 fold when the cores are shared; tests run single-threaded.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("EIGENWALK_SHARED", REPO.parent / "shared"))
CMU = SHARED / "data" / "mocap" / "cmu"
CMU_BVH = SHARED / "data" / "mocap" / "cmu_bvh"
BACKGROUNDS = SHARED / "data" / "backgrounds"

from eigenwalk.datasets import CMU_EVALUATION_SUBJECTS as EVALUATION_SUBJECTS  # noqa: E402
from eigenwalk.datasets import CMU_TRAINING_SUBJECTS as TRAINING_SUBJECTS  # noqa: E402


@pytest.fixture(scope="session")
def cmu_dir() -> Path:
    """The CMU ASF/AMC folder; the test is skipped when the shared data is absent."""
    if not CMU.is_dir():
        pytest.skip(f"CMU data not found at {CMU}")
    return CMU


@pytest.fixture(scope="session")
def cmu_bvh_dir() -> Path:
    if not CMU_BVH.is_dir():
        pytest.skip(f"CMU BVH data not found at {CMU_BVH}")
    return CMU_BVH


@pytest.fixture(scope="session")
def backgrounds_dir() -> Path:
    if not BACKGROUNDS.is_dir():
        pytest.skip(f"background photographs not found at {BACKGROUNDS}")
    return BACKGROUNDS
