"""Baselines: Sobol quasi-random search, BoTorch GP (penalised, constrained, composite), TuRBO-1
and SCBO (trust-region Thompson sampling), CMA-ES (rank-last, resample) and HEBO; in the product behind ``--method`` (:mod:`sbo.methods`).

Each is a :class:`Baseline` (ask/tell in the unit cube) that continues from the surrogate loop's
initial data; :class:`sbo.methods.driver.BaselineMethod` drives one through the loop's machinery
and stores its evaluations with source ``"baseline"`` and keys ``"baseline/<method>/%06d"``
(:func:`sbo.store.keys.baseline_key`). The registry of methods, baselines included, is
:mod:`sbo.methods` (:data:`~sbo.methods.METHODS`, :func:`~sbo.methods.make_method`).

Importing this package imports neither torch nor BoTorch (the GP imports them on first use).
"""

from __future__ import annotations

from sbo.methods.baselines.botorch_feasible import BoTorchComposite, BoTorchConstrained
from sbo.methods.baselines.botorch_gp import BoTorchGP
from sbo.methods.baselines.cmaes_search import CMAESResample, CMAESSearch
from sbo.methods.baselines.common import (
    Baseline,
    initial_records,
    record_loss,
    record_outputs,
    to_physical,
    to_unit,
)
from sbo.methods.baselines.hebo_search import HEBOConstrained, HEBOSearch
from sbo.methods.baselines.scbo import SCBO
from sbo.methods.baselines.sobol_search import SobolSearch
from sbo.methods.baselines.turbo import TuRBO
from sbo.store.keys import baseline_key

__all__ = [
    "Baseline",
    "BoTorchComposite",
    "BoTorchConstrained",
    "BoTorchGP",
    "CMAESResample",
    "CMAESSearch",
    "HEBOConstrained",
    "HEBOSearch",
    "SCBO",
    "SobolSearch",
    "TuRBO",
    "baseline_key",
    "initial_records",
    "record_loss",
    "record_outputs",
    "to_physical",
    "to_unit",
]
