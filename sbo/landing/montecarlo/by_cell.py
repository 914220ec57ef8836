"""The requirements verdict per cell of an i-load schedule (``python -m sbo.montecarlo --schedule``).

A schedule (:class:`sbo.landing.schedule.ILoadSchedule`) is designed for, and verified on, the
bands between its nodes: its cells. Each flight belongs to the cell of its day's known quantities
(:func:`twin.forecast.known_before_approach`: the weight and the *forecast* headwind, not the
flown one), and each cell's flights are judged like the whole run
(:func:`sbo.landing.montecarlo.decide.judge`, the failed-flight rule included) at the overall
verdict's confidence. A cell's ``demonstrated`` holds for that cell at that confidence.

``summary.json`` ``verdict_by_cell``: ``{cell label: doc}``, each doc the cell's ``bounds``
(``{variable: [lo, hi]}``) and the verdict's ``overall`` and
:meth:`~sbo.landing.verdict.Verdict.to_dict` fields; a last entry ``outside`` holds the flights
whose known quantities lie outside the schedule's range, if any.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from sbo.landing.montecarlo.decide import judge
from sbo.landing.montecarlo.summary import Flight
from sbo.landing.requirements import Requirements

__all__ = ["OUTSIDE_CELL", "cell_lines", "cell_table_markdown", "split_by_cell", "verdict_by_cell"]

#: Label of the flights outside the schedule's range.
OUTSIDE_CELL = "outside"


def split_by_cell(schedule: Any, flights: Sequence[Flight]) -> dict[str, list[Flight]]:
    """The flights of each cell (every cell present, in the schedule's order), then
    :data:`OUTSIDE_CELL` if some flight's day lies outside the range."""
    from twin.forecast import known_before_approach

    cells = schedule.cells()
    out: dict[str, list[Flight]] = {c.label: [] for c in cells}
    for f in flights:
        known = known_before_approach(f.draw)
        cell = next((c for c in cells if c.contains(known)), None)
        out.setdefault(OUTSIDE_CELL if cell is None else cell.label, []).append(f)
    return out


def verdict_by_cell(
    schedule: Any,
    requirements: Requirements,
    flights: Sequence[Flight],
    confidence: float,
    seed: int,
    n_boot: int = 1000,
) -> dict[str, dict[str, Any]]:
    """``{cell label: doc}``: the verdict over each cell's flights (module docstring)."""
    bounds = {c.label: {v: list(b) for v, b in c.bounds.items()} for c in schedule.cells()}
    out: dict[str, dict[str, Any]] = {}
    for label, members in split_by_cell(schedule, flights).items():
        v = judge(requirements, members, confidence, seed, n_boot=n_boot)
        out[label] = {"bounds": bounds.get(label), "overall": v.status, **v.to_dict()}
    return out


def cell_table_markdown(by_cell: Mapping[str, Mapping[str, Any]]) -> str:
    """A Markdown matrix: rows the evaluated requirements, columns the cells (with N), cells
    the verdict and k/N; a last row each cell's overall verdict."""
    if not by_cell:
        return ""
    labels = list(by_cell)
    first = by_cell[labels[0]]
    names = [r["name"] for r in first["rows"] if r["status"] != "not evaluated"]
    rows = {lab: {r["name"]: r for r in by_cell[lab]["rows"]} for lab in labels}
    lines = [
        "| requirement | " + " | ".join(f"{lab}, N = {by_cell[lab]['n']}" for lab in labels) + " |",
        "|---|" + "---|" * len(labels),
    ]
    for name in names:
        cells = (f"{rows[lab][name]['status']} {rows[lab][name]['k']}/{rows[lab][name]['n']}"
                 for lab in labels)  # fmt: skip
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append(
        "| overall | " + " | ".join(f"**{by_cell[lab]['overall']}**" for lab in labels) + " |"
    )
    return "\n".join(lines) + "\n"


def cell_lines(by_cell: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """One console line per cell: its N, overall verdict and violated requirements."""
    out = []
    for label, doc in by_cell.items():
        bad = [r["name"] for r in doc["rows"] if r["status"] == "violated"]
        tail = f" [{', '.join(bad)}]" if bad else ""
        out.append(f"schedule cell {label} (N={doc['n']}): {doc['overall']}{tail}")
    return out
