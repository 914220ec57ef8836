"""The landing sections of the run report: ALIP references and twin flights of the nominal and
the optimised i-loads.

:func:`trajectory_section` is the run report's case section for the landing problem
(:func:`sbo.report.run_report.write_report`, ``case_section``): ``trajectories.png`` and
``trajectories.csv`` (:func:`plot_trajectories`: altitude and speed against downrange, sink rate
near touchdown, speedbrake) and the touchdown table against the objective's targets.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from sbo.report.figures import CASE_COLOURS, csv_text, figure_unchanged, new_figure
from sbo.report.text import ReportContext, unit_of
from sbo.report.text import fmt as _fmt
from sbo.result import Result

__all__ = ["TRAJECTORY_FIELDS", "plot_trajectories", "touchdown_lines", "trajectory_section"]

#: Columns of ``trajectories.csv`` (one row per sample; ``case`` is nominal/optimised, ``source``
#: alip (the reference) or twin (the flight)).
TRAJECTORY_FIELDS = ("case", "source", "x_ft", "t_s", "h_ft", "keas", "sink_fps", "speedbrake_deg")
_NEAR_TOUCHDOWN_FT = 150.0  # the sink-rate panel shows heights below this, ft


def _series(traj: Any, part: str) -> dict:
    return getattr(traj, part) or {}


def _trajectory_key(trajectories: Mapping[str, Any], targets: Mapping[str, float]) -> str:
    """A cheap fingerprint of the flights (status, outputs, ends of every series)."""
    parts = []
    for case, t in trajectories.items():
        ends = {
            f"{part}.{k}": (len(v), float(v[0]), float(v[-1])) if len(v) else (0,)
            for part in ("reference", "flight")
            for k, v in _series(t, part).items()
        }
        parts.append((case, t.status, sorted(t.outputs.items()), sorted(ends.items())))
    return repr((parts, sorted(targets.items())))


def plot_trajectories(
    trajectories: Mapping[str, Any],
    out_dir: Path,
    cache: dict | None = None,
    targets: Mapping[str, float] | None = None,
) -> tuple[Path, Path]:
    """``trajectories.png`` + ``trajectories.csv``: ALIP references and twin flights overlaid.

    Parameters
    ----------
    trajectories : mapping of str to Trajectory
        ``{"nominal": ..., "optimised": ...}`` (:class:`sbo.landing.Trajectory`-like: ``status``,
        ``outputs``, ``reference`` and ``flight`` dicts of arrays; x ft, h ft, KEAS, sink rate
        ft/s positive down, speedbrake deg).
    out_dir : Path
        Where both files go.
    cache : dict, optional
        See the module docstring.
    targets : mapping of str to float, optional
        Objective targets: ``sink_rate_fps`` is drawn as a line on the sink-rate panel.
    """
    from matplotlib.ticker import MaxNLocator

    targets = dict(targets or {})
    png, csv_path = out_dir / "trajectories.png", out_dir / "trajectories.csv"
    titles = {c: f"{c}: {t.status}" for c, t in trajectories.items()}
    if figure_unchanged(cache, "trajectories", _trajectory_key(trajectories, targets), png):
        return png, csv_path
    rows = []
    for case, traj in trajectories.items():
        for source, part in (("alip", "reference"), ("twin", "flight")):
            s = _series(traj, part)
            n = len(s.get("x_ft", ()))
            rows += [
                [case, source, *(float(s[c][i]) for c in TRAJECTORY_FIELDS[2:])] for i in range(n)
            ]
    csv_path.write_text(csv_text(TRAJECTORY_FIELDS, rows))
    fig = new_figure(11, 7.2)
    ax = fig.subplots(2, 2)
    # fixed margins: constrained or tight layout would double the drawing time of a refresh
    fig.subplots_adjust(left=0.07, right=0.985, top=0.9, bottom=0.075, hspace=0.32, wspace=0.2)
    panels = (
        (ax[0, 0], "h_ft", "main-gear height (ft)", "altitude"),
        (ax[0, 1], "keas", "equivalent airspeed (KEAS)", "speed"),
        (ax[1, 0], "sink_fps", "sink rate (ft/s, positive down)", "sink rate near touchdown"),
        (ax[1, 1], "speedbrake_deg", "speedbrake (deg)", "speedbrake"),
    )
    for a, col, ylabel, title in panels:
        for case, traj in trajectories.items():
            colour = CASE_COLOURS.get(case, None)
            for part, style, what in (("reference", "--", "ALIP"), ("flight", "-", "twin")):
                s = _series(traj, part)
                if not len(s.get("x_ft", ())):
                    continue
                x, y = s["x_ft"], s[col]
                if col == "sink_fps":
                    m = s["h_ft"] <= _NEAR_TOUCHDOWN_FT
                    x, y = x[m], y[m]
                a.plot(x, y, style, color=colour, lw=1.0 if part == "reference" else 1.4,
                       label=f"{case} {what}")  # fmt: skip
            sink = traj.outputs.get("sink_rate_fps", math.nan)
            if col == "sink_fps" and math.isfinite(sink):
                x_td = traj.outputs.get("downrange_ft", math.nan)
                a.plot([x_td], [sink], "o", color=colour, ms=6,
                       label=f"{case} touchdown {sink:.2f} ft/s")  # fmt: skip
        if col == "sink_fps" and "sink_rate_fps" in targets:
            target = targets["sink_rate_fps"]
            a.axhline(target, ls=":", color="0.3", lw=1, label=f"target {target:g} ft/s")
        a.xaxis.set_major_locator(MaxNLocator(7))  # -35000 ... 5000 ft: no crowded labels
        a.set_xlabel("downrange x (ft, threshold at 0)")
        a.set_ylabel(ylabel)
        a.set_title(title)
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=8)
    ax[1, 0].legend(fontsize=8)
    fig.suptitle("ALIP reference (dashed) and twin flight (solid): " + ", ".join(titles.values()))
    fig.savefig(png)
    return png, csv_path


def touchdown_lines(trajectories: Mapping[str, Any], targets: Mapping[str, float]) -> list[str]:
    """Markdown table: each flown case's status and touchdown outputs against the targets."""
    names = list(next(iter(trajectories.values())).outputs)
    head = [f"{n} ({unit_of(n)})" if unit_of(n) else n for n in names]
    lines = ["| flight | status | " + " | ".join(head) + " |", "|---|---|" + "---:|" * len(names)]
    lines.append("| target | | " + " | ".join(_fmt(targets.get(n)) for n in names) + " |")
    for case, t in trajectories.items():
        cells = " | ".join(_fmt(t.outputs.get(n)) for n in names)
        lines.append(f"| {case} | {t.status} | {cells} |")
    return lines


def trajectory_section(
    trajectories: Mapping[str, Any], result: Result, context: ReportContext, out: Path, cache
) -> list[str]:
    """The report's trajectory section (:data:`sbo.report.run_report.CaseSection`): the figure,
    the touchdown table against the targets, and the context's note."""
    if not trajectories:
        return []
    targets = {**context.flight_targets, **result.targets}
    png, _ = plot_trajectories(trajectories, out, cache, targets)
    return [
        "## Trajectories: nominal and optimised",
        "",
        "ALIP's reference (dashed) and the twin's flight of it (solid), for the nominal and the "
        "optimised inputs: altitude, speed, sink rate below "
        "150 ft and speedbrake against downrange (threshold at x = 0).",
        "",
        f"![trajectories]({png.name})",
        "",
        *touchdown_lines(trajectories, targets),
        "",
        "Numbers: `trajectories.csv` (case, source alip/twin, x, t, h, KEAS, sink rate, "
        "speedbrake).",
        "",
        *([context.note, ""] if context.note else []),
    ]
