"""A unit-cube ask/tell baseline driven through the loop's machinery: :class:`BaselineMethod`.

:class:`BaselineMethod` is a :class:`sbo.Loop` whose proposals come from a
:class:`~sbo.methods.baselines.Baseline` instead of the MLP surrogate. Everything else is the loop's:
the nominal and the Sobol initial design (same keys, same points for the same seed and size, so
every method starts from the same data), the store (each evaluation stored as it finishes), the
evaluator, the stopping criteria (:mod:`sbo.methods.stopping`), the history and the
:class:`~sbo.result.Result`.

Keys: the method's queries are ``baseline/<method>/%06d`` (:func:`sbo.store.keys.baseline_key`, source
``baseline``), so several methods can share one run's initial data in one store without mixing.

Resume: a baseline is a deterministic function of its seed and the data told to it, so the
driver re-derives its state by replaying: before proposing query ``i`` it starts the baseline on
the initial data (ordered by key) and, for every stored query ``j < i``, asks the baseline, checks
that its proposal is the stored input (else the store was written with another seed or
configuration: :class:`RuntimeError`) and tells it the stored outcome. The candidates the
problem's screen rejected for query ``j`` (:mod:`sbo.methods.screening`) are replayed the same
way, as ``loss = inf``, before query ``j`` itself (that is the order they were told). A run killed
at any point and resumed therefore proposes exactly what an uninterrupted run does.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from sbo.methods.baselines.common import (
    Baseline,
    initial_records,
    record_outputs,
    to_physical,
    to_unit,
)
from sbo.methods.loop import MethodLoop
from sbo.methods.screening import screened_by_parent
from sbo.result import Result
from sbo.store.keys import baseline_prefix

__all__ = ["BaselineMethod", "replay_baseline", "unit_to_box"]


def unit_to_box(u: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """A unit-cube point in physical units, clipped to the box ``bounds`` (d, 2)."""
    return np.clip(to_physical(u, bounds), bounds[:, 0], bounds[:, 1])


def told_order(loop: MethodLoop, i: int) -> list:
    """The records told to a baseline before it proposes ``loop``'s query ``i``, in telling
    order: for each query ``j <= i`` its screened candidates, then (``j < i``) the query."""
    screened, out = screened_by_parent(loop._records), []
    for j in range(i + 1):
        out.extend(screened.get(loop.query_key(j), ()))
        if j < i:
            out.append(loop._records[loop.query_key(j)])
    return out


def replay_baseline(loop: MethodLoop, baseline: Baseline, i: int) -> None:
    """Bring ``baseline`` to the state after ``loop``'s queries 0..i-1 and the candidates
    screened out for query ``i`` (start + replay; RuntimeError when a stored input is not what
    the baseline proposes: another seed or configuration)."""
    b, n = baseline, len(loop.problem.output_names)
    if not b._started:
        init = initial_records(loop.records)
        U0 = to_unit(np.asarray([r.inputs for r in init], dtype=float), loop.bounds)
        Y0 = np.asarray([record_outputs(r, n) for r in init])
        b.start(U0, [loop.loss(r) for r in init], Y0)
    width = loop.bounds[:, 1] - loop.bounds[:, 0]
    for rec in told_order(loop, i)[b.iteration :]:
        u = b.ask()
        if not np.allclose(unit_to_box(u, loop.bounds), rec.inputs, rtol=1e-9, atol=1e-9 * width):
            raise RuntimeError(
                f"stored {rec.key} has other inputs than {loop.method} proposes now: the "
                "store was written with another seed or configuration"
            )
        b.tell(u, loop.loss(rec), record_outputs(rec, n))


class BaselineMethod(MethodLoop):
    """The loop with a baseline's proposals (see module docstring).

    Parameters
    ----------
    problem, objective, config, store, evaluator, progress
        As for :class:`sbo.Loop` (``config`` gives the initial design, seed, budget and stops;
        its surrogate settings are not used).
    baseline : Baseline
        A fresh (not started) baseline; its ``name`` names the method and its store keys.
    """

    #: a baseline is told every earlier query in order (:func:`replay_baseline`)
    supports_async = False

    def __init__(self, problem, objective=None, config=None, *, baseline: Baseline, **kwargs):
        self.baseline = baseline
        self.method = baseline.name
        self.query_prefix = baseline_prefix(baseline.name)
        super().__init__(problem, objective, config, **kwargs)
        if baseline.d != len(self.bounds):
            raise ValueError(f"{baseline!r} has d={baseline.d}, the problem {len(self.bounds)}")

    def method_info(self) -> dict[str, Any]:
        return {"name": self.method, "settings": self.baseline.settings()}

    def _sync(self, i: int) -> None:
        replay_baseline(self, self.baseline, i)

    def _to_x(self, u: np.ndarray) -> np.ndarray:
        return unit_to_box(u, self.bounds)

    def propose(self, i: int) -> tuple[np.ndarray | None, dict[str, Any]]:
        """The baseline's proposal for query ``i`` (physical units) and its wall time."""
        t0 = time.perf_counter()
        self._sync(i)
        x = self._to_x(self.baseline.ask())
        stats: dict[str, Any] = {"predicted_loss": None, "search_s": time.perf_counter() - t0}
        modes = getattr(self.baseline, "constraint_modes", None)
        if modes:  # a baseline searching with the output constraints
            stats["constraint_mode"] = modes[-1]
        return x, stats

    def result(self) -> Result:
        res = super().result()
        extra = {
            "failure_handling": self.method_info()["settings"].get("infeasible")
            or self.method_info()["settings"].get("failure_policy"),
            "initial_best_loss": res.extra.get("initial_best_loss"),
        }
        if "constraints" in res.extra:
            extra["constraints"] = res.extra["constraints"]
        return dataclasses.replace(res, hyper={}, extra=extra)
