"""Run report: ``report.md`` (the paper's Table I form) and the best-loss-over-iterations plot.

Every plot is a PNG written next to a CSV with the same numbers.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from sbo.result import Result

__all__ = ["plot_best_loss", "table_one", "write_history_csv", "write_report"]


def _fmt(v: float | None, digits: int = 4) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"


def table_one(result: Result) -> str:
    """Markdown table: target / nominal / optimised, each output and the loss."""
    names = list(result.targets)
    head = "| | " + " | ".join(names) + " | loss |"
    rule = "|---|" + "---:|" * (len(names) + 1)
    rows = [
        head,
        rule,
        "| target | " + " | ".join(_fmt(result.targets[n]) for n in names) + " | 0 |",
    ]
    for label, point in (("nominal", result.nominal), ("optimised", result.best)):
        if point is None:
            rows.append(f"| {label} | " + " | ".join("—" for _ in names) + " | — |")
            continue
        outs = point.outputs or {}
        cells = " | ".join(_fmt(outs.get(n)) for n in names)
        status = "" if point.status == "ok" else f" ({point.status})"
        rows.append(f"| {label}{status} | {cells} | {_fmt(point.loss)} |")
    return "\n".join(rows)


def write_history_csv(result: Result, path: Path) -> Path:
    """Per-iteration history as CSV."""
    fields = [
        "iteration",
        "key",
        "status",
        "loss",
        "best_loss",
        "predicted_loss",
        "train_s",
        "search_s",
        "simulate_s",
        "tune_s",
        "val_mae",
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for h in result.history:
            d = h.to_dict()
            d["val_mae"] = ";".join(f"{v:.6g}" for v in h.val_mae)
            w.writerow([d[f] for f in fields])
    return path


def plot_best_loss(result: Result, out_dir: Path) -> tuple[Path, Path]:
    """``best_loss.png`` and ``best_loss.csv``: best real loss (and queried loss) per iteration.

    Iteration 0 on the plot is the state after the initial design; iteration ``i`` >= 1 is after
    the ``i``-th surrogate query. The nominal loss is drawn as a horizontal reference.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    init_best = result.extra.get("initial_best_loss")
    init_best = math.nan if init_best is None else float(init_best)
    rows = [(0, math.nan, init_best)]
    rows += [(h.iteration + 1, h.loss, h.best_loss) for h in result.history]
    csv_path = out_dir / "best_loss.csv"
    with open(csv_path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["iteration", "queried_loss", "best_loss"])
        w.writerows(rows)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=120)
    it = [r[0] for r in rows]
    ax.step(it, [r[2] for r in rows], where="post", label="best so far", color="C0")
    ax.plot(
        it[1:],
        [r[1] if math.isfinite(r[1]) else math.nan for r in rows[1:]],
        "o",
        ms=4,
        color="C1",
        label="queried point",
    )
    if result.nominal is not None and math.isfinite(result.nominal.loss):
        ax.axhline(result.nominal.loss, ls="--", color="0.5", label="nominal")
    finite = [v for r in rows for v in r[1:] if math.isfinite(v)]
    if finite and min(finite) > 0:
        ax.set_yscale("log")  # one bad query must not flatten the best-so-far curve
    ax.set_xlabel("iteration (0 = after initial design)")
    ax.set_ylabel("objective loss")
    ax.set_title(f"best loss over iterations ({result.stop_reason})")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    png_path = out_dir / "best_loss.png"
    fig.savefig(png_path)
    plt.close(fig)
    return png_path, csv_path


def write_report(result: Result, out_dir: str | Path, title: str = "SBO run") -> Path:
    """Write ``report.md``, ``best_loss.png/.csv`` and ``history.csv`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png, _ = plot_best_loss(result, out)
    write_history_csv(result, out / "history.csv")
    red = result.reduction
    lines = [
        f"# {title}",
        "",
        "## Table I form: target / nominal / optimised",
        "",
        table_one(result),
        "",
        f"- loss reduction vs nominal: {_fmt(100 * red, 3) + ' %' if red is not None else '—'}",
        f"- best found at: `{result.best.key if result.best else '—'}`",
        f"- evaluations: {result.n_evaluations} (initial design {result.n_initial}, "
        f"iterations {result.iterations}, failed {result.n_failed})",
        f"- stop reason: {result.stop_reason}",
        f"- surrogate hyper-parameters: {result.hyper or 'defaults'}",
        f"- failed evaluations in training: {result.extra.get('failure_policy', 'exclude')}",
        "",
        "## Best loss over iterations",
        "",
        f"![best loss]({png.name})",
        "",
        "Numbers: `best_loss.csv`; per-iteration details (surrogate validation MAE, wall times of",
        "train / search / simulate): `history.csv`; every evaluation: `evaluations.csv`.",
        "",
    ]
    if result.best is not None:
        lines += ["## Optimised inputs", "", "| input | nominal | optimised |", "|---|---:|---:|"]
        nom = result.nominal.inputs if result.nominal else {}
        for k, v in result.best.inputs.items():
            lines.append(f"| {k} | {_fmt(nom.get(k), 6)} | {_fmt(v, 6)} |")
        lines.append("")
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
