"""Analysis ``datasize`` (paper Fig. 2): held-out loss of the surrogate against training-set size.

For each size ``n`` the product's network (the Table I run's tuned hyper-parameters, the
product's training loop) is trained on the first ``n`` successful flights of the shared design,
``repeats`` times with different seeds, and scored on the fixed held-out test set: MAE per
output in physical units, normalised by the test outputs' mean absolute deviation (1 = no
better than a constant), and their mean (the total). The knee is where the curve of the total
against log2(n) lies furthest below the chord from its first to its last point (Kneedle).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from sbo.landing.studies.context import Study
from sbo.landing.studies.shared import datasets, product_hyper
from sbo.landing.studies.training import fit_surrogate, score_predictions
from sbo.seeds import derive_seed

__all__ = ["knee", "run_datasize"]


def knee(sizes: Sequence[float], totals: Sequence[float]) -> float | None:
    """The Kneedle knee of a decreasing curve ``totals(log2 sizes)`` (None: no bend).

    Both axes are scaled to [0, 1]; the knee is the size where the curve is furthest below the
    straight line from its first to its last point.
    """
    x = np.log2(np.asarray(sizes, dtype=float))
    y = np.asarray(totals, dtype=float)
    if len(x) < 3 or not np.all(np.isfinite(y)) or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    xs = (x - x[0]) / (x[-1] - x[0])
    ys = (y - y.min()) / np.ptp(y)
    chord = ys[0] + (ys[-1] - ys[0]) * xs
    gap = chord - ys
    k = int(np.argmax(gap))
    return float(sizes[k]) if gap[k] > 1e-9 and 0 < k < len(x) - 1 else None


def _summary(rows: list[dict[str, Any]], names: tuple[str, ...]) -> list[dict[str, Any]]:
    out = []
    for n in sorted({r["n_train"] for r in rows}):
        sel = [r for r in rows if r["n_train"] == n]
        row: dict[str, Any] = {"n_train": n, "flown": sel[0]["flown"], "fits": len(sel)}
        for key in ["total", *(f"nmae_{o}" for o in names), *(f"mae_{o}" for o in names)]:
            vals = np.asarray([r[key] for r in sel], dtype=float)
            row[key] = float(vals.mean())
            row[f"{key}_std"] = float(vals.std())
        out.append(row)
    for prev, row in zip(out, out[1:], strict=False):
        row["gain_vs_previous"] = 1.0 - row["total"] / prev["total"]
    return out


def run_datasize(study: Study) -> dict[str, Any]:
    """Analysis ``datasize``: the sweep, per-size summary, knee and the Table I design's size."""
    from tqdm.auto import tqdm

    from sbo.landing.studies.plots_model import plot_datasize

    cfg, loop = study.config, study.loop_config()
    design, test = datasets(study)
    hyper = product_hyper(study)
    names = tuple(study.problems.still.output_names)
    Xt, Yt = test.successful()
    sizes = [n for n in cfg.sizes if n <= design.n_ok]
    rows: list[dict[str, Any]] = []
    bar = tqdm(total=len(sizes) * cfg.repeats, desc="data size", disable=not study.progress)
    for n in sizes:
        X, Y, flown = design.first_ok(n)
        for r in range(cfg.repeats):
            sur = fit_surrogate(X, Y, hyper, loop.train, derive_seed(cfg.seed, r, f"datasize/{n}"))
            m = score_predictions(sur.predict(Xt), Yt)
            row = {"n_train": n, "flown": flown, "repeat": r, "total": m["total"]}
            row.update({f"nmae_{o}": v for o, v in zip(names, m["nmae"], strict=True)})
            row.update({f"mae_{o}": v for o, v in zip(names, m["mae"], strict=True)})
            row["epochs"] = sur.info.epochs
            rows.append(row)
            bar.update(1)
    bar.close()
    summary = _summary(rows, names)
    k = knee([s["n_train"] for s in summary], [s["total"] for s in summary])
    data = {
        "outputs": list(names),
        "hyper": hyper.to_dict(),
        "n_test": len(Yt),
        "sizes_requested": list(cfg.sizes),
        "summary": summary,
        "knee": k,
        "table1_design_ok": design.head(loop.n_initial).n_ok,
        "table1_design": loop.n_initial,
        "csv": {"": summary, "fits": rows},
    }
    plot_datasize(data, study.figure("datasize"))
    return data
