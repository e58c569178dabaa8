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
# The CMU folder is found as the package finds it (eigenwalk.datasets.find_cmu and the
# README): ``EIGENWALK_CMU`` names the ``SS/SS.asf`` folder itself and wins when set; else
# ``shared/data/mocap/cmu`` under ``EIGENWALK_SHARED`` or beside the checkout. The BVH
# files and the backgrounds lie beside it in the same ``shared/data`` tree (as the
# benchmarks find them), unless ``EIGENWALK_SHARED`` names that tree outright.
_CONFIGURED_CMU = os.environ.get("EIGENWALK_CMU") or None
if "EIGENWALK_SHARED" in os.environ:
    SHARED = Path(os.environ["EIGENWALK_SHARED"]).expanduser()
elif _CONFIGURED_CMU:
    _parents = Path(_CONFIGURED_CMU).expanduser().resolve().parents
    SHARED = _parents[min(2, len(_parents) - 1)]
else:
    SHARED = REPO.parent / "shared"
CMU = (Path(_CONFIGURED_CMU).expanduser() if _CONFIGURED_CMU
       else SHARED / "data" / "mocap" / "cmu")
CMU_BVH = SHARED / "data" / "mocap" / "cmu_bvh"
BACKGROUNDS = SHARED / "data" / "backgrounds"

from eigenwalk.datasets import CMU_EVALUATION_SUBJECTS as EVALUATION_SUBJECTS  # noqa: E402
from eigenwalk.datasets import CMU_TRAINING_SUBJECTS as TRAINING_SUBJECTS  # noqa: E402


@pytest.fixture(scope="session")
def cmu_dir() -> Path:
    """The CMU ASF/AMC folder; the test is skipped when the shared data is absent.

    An ``EIGENWALK_CMU`` that names no folder fails instead (a typo should not skip every
    CMU test silently; find_cmu refuses it the same way)."""
    if _CONFIGURED_CMU and not CMU.is_dir():
        pytest.fail(f"EIGENWALK_CMU={_CONFIGURED_CMU!r} is not a folder")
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
