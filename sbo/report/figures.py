"""The run report's figures (matplotlib, Agg), each a PNG next to a CSV with the plotted numbers.

* :func:`plot_inputs`: the inputs normalised to their box (0 = lower bound, 1 = upper);
* :func:`plot_accuracy`: the surrogate's held-out MAE per output over the iterations.

Each takes an optional ``cache`` (a dict kept between calls, e.g. across live refreshes of a run):
a figure whose numbers and title are unchanged since the last call with the same cache is not
drawn again.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from sbo.report.text import InputRow, unit_of
from sbo.result import Result

__all__ = [
    "CASE_COLOURS",
    "csv_text",
    "figure_unchanged",
    "new_figure",
    "plot_accuracy",
    "plot_inputs",
]

#: Line colour of each case of a run (the nominal and the optimised point).
CASE_COLOURS = {"nominal": "C0", "optimised": "C3"}


def csv_text(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])
    return buf.getvalue()


def figure_unchanged(cache: dict | None, name: str, key: str, png: Path) -> bool:
    """True when ``cache`` says ``png`` was drawn from ``key`` (and it still exists)."""
    if cache is None:
        return False
    if cache.get(name) == key and png.exists():
        return True
    cache[name] = key
    return False


def new_figure(width_in: float, height_in: float, dpi: int = 100):
    """A matplotlib :class:`~matplotlib.figure.Figure` on the Agg canvas, without pyplot.

    No global pyplot state is touched, so figures can be drawn on a background thread
    (:mod:`sbo.report.live`) and need no closing.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def plot_inputs(
    rows: Sequence[InputRow], at_bound: float, out_dir: Path, cache: dict | None = None
) -> tuple[Path, Path]:
    """``inputs.png`` + ``inputs.csv``: nominal and optimised inputs on [0, 1] of their box.

    Inputs within ``at_bound`` (fraction of the box width) of a bound are drawn in red.
    """
    png, csv_path = out_dir / "inputs.png", out_dir / "inputs.csv"
    header = ("input", "lower", "upper", "nominal", "optimised", "nominal_u", "optimised_u")
    data = [
        [r.name, r.lo, r.hi, r.nominal, r.best, r.nominal_u, r.best_u, r.at_bound] for r in rows
    ]
    text = csv_text((*header, "at_bound"), data)
    if figure_unchanged(cache, "inputs", text, png):
        return png, csv_path
    csv_path.write_text(text)
    width, height = 8.0, 0.34 * len(rows) + 1.5
    fig = new_figure(width, height)
    a = fig.subplots()
    longest = max((len(r.name) + len(unit_of(r.name)) + 3 for r in rows), default=4)
    left = min(0.6, (0.3 + 0.085 * longest) / width)  # room for the tick labels, inches
    fig.subplots_adjust(left=left, right=0.97, top=1 - 0.35 / height, bottom=1.05 / height)
    y = list(range(len(rows)))[::-1]
    a.axvspan(0, at_bound, color="0.9")
    a.axvspan(1 - at_bound, 1, color="0.9")
    a.hlines(y, 0, 1, color="0.75", lw=0.8)
    a.plot([r.nominal_u for r in rows], y, "o", mfc="none", color="C0", label="nominal")
    colours = ["C3" if r.at_bound else "C2" for r in rows]
    a.scatter([r.best_u for r in rows], y, color=colours, zorder=3, label="optimised")
    a.set_yticks(y, [f"{r.name} [{unit_of(r.name)}]" if unit_of(r.name) else r.name for r in rows])
    a.set_xlim(-0.05, 1.05)
    a.set_xlabel(f"(x − lower) / (upper − lower); red: within {100 * at_bound:g} % of a bound")
    a.legend(loc="upper center", bbox_to_anchor=(0.5, -0.55 / (height - 1.4)), ncol=2, fontsize=8)
    a.set_title("inputs against their bounds (grey: within the at-bound margin)")
    fig.savefig(png)
    return png, csv_path


def plot_accuracy(
    result: Result,
    out_dir: Path,
    cache: dict | None = None,
    tolerances: Mapping[str, float] | None = None,
) -> tuple[Path, Path] | None:
    """``accuracy.png`` + ``accuracy.csv``: held-out MAE per output (physical units) per iteration.

    The goal tolerance of an output (``tolerances``) is drawn as a dashed line. Returns None when
    no iteration trained a surrogate.
    """
    tolerances = dict(tolerances or {})
    history = [h for h in result.history if h.val_mae]
    if not history:
        return None
    names = list(result.targets) or [f"y{j}" for j in range(len(history[0].val_mae))]
    names = names[: len(history[0].val_mae)]
    png, csv_path = out_dir / "accuracy.png", out_dir / "accuracy.csv"
    header = ["iteration", *(f"val_mae_{n}" for n in names)]
    data = [[h.iteration, *(float(v) for v in h.val_mae[: len(names)])] for h in history]
    text = csv_text(header, data)
    if figure_unchanged(cache, "accuracy", text + repr(sorted(tolerances.items())), png):
        return png, csv_path
    csv_path.write_text(text)
    fig = new_figure(3.4 * len(names), 2.8)
    axes = fig.subplots(1, len(names))
    fig.subplots_adjust(left=0.22 / len(names), right=0.98, top=0.88, bottom=0.18, wspace=0.4)
    axes = [axes] if len(names) == 1 else list(axes)
    it = [row[0] for row in data]
    for j, (a, name) in enumerate(zip(axes, names, strict=True)):
        a.plot(it, [row[j + 1] for row in data], "o-", ms=3, color=f"C{j}", label="held-out MAE")
        if name in tolerances:
            a.axhline(tolerances[name], ls="--", color="0.4", lw=1, label="goal tolerance")
            a.legend(fontsize=7)
        a.set_title(name, fontsize=9)
        a.set_xlabel("iteration")
        a.set_ylabel(f"held-out MAE ({unit_of(name) or 'output units'})")
        a.set_ylim(bottom=0)
        a.grid(alpha=0.3)
    fig.savefig(png)
    return png, csv_path
