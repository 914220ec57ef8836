"""Analyses ``accuracy`` (paper Fig. 3) and ``epochs`` (paper Fig. 4) of the product's network.

Both train on what the Table I run's first iteration trains on -- the successful flights of its
initial design, in key order -- with its tuned hyper-parameters and its iteration-0 seed, so the
network scored is the one that proposed the run's first query:

* ``accuracy``: predicted against actual outputs on the held-out test set, MAE in physical
  units and Pearson r per output; the feasibility classifier (trained, as in the product, on every
  initial flight, failed or not) scored on every test flight: calibration per probability bin,
  the confusion table at p = 0.5, Brier score, and what it predicts per failure status;
* ``epochs``: the same training recorded epoch by epoch (run past the product's early stop,
  which is marked: up to it the curve is the product's own training), validation MAE per
  output on the training loop's validation split and on the test set, physical units.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from sbo.landing.studies.context import Study
from sbo.landing.studies.shared import datasets, product_hyper
from sbo.landing.studies.training import RecordingSurrogate, fit_surrogate, score_predictions
from sbo.models.feasibility import FeasibilityModel
from sbo.seeds import derive_seed

__all__ = ["calibration", "early_stop", "run_accuracy", "run_epochs"]


def _training_set(study: Study) -> tuple[np.ndarray, np.ndarray, Any]:
    design, _ = datasets(study)
    initial = design.head(study.loop_config().n_initial)
    X, Y = initial.successful()
    return X, Y, initial


def calibration(p: np.ndarray, ok: np.ndarray, bins: int = 10) -> list[dict[str, Any]]:
    """Per equal-width bin of predicted p(ok): count, mean prediction, observed ok share."""
    edges = np.linspace(0.0, 1.0, bins + 1)
    idx = np.clip(np.digitize(p, edges[1:-1]), 0, bins - 1)
    rows = []
    for b in range(bins):
        sel = idx == b
        n = int(sel.sum())
        rows.append(
            {
                "lo": float(edges[b]),
                "hi": float(edges[b + 1]),
                "n": n,
                "mean_p": float(p[sel].mean()) if n else None,
                "observed": float(ok[sel].mean()) if n else None,
            }
        )
    return rows


def _classifier(study: Study, initial: Any, test: Any) -> dict[str, Any]:
    loop = study.loop_config()
    if initial.ok.all() or not initial.ok.any():
        return {"fitted": False, "reason": "the initial design has only one class"}
    model = FeasibilityModel(threads=loop.train.threads).fit(
        initial.X, initial.ok, seed=derive_seed(loop.seed, 0, "feasibility")
    )
    p = model.probability(test.X)
    pred = p >= 0.5
    ok = test.ok
    by_status = {}
    for status in sorted(set(test.status)):
        sel = np.array([s == status for s in test.status])
        by_status[status] = {"n": int(sel.sum()), "predicted_ok": float(pred[sel].mean())}
    return {
        "fitted": True,
        "n_train": len(initial),
        "n_test": len(test),
        "base_rate": float(ok.mean()),
        "accuracy": float((pred == ok).mean()),
        "brier": float(np.mean((p - ok) ** 2)),
        "confusion": {
            "ok_predicted_ok": int((pred & ok).sum()),
            "ok_predicted_fail": int((~pred & ok).sum()),
            "fail_predicted_ok": int((pred & ~ok).sum()),
            "fail_predicted_fail": int((~pred & ~ok).sum()),
        },
        "calibration": calibration(p, ok),
        "by_status": by_status,
    }


def run_accuracy(study: Study) -> dict[str, Any]:
    """Analysis ``accuracy``: predicted vs actual per output, and the classifier's calibration."""
    from sbo.landing.studies.plots_model import plot_accuracy

    loop = study.loop_config()
    X, Y, initial = _training_set(study)
    _, test = datasets(study)
    Xt, Yt = test.successful()
    sur = fit_surrogate(X, Y, product_hyper(study), loop.train, derive_seed(loop.seed, 0, "train"))
    P = sur.predict(Xt)
    names = tuple(study.problems.still.output_names)
    points = [
        {
            **{f"actual_{o}": a for o, a in zip(names, ya, strict=True)},
            **{f"predicted_{o}": p for o, p in zip(names, yp, strict=True)},
        }
        for ya, yp in zip(Yt, P, strict=True)
    ]
    clf = _classifier(study, initial, test)
    data = {
        "outputs": list(names),
        "n_train": len(X),
        "metrics": score_predictions(P, Yt),
        "classifier": clf,
        "points": points,
        "csv": {"": points, "calibration": clf.get("calibration", [])},
    }
    plot_accuracy(data, study.figure("accuracy"))
    return data


def early_stop(history: list[dict[str, Any]], patience: int) -> tuple[int, int]:
    """(stop epoch, kept epoch) of the product's early stopping replayed on a history."""
    best, best_epoch = np.inf, 0
    for h in history:
        if h["val_loss"] < best - 1e-12:
            best, best_epoch = h["val_loss"], h["epoch"]
        elif h["epoch"] - best_epoch >= patience:
            return h["epoch"], best_epoch
    return history[-1]["epoch"], best_epoch


def run_epochs(study: Study) -> dict[str, Any]:
    """Analysis ``epochs``: validation and test MAE per output over the training epochs."""
    from sbo.landing.studies.plots_model import plot_epochs

    loop = study.loop_config()
    X, Y, _ = _training_set(study)
    _, test = datasets(study)
    Xt, Yt = test.successful()
    n = study.config.epochs
    train = dataclasses.replace(loop.train, max_epochs=n, patience=n)
    sur = RecordingSurrogate(product_hyper(study), train)
    sur.fit(X, Y, seed=derive_seed(loop.seed, 0, "train"), X_test=Xt, Y_test=Yt)
    stop, kept = early_stop(sur.history, loop.train.patience)
    names = tuple(study.problems.still.output_names)
    spread = np.percentile(Yt, 95, axis=0) - np.percentile(Yt, 5, axis=0)
    at_kept = sur.history[kept - 1] if kept > 0 else sur.history[-1]
    rows = [
        {
            "epoch": h["epoch"],
            "train_loss": h["train_loss"],
            "val_loss": h["val_loss"],
            **{f"val_mae_{o}": v for o, v in zip(names, h["val_mae"], strict=True)},
            **{f"test_mae_{o}": v for o, v in zip(names, h["test_mae"], strict=True)},
        }
        for h in sur.history
    ]
    data = {
        "outputs": list(names),
        "n_train": len(X),
        "n_test": len(Xt),
        "epochs_run": len(sur.history),
        "product_stop_epoch": stop,
        "product_kept_epoch": kept,
        "patience": loop.train.patience,
        "val_mae_kept": at_kept["val_mae"],
        "test_mae_kept": at_kept["test_mae"],
        "test_spread_p5_p95": spread.tolist(),
        "history": rows,
        "csv": {"": rows},
    }
    plot_epochs(data, study.figure("epochs"))
    return data
