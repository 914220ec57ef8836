"""Table II (analysis 9): the still-air optimum on a changed vehicle, re-designed three ways.

1. **previous**: the Table I optimum flown on the perturbed vehicle (one flight);
2. **scratch**: the product's run on the perturbed vehicle (400 Sobol points + iterations);
3. **warm, points**: :class:`WarmStartLoop` -- the initial design is the previous optimum (as the
   run's first point, where the product puts the nominal), the previous run's ``warm_best`` best
   other points, and ``warm_sobol`` fresh Sobol points; otherwise the product's loop;
4. **warm, fine-tuned**: the same design, and every iteration's network starts from a network
   trained on the previous run's still-air data (fine-tuning: its weights and scaling), with the
   feasibility classifier trained on the previous run's flights as well as the new ones (ALIP
   plans with nominal aerodynamics, so which i-loads it cannot solve does not change).

Each run is scored by its best loss after every simulation (the initial batch counts whole) and
by the simulations it needs to reach the loss that every run reaches.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from sbo.evaluators import Task
from sbo.landing.studies.context import Study
from sbo.landing.studies.data import fly, run_fingerprint
from sbo.landing.studies.runs import (
    point_row,
    record_point,
    run_loop,
    simulations_to,
    summarise_run,
    table1_records,
)
from sbo.landing.studies.shared import product_hyper
from sbo.landing.studies.training import fit_surrogate
from sbo.methods.proposal import search_proposal, training_data
from sbo.methods.surrogate import Loop
from sbo.search.input_search import sobol
from sbo.seeds import derive_seed
from sbo.store.records import EvaluationRecord

__all__ = ["WarmStartLoop", "run_table2"]

RUNS = ("scratch", "warm_points", "warm_finetune")


class WarmStartLoop(Loop):
    """:class:`sbo.Loop` starting from a previous run (module docstring, items 3 and 4).

    Parameters
    ----------
    problem, objective, config, store, evaluator, progress
        As :class:`sbo.Loop`; ``config.n_initial`` is the size of the whole initial design
        (``len(prior_best)`` + fresh Sobol points).
    start : ndarray, shape (d,)
        The previous optimum, flown first (under the key of the nominal).
    prior_best : ndarray, shape (k, d)
        Previous points put first in the initial design.
    prior_records : sequence of EvaluationRecord
        The previous run's flights (classifier data when fine-tuning).
    prior_surrogate : Surrogate, optional
        A network trained on the previous run's data; when given, every iteration fine-tunes it
        on the new data instead of training a fresh network.
    """

    method = "surrogate-warm-start"

    def __init__(
        self,
        problem: Any,
        objective: Any = None,
        config: Any = None,
        *,
        start: np.ndarray,
        prior_best: np.ndarray,
        prior_records: Sequence[EvaluationRecord] = (),
        prior_surrogate: Any = None,
        store: Any = None,
        evaluator: Any = None,
        progress: bool = False,
    ) -> None:
        super().__init__(
            problem, objective, config, store=store, evaluator=evaluator, progress=progress
        )
        cfg = self.config
        d = len(self.bounds)
        best = np.asarray(prior_best, dtype=float).reshape(-1, d)
        if len(best) >= cfg.n_initial:
            raise ValueError(f"n_initial {cfg.n_initial} must exceed the {len(best)} prior points")
        fresh = sobol(cfg.n_initial - len(best), self.bounds, derive_seed(cfg.seed, -1, "warm"))
        self.design = np.vstack([best, fresh])
        self.nominal = np.asarray(start, dtype=float)
        self.prior_records = tuple(prior_records)
        self.prior_surrogate = prior_surrogate

    def propose(self, i: int) -> tuple[np.ndarray | None, dict[str, Any]]:
        """The product's proposal; with a prior network, fine-tuned from it (``init``) and its
        classifier fitted on the previous run's flights too (``classifier_records``)."""
        if self.prior_surrogate is None:
            return super().propose(i)
        X, Y = self.dataset()
        if len(X) < 2:
            return None, {"error": "fewer than 2 successful evaluations to train on"}
        return search_proposal(
            i,
            X,
            Y,
            self.prior_surrogate.hyper,
            records=self.records,
            config=self.config,
            objective=self.objective,
            bounds=self.bounds,
            init=self.prior_surrogate,
            classifier_records=[*self.prior_records, *self.records],
        )


def _prior_points(study: Study, prior: list[EvaluationRecord], start: np.ndarray) -> np.ndarray:
    """The previous run's ``warm_best`` best successful points other than its optimum."""
    objective = study.objective(study.problems.still)
    ok = [r for r in prior if r.ok and not np.allclose(r.inputs, start)]
    ok.sort(key=lambda r: (float(objective(np.asarray(r.outputs))), r.key))
    k = study.config.warm_best
    return np.asarray([r.inputs for r in ok[:k]], dtype=float).reshape(-1, len(start))


def _previous(study: Study, start: np.ndarray) -> EvaluationRecord:
    pert = study.problems.perturbed
    fp = run_fingerprint(pert, study="table2-previous")
    task = Task(key="previous", x=tuple(float(v) for v in start))
    return fly(pert, study.store_path, "table2-previous", [task], study.evaluator, fingerprint=fp)[
        0
    ]


def _warm_runs(study: Study, start: np.ndarray, prior: list[EvaluationRecord]) -> dict:
    pert = study.problems.perturbed
    cfg = study.loop_config(pert)
    best = _prior_points(study, prior, start)
    wcfg = cfg.replace(n_initial=len(best) + study.config.warm_sobol)
    common = {
        "loop_cls": WarmStartLoop,
        "start": start,
        "prior_best": best,
        "fingerprint_extra": {"warm": {"start": start.tolist(), "prior_best": best.tolist()}},
    }
    out = {"warm_points": run_loop(study, pert, "table2-warm-points", wcfg, **common)}
    X0, Y0 = training_data(
        prior,
        study.objective(study.problems.still),
        cfg.failure_policy,
        len(start),
        len(pert.output_names),
    )
    prior_sur = fit_surrogate(
        X0, Y0, product_hyper(study), cfg.train, derive_seed(cfg.seed, -1, "prior")
    )
    common["fingerprint_extra"] = {
        "warm": {**common["fingerprint_extra"]["warm"], "finetune": True}
    }
    out["warm_finetune"] = run_loop(
        study,
        pert,
        "table2-warm-finetune",
        wcfg,
        prior_records=prior,
        prior_surrogate=prior_sur,
        **common,
    )
    return out


def run_table2(study: Study) -> dict[str, Any]:
    """Analysis ``table2``: previous optimum on the perturbed vehicle, re-designs, warm start."""
    from sbo.landing.studies.plots_design import plot_redesign

    pert = study.problems.perturbed
    t1 = study.need("table1")
    prior = table1_records(study)
    start = np.asarray([t1["best_inputs"][n] for n in study.names], dtype=float)
    prev = _previous(study, start)
    t0 = time.perf_counter()
    runs = {"scratch": run_loop(study, pert, "table2-scratch", study.loop_config(pert))}
    walls = {"scratch": time.perf_counter() - t0}
    t0 = time.perf_counter()
    runs.update(_warm_runs(study, start, prior))
    walls["warm"] = time.perf_counter() - t0
    objective = study.objective(pert)
    summary = {k: summarise_run(res, recs, objective) for k, (res, recs) in runs.items()}
    finals = [s["best_loss"] for s in summary.values() if s["best_loss"] is not None]
    common = max(finals) if finals else math.inf
    scratch_best = summary["scratch"]["best_loss"] or math.inf
    for s in summary.values():
        batch = s["n_initial"] + 1
        s["to_common"] = simulations_to(s["curve"], common, batch)
        s["to_scratch_best"] = simulations_to(s["curve"], scratch_best, batch)
    names = tuple(pert.output_names)
    prev_row = point_row("previous", record_point(prev, study.names, names, objective), names)
    rows = [
        {"row": "target", **dict(zip(names, objective.targets, strict=True)), "loss": 0.0},
        point_row("nominal", runs["scratch"][0].nominal, names),
        prev_row,
        point_row("new (from scratch)", runs["scratch"][0].best, names),
        point_row("new (warm start, points)", runs["warm_points"][0].best, names),
        point_row("new (warm start, fine-tuned)", runs["warm_finetune"][0].best, names),
    ]
    compare = [
        {
            "run": k,
            "initial_batch": s["n_initial"] + 1,
            "simulations": s["n_evaluations"],
            "iterations": s["iterations"],
            "best_loss": s["best_loss"],
            "stop_reason": s["stop_reason"],
            "to_common": s["to_common"],
            "to_scratch_best": s["to_scratch_best"],
        }
        for k, s in summary.items()
    ]
    data = {
        "perturbation": study.problems.perturbation,
        "rows": rows,
        "compare": compare,
        "common_level": common if math.isfinite(common) else None,
        "walls_s": walls,
        **summary,
        "csv": {"": rows, "compare": compare},
    }
    plot_redesign(data, study.figure("table2"))
    return data
