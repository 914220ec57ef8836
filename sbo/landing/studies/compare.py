"""Where the study agrees with the paper, with numbers: one row per analysis.

The paper: E. Ruff, R. Russell, M. Stoeckle, P. Miotto and J. P. How, "Surrogate Neural Networks
for Efficient Simulation-based Trajectory Planning Optimization". Its claims are quoted as
:data:`PAPER`; :func:`agreement_rows` states ours next to them and a verdict computed from the
numbers (``agrees``, ``partly``, ``differs``), so a regenerated RESULTS.md cannot keep a verdict
its numbers no longer support.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["PAPER", "agreement_rows", "fmt"]

#: The paper's findings, one per analysis.
PAPER: dict[str, str] = {
    "datasize": "diminishing returns past ~400 training points (Fig. 2)",
    "accuracy": "mostly accurate with a few outliers; sink rate the hardest output (Fig. 3)",
    "epochs": "all outputs converge to a low loss relative to their range, e.g. sink rate "
    "under 0.2 ft/s on a 0-5 ft/s range (Fig. 4)",
    "sensitivity": "landing velocity and flare radius the two most important inputs (Fig. 5)",
    "landscape": "measured landscape's loss scale and gradients match the surrogate's (Figs. 6-7)",
    "paths": "start vectors travel downhill and stay inside the bounds (Fig. 7)",
    "history": "goal reached after 10 queries (Fig. 8)",
    "table1": "loss 0.24 -> 0.11 (Table I; the text says 74 % lower)",
    "table2": "previous optimum lands too softly (sink 1.21 vs 2.00 ft/s); re-design 0.51 -> 0.17 "
    "(Table II)",
}

SHORT = {
    "sink_rate_fps": "sink rate",
    "horizontal_velocity_kt": "velocity",
    "downrange_ft": "downrange",
}
PAPER_TOP2 = {"v_land_keas", "r_flare_ft"}


def fmt(v: Any, digits: int = 3) -> str:
    """A number for a table (``n/a`` for None or non-finite)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if isinstance(v, int):
        return f"{v:,}"
    return f"{v:.{digits}g}"


def _datasize(d: dict[str, Any]) -> tuple[str, str]:
    s = {r["n_train"]: r["total"] for r in d["summary"]}
    knee = d.get("knee")
    sizes = sorted(s)
    ours = f"knee at {fmt(knee)} successful flights; total " + ", ".join(
        f"{fmt(s[n])} at {n}" for n in sizes
    )
    if knee is None:
        return ours, "differs"
    return ours, "agrees" if 200 <= knee <= 800 else "differs"


def _accuracy(d: dict[str, Any]) -> tuple[str, str]:
    m, outs = d["metrics"], d["outputs"]
    worst = outs[max(range(len(outs)), key=lambda k: m["nmae"][k])]
    parts = [f"{SHORT.get(o, o)} r = {m['r'][k]:.2f}" for k, o in enumerate(outs)]
    ours = "; ".join(parts) + f"; hardest (largest normalised MAE): {SHORT.get(worst, worst)}"
    return ours, "agrees" if worst == "sink_rate_fps" else "differs"


def _epochs(d: dict[str, Any]) -> tuple[str, str]:
    outs = d["outputs"]
    rel = [
        t / s if s else math.inf
        for t, s in zip(d["test_mae_kept"], d["test_spread_p5_p95"], strict=True)
    ]
    ours = "held-out MAE at the kept epoch " + ", ".join(
        f"{SHORT.get(o, o)} {fmt(d['test_mae_kept'][k])} ({100 * rel[k]:.0f} % of its 5-95 % range)"
        for k, o in enumerate(outs)
    )
    return ours, "agrees" if max(rel) <= 0.1 else ("partly" if min(rel) <= 0.1 else "differs")


def _sensitivity(d: dict[str, Any]) -> tuple[str, str]:
    top = d["ranking"][:2]
    mf = d["model_free_ranking"][:2]
    ours = f"leave-one-out top 2: {', '.join(top)}; model-free top 2: {', '.join(mf)}"
    hit = len(PAPER_TOP2 & set(top))
    return ours, "agrees" if hit == 2 else ("partly" if hit == 1 else "differs")


def _landscape(d: dict[str, Any]) -> tuple[str, str]:
    rho = d.get("spearman")
    ours = (
        f"rank correlation predicted/measured over the grid's landing cells {fmt(rho, 2)}; "
        f"{100 * d['feasible_share']:.0f} % of the cells land; measured min {fmt(d['measured_min'])},"
        f" predicted min {fmt(d['predicted_min'])}"
    )
    if rho is None:
        return ours, "differs"
    return ours, "agrees" if rho >= 0.7 else ("partly" if rho >= 0.4 else "differs")


def _paths(d: dict[str, Any]) -> tuple[str, str]:
    ours = (
        f"{100 * d['share_improved']:.0f} % of {d['starts']} starts find a lower point than their "
        f"start (median {100 * d['median_reduction']:.0f} % lower); "
        f"inside the bounds: {'yes' if d['inside_bounds'] else 'no'}; winner predicted "
        f"{fmt(d['winner_predicted'])}, flown {fmt(d['winner_measured'])}"
    )
    ok = d["inside_bounds"] and d["share_improved"] >= 0.9
    return ours, "agrees" if ok else "partly"


def _history(d: dict[str, Any]) -> tuple[str, str]:
    run = d["runs"]["table1"]
    n = len(run["history"])
    ours = f"still air: {run['stop_reason']} after {n} queries"
    red = d["runs"].get("redesign")
    if red:
        ours += f"; re-design: {red['stop_reason']} after {len(red['history'])}"
    if run["stop_reason"] == "goal":
        return ours, "agrees" if n <= 15 else "partly"
    return ours, "differs"


def _table1(d: dict[str, Any]) -> tuple[str, str]:
    red = d.get("reduction")
    nominal = next(r for r in d["rows"] if r["row"] == "nominal")
    best = next(r for r in d["rows"] if r["row"] == "optimised")
    ours = f"loss {fmt(nominal['loss'])} -> {fmt(best['loss'])} ({fmt(100 * red if red is not None else None, 3)} % lower)"
    if red is None:
        return ours, "differs"
    return ours, "agrees" if red >= 0.5 else "partly"


def _table2(d: dict[str, Any]) -> tuple[str, str]:
    rows = {r["row"]: r for r in d["rows"]}
    prev, new = rows["previous"], rows["new (from scratch)"]
    sink = prev.get("sink_rate_fps")
    ours = (
        f"previous optimum: sink {fmt(sink)} ft/s, loss {fmt(prev['loss'])}; re-design from "
        f"scratch {fmt(new['loss'])}"
    )
    if prev["loss"] is None or new["loss"] is None:
        return ours, "differs"
    better = new["loss"] < prev["loss"]
    soft = sink is not None and sink < 2.0
    return ours, "agrees" if better and soft else ("partly" if better else "differs")


_RULES = {
    "datasize": _datasize,
    "accuracy": _accuracy,
    "epochs": _epochs,
    "sensitivity": _sensitivity,
    "landscape": _landscape,
    "paths": _paths,
    "history": _history,
    "table1": _table1,
    "table2": _table2,
}


def agreement_rows(docs: dict[str, dict[str, Any]]) -> list[dict[str, str]]:
    """``{"analysis", "paper", "ours", "verdict"}`` for each analysis with a JSON."""
    out = []
    for name, rule in _RULES.items():
        if name in docs:
            ours, verdict = rule(docs[name]["data"])
            out.append({"analysis": name, "paper": PAPER[name], "ours": ours, "verdict": verdict})
    return out
