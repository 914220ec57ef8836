"""The composite GP for the first queries, then the ensemble: ``--method hybrid``.

Measured on the landing problem from a small start (docs/benchmarks.md), the two strongest
methods lead in different phases: composite BoTorch (a GP on the three outputs with the known
objective applied by Monte Carlo) reaches the looser levels first, while the data are few and a
GP prior is worth most; the MLP ensemble with its trust region ends lower once there are ~50+
points. The hybrid is one run of both on one data set: queries ``0 .. switch-1`` are composite
BoTorch's proposals (:class:`~sbo.methods.baselines.botorch_feasible.BoTorchComposite`, its own
seed, qLogNEI x p(ok), replayed from the store as every baseline is), the later ones the
ensemble's (:class:`~sbo.methods.ensemble.EnsembleMethod`, q = 1), trained on every point so far
and with a trust region that has followed every query's outcome from the start.

``switch`` (default :data:`SWITCH`) is fixed before any measurement from the first study's curves
(docs/benchmarks.md: composite's lead is in the first ~30 queries after a 28-point start); it was
not tuned on the evaluation seeds. The GP's queries cost its optimiser time (seconds per query);
the ensemble's the ensemble's.

Keys: ``baseline/hybrid/%06d`` (one sequence for both phases). Resume: the GP phase replays the stored
queries through the GP exactly as a baseline does (:func:`sbo.methods.driver.replay_baseline`);
the ensemble phase is the ensemble's own (a function of the stored records and the seed), so a
run killed in either phase resumes to the uninterrupted run's records.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.methods.driver import replay_baseline, unit_to_box
from sbo.methods.ensemble import EnsembleMethod
from sbo.store.keys import baseline_prefix

__all__ = ["SWITCH", "HybridMethod"]

#: Queries proposed by the composite GP before the ensemble takes over.
SWITCH = 30
#: Key prefix of the hybrid's queries: ``baseline/hybrid/`` (the store's key scheme,
#: :mod:`sbo.store.keys`, gives one query per iteration there, as here)
HYBRID_PREFIX = baseline_prefix("hybrid")


class HybridMethod(EnsembleMethod):
    """Composite BoTorch's proposals for ``switch`` queries, then the ensemble's (q = 1).

    Parameters
    ----------
    problem, objective, config, store, evaluator, progress
        As for :class:`~sbo.methods.ensemble.EnsembleMethod`.
    options : EnsembleOptions
        The ensemble's settings (``batch`` must be 1).
    gp : Baseline
        A fresh composite BoTorch baseline (:func:`sbo.methods.make_baseline_for`).
    switch : int
        Queries the GP proposes (>= 0).
    """

    method = "hybrid"
    #: its GP part replays every earlier query in order (:func:`replay_baseline`)
    supports_async = False

    def __init__(self, problem, objective=None, config=None, *, gp, switch=SWITCH, **kwargs):
        self.gp, self.switch = gp, int(switch)
        super().__init__(problem, objective, config, **kwargs)
        if self.q != 1:
            raise ValueError(f"method 'hybrid' runs one query at a time, got batch {self.q}")
        if self.switch < 0:
            raise ValueError(f"method 'hybrid': switch must be >= 0, got {self.switch}")

    @staticmethod
    def prefix_for(q: int) -> str:
        return HYBRID_PREFIX

    def method_info(self) -> dict[str, Any]:
        info = super().method_info()
        info["settings"] = {
            **info["settings"],
            "switch": self.switch,
            "gp": {"name": self.gp.name, "settings": self.gp.settings()},
        }
        return info

    def propose_batch(self, b: int) -> tuple[np.ndarray | None, list[dict[str, Any]]]:
        if b >= self.switch:
            X, stats = super().propose_batch(b)
            return X, stats if X is None else [{**st, "proposer": "ensemble"} for st in stats]
        t0 = time.perf_counter()
        replay_baseline(self, self.gp, b)
        x = unit_to_box(self.gp.ask(), self.bounds)
        stats = {"predicted_loss": None, "search_s": time.perf_counter() - t0}
        return x[None, :], [{**stats, "proposer": self.gp.name}]
