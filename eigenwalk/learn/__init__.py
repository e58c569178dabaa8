"""Learning cyclic motion models (paper section 3): period, alignment, functional PCA.

- :func:`estimate_period` / :func:`snr_curve`: the cycle length of one sequence, among
  candidates in frames (:func:`default_periods`: 0.42 s to 2.08 s at its frame rate);
- :func:`align`: offsets of all sequences against one periodic reference;
- :class:`FunctionalPCA`: eigencurves of the aligned cycles, imputing missing data;
- :func:`learn_prior`: the three in a row, giving a :class:`~eigenwalk.prior.CyclicPrior`;
- :func:`fill_missing`: gap filling of motion capture from the same model;
- :func:`add_root_swing`: the root's rotation about its heading trend as three more
  cyclic channels (:data:`ROOT_SWING`), for ``learn_prior(..., root_swing=True)``;
  :func:`compose_swing` puts a swing back on a heading.
"""

from __future__ import annotations

from .align import Alignment, PeriodicSpline, align
from .fill import fill_missing
from .fpca import FunctionalPCA
from .period import (DEFAULT_PERIOD_SECONDS, DEFAULT_PERIODS, PeriodEstimate, default_periods,
                     estimate_period, snr_curve)
from .pipeline import LearnedModel, fit_model, learn_prior
from .swing import ROOT_SWING, add_root_swing, compose_swing, root_swing

__all__ = ["snr_curve", "estimate_period", "PeriodEstimate", "DEFAULT_PERIODS",
           "DEFAULT_PERIOD_SECONDS", "default_periods", "align",
           "Alignment", "PeriodicSpline", "FunctionalPCA", "learn_prior", "fill_missing",
           "fit_model", "LearnedModel", "ROOT_SWING", "add_root_swing", "compose_swing",
           "root_swing"]
