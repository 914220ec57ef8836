"""Baselines: Sobol quasi-random search, BoTorch GP (penalised, constrained, composite), CMA-ES
(rank-last, resample) and HEBO; in the product behind ``--method`` (:mod:`sbo.methods`).

Each is a :class:`Baseline` (ask/tell in the unit cube) that continues from the surrogate loop's
initial data; :func:`run_baseline` drives one against a problem and stores its evaluations with
source ``"baseline"`` and keys ``"baseline/<method>/%06d"`` (:func:`sbo.store.keys.baseline_key`).

Importing this package imports neither torch nor BoTorch (the GP imports them on first use).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sbo.methods.baselines.botorch_feasible import BoTorchComposite, BoTorchConstrained
from sbo.methods.baselines.botorch_gp import BoTorchGP
from sbo.methods.baselines.cmaes_search import CMAESResample, CMAESSearch
from sbo.methods.baselines.common import (
    Baseline,
    initial_records,
    record_loss,
    record_outputs,
    run_baseline,
    to_physical,
    to_unit,
)
from sbo.methods.baselines.hebo_search import HEBOConstrained, HEBOSearch
from sbo.methods.baselines.sobol_search import SobolSearch
from sbo.store.keys import baseline_key

__all__ = [
    "BASELINES",
    "Baseline",
    "BoTorchComposite",
    "BoTorchConstrained",
    "BoTorchGP",
    "CMAESResample",
    "CMAESSearch",
    "HEBOConstrained",
    "HEBOSearch",
    "SobolSearch",
    "baseline_key",
    "initial_records",
    "make_baseline",
    "record_loss",
    "record_outputs",
    "run_baseline",
    "to_physical",
    "to_unit",
]

#: Baselines by method name (the name used in store keys); HEBO (optional package, slow) and the
#: named variants are in :data:`sbo.methods.METHODS`.
BASELINES: dict[str, Callable[..., Baseline]] = {
    SobolSearch.name: SobolSearch,
    BoTorchGP.name: BoTorchGP,
    BoTorchConstrained.name: BoTorchConstrained,
    BoTorchComposite.name: BoTorchComposite,
    CMAESSearch.name: CMAESSearch,
    CMAESResample.name: CMAESResample,
}


def make_baseline(name: str, d: int, seed: int, **options: Any) -> Baseline:
    """Instantiate the baseline called ``name`` (one of :data:`BASELINES`)."""
    try:
        cls = BASELINES[name]
    except KeyError:
        raise ValueError(f"unknown baseline {name!r}; known: {sorted(BASELINES)}") from None
    return cls(d, seed, **options)
