"""Learning cyclic motion models: period, alignment and functional PCA (paper section 3)."""

from __future__ import annotations

from .align import Alignment, PeriodicSpline, align
from .period import PeriodEstimate, estimate_period, snr_curve

__all__ = ["snr_curve", "estimate_period", "PeriodEstimate", "align", "Alignment",
           "PeriodicSpline"]
