"""Analyses ``landscape`` (paper Figs. 6-7) and ``paths`` (paper Fig. 7b) over the two inputs the
leave-one-out sensitivity ranks first, every other input at the Table I optimum.

The model is the one the Table I run would train next: the product's network on every
successful flight of the run (tuned hyper-parameters, the seed of iteration ``iterations``) and
its feasibility classifier on every flight of the run.

* ``landscape``: a ``grid x grid`` lattice over the two inputs' bounds; the loss the surrogate
  predicts and its p(ok), and the loss the twin measures at the same points (failed flights
  marked), on one colour scale;
* ``paths``: :func:`~sbo.landing.studies.paths.recorded_search` over the two inputs (the product's
  starts, steps, learning rate, momentum, clamp and feasibility penalty), every start's path; the
  winner's end point is also flown on the twin.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.stats import spearmanr

from sbo.evaluators import Task
from sbo.landing.studies.context import Study
from sbo.landing.studies.data import fly, run_fingerprint
from sbo.landing.studies.paths import recorded_search
from sbo.landing.studies.runs import table1_records
from sbo.landing.studies.shared import product_hyper
from sbo.landing.studies.training import fit_surrogate
from sbo.methods.proposal import feasibility_model, training_data
from sbo.seeds import derive_seed

__all__ = ["run_landscape", "run_paths", "surrogate_after_table1"]


def surrogate_after_table1(study: Study) -> tuple[Any, Any, int]:
    """(surrogate, classifier or None, iteration) the Table I run would train next (cached)."""
    if "table1_model" in study.cache:
        return study.cache["table1_model"]
    p, cfg = study.problems.still, study.loop_config()
    records = table1_records(study)
    i = study.need("table1")["iterations"]
    X, Y = training_data(
        records, study.objective(p), cfg.failure_policy, len(p.input_names), len(p.output_names)
    )
    sur = fit_surrogate(X, Y, product_hyper(study), cfg.train, derive_seed(cfg.seed, i, "train"))
    feas = feasibility_model(records, cfg, i)
    study.cache["table1_model"] = (sur, feas, i)
    return study.cache["table1_model"]


def _axes(study: Study) -> tuple[list[int], np.ndarray, np.ndarray]:
    ranking = study.need("sensitivity")["ranking"]
    free = [study.names.index(n) for n in ranking[:2]]
    base = np.asarray([study.need("table1")["best_inputs"][n] for n in study.names], dtype=float)
    bounds = np.asarray(study.problems.still.bounds, dtype=float)
    axes = np.stack([np.linspace(*bounds[j], study.config.grid) for j in free])
    return free, base, axes


def run_landscape(study: Study) -> dict[str, Any]:
    """Analysis ``landscape``: predicted and measured loss over the two-input grid."""
    from sbo.landing.studies.plots_design import plot_landscape

    p = study.problems.still
    objective = study.objective(p)
    free, base, axes = _axes(study)
    g = study.config.grid
    X = np.repeat(base[None, :], g * g, axis=0)
    ii, jj = np.meshgrid(np.arange(g), np.arange(g), indexing="ij")
    X[:, free[0]] = axes[0][ii.ravel()]
    X[:, free[1]] = axes[1][jj.ravel()]
    keys = [f"grid/{i:03d}/{j:03d}" for i, j in zip(ii.ravel(), jj.ravel(), strict=True)]
    tasks = [Task(key=k, x=tuple(float(v) for v in x)) for k, x in zip(keys, X, strict=True)]
    fp = run_fingerprint(p, study="landscape", base=base.tolist(), axes=axes.tolist())
    recs = {
        r.key: r
        for r in fly(
            p,
            study.store_path,
            "landscape",
            tasks,
            study.evaluator,
            fingerprint=fp,
            progress=study.progress,
            desc="landscape (twin)",
        )
    }
    measured = np.array(
        [float(objective(np.asarray(recs[k].outputs))) if recs[k].ok else np.nan for k in keys]
    )
    status = [recs[k].status for k in keys]
    sur, feas, it = surrogate_after_table1(study)
    predicted = np.asarray(objective(sur.predict(X)), dtype=float)
    p_ok = feas.probability(X) if feas is not None else np.ones(len(X))
    ok = ~np.isnan(measured)
    rho = float(spearmanr(predicted[ok], measured[ok]).statistic) if ok.sum() > 2 else None
    k_meas = int(np.nanargmin(measured)) if ok.any() else None
    k_pred = int(np.argmin(predicted))
    rows = [
        {
            study.names[free[0]]: x[free[0]],
            study.names[free[1]]: x[free[1]],
            "predicted_loss": pl,
            "p_ok": po,
            "measured_loss": ml if np.isfinite(ml) else None,
            "status": st,
        }
        for x, pl, po, ml, st in zip(X, predicted, p_ok, measured, status, strict=True)
    ]
    data = {
        "inputs": [study.names[j] for j in free],
        "free": free,
        "base": base.tolist(),
        "axes": axes.tolist(),
        "grid": g,
        "surrogate_iteration": it,
        "predicted": predicted.reshape(g, g).tolist(),
        "p_ok": p_ok.reshape(g, g).tolist(),
        "measured": measured.reshape(g, g).tolist(),
        "status": np.asarray(status).reshape(g, g).tolist(),
        "feasible_share": float(ok.mean()),
        "classifier_agreement": float(np.mean((p_ok >= 0.5) == ok)),
        "spearman": rho,
        "measured_min": float(measured[k_meas]) if k_meas is not None else None,
        "measured_min_at": X[k_meas, free].tolist() if k_meas is not None else None,
        "predicted_min": float(predicted[k_pred]),
        "predicted_min_at": X[k_pred, free].tolist(),
        "feasibility_weight": study.loop_config().feasibility_weight,
        "csv": {"": rows},
    }
    plot_landscape(data, study.figure("landscape"))
    return data


def run_paths(study: Study) -> dict[str, Any]:
    """Analysis ``paths``: the recorded two-input search on the landscape's surrogate."""
    from sbo.landing.studies.plots_design import plot_paths

    p, cfg = study.problems.still, study.loop_config()
    land = study.need("landscape")
    free, base = land["free"], np.asarray(land["base"], dtype=float)
    sur, feas, it = surrogate_after_table1(study)
    objective = study.objective(p)
    bounds = np.asarray(p.bounds, dtype=float)
    rs = recorded_search(
        sur,
        objective,
        bounds,
        derive_seed(cfg.seed, it, "search"),
        cfg.search,
        free=free,
        base=base,
        feasibility=feas,
        feasibility_weight=cfg.feasibility_weight,
    )
    win = rs.winner
    others = [k for k in range(len(rs.losses)) if k != win][: max(study.config.n_paths - 1, 0)]
    shown = [win, *others]
    fp = run_fingerprint(p, study="paths", base=base.tolist(), free=list(free))
    task = Task(key="winner", x=tuple(float(v) for v in rs.candidates[win]))
    rec = fly(p, study.store_path, "paths", [task], study.evaluator, fingerprint=fp)[0]
    fb = bounds[free]
    inside = bool(np.all(rs.paths >= fb[:, 0] - 1e-9) and np.all(rs.paths <= fb[:, 1] + 1e-9))
    start, best = rs.path_losses[:, 0], rs.path_losses.min(axis=1)
    improved = float(np.mean(best < start - 1e-12))
    reduction = float(np.median(1.0 - best / np.maximum(start, 1e-300)))
    paths = [
        {
            "start": int(k),
            "winner": k == win,
            "path": rs.paths[k].tolist(),
            "loss_start": float(rs.path_losses[k, 0]),
            "loss_end": float(rs.path_losses[k, -1]),
            "best_step": int(np.argmin(rs.path_losses[k])),
            "best": rs.candidates[k][free].tolist(),
        }
        for k in shown
    ]
    rows = [
        {"start": q["start"], "winner": q["winner"], "step": s, "x0": xy[0], "x1": xy[1]}
        for q in paths
        for s, xy in enumerate(q["path"])
    ]
    data = {
        "inputs": land["inputs"],
        "starts": len(rs.losses),
        "steps": rs.paths.shape[1] - 1,
        "paths": paths,
        "winner": win,
        "winner_x": rs.candidates[win][free].tolist(),
        "winner_search_objective": float(rs.losses[win]),
        "winner_predicted": float(objective(sur.predict(rs.candidates[win]))),
        "winner_measured": float(objective(np.asarray(rec.outputs))) if rec.ok else None,
        "winner_status": rec.status,
        "inside_bounds": inside,
        "share_improved": improved,
        "median_reduction": reduction,
        "csv": {"": rows},
    }
    plot_paths(data, land, study.figure("paths"))
    return data
