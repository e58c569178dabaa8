"""eigenwalk: learn statistical models of cyclic human motion and track people with them.

The pipeline runs one way: :mod:`eigenwalk.io` reads motion capture into
:class:`MotionSequence` objects, :mod:`eigenwalk.learn` finds periods, aligns cycles and
runs a functional PCA, :class:`CyclicPrior` holds the result, and
:mod:`eigenwalk.tracking` uses it with :mod:`eigenwalk.body` and :mod:`eigenwalk.filters`
to track people in video.

Submodules (and numpy with them) are imported on first use, so that ``import eigenwalk``
is fast and the command line can configure numpy's BLAS before numpy loads.
"""

from __future__ import annotations

import importlib

from ._version import __version__
from .errors import EigenwalkError, InputError, ParseError, PriorFormatError

__all__ = [
    "__version__",
    "MotionSequence",
    "CyclicPrior",
    "learn_prior",
    "EigenwalkError",
    "InputError",
    "ParseError",
    "PriorFormatError",
]

_LAZY = {
    "MotionSequence": ("eigenwalk.motion", "MotionSequence"),
    "CyclicPrior": ("eigenwalk.prior", "CyclicPrior"),
    "learn_prior": ("eigenwalk.learn", "learn_prior"),
}


def __getattr__(name: str):
    if name in _LAZY:
        module, attribute = _LAZY[name]
        return getattr(importlib.import_module(module), attribute)
    if name in {"io", "learn", "prior", "datasets", "body", "render", "filters", "tracking",
                "diagnostics", "evaluate", "cli"}:
        return importlib.import_module(f"eigenwalk.{name}")
    raise AttributeError(f"module 'eigenwalk' has no attribute {name!r}")
