"""A designed schedule's verification per band, and the design's report.

:func:`verify_schedule` flies ``OUT/schedule.toml`` through ``python -m sbo.montecarlo
--schedule ... --until-decided`` on the run's day set (not the nodes' neighbourhoods: every day,
each with the i-loads for its weight and forecast headwind) into ``OUT/verify/``, at most
``--verify-schedule`` flights, and returns its ``verdict_by_cell``
(:mod:`sbo.landing.montecarlo.by_cell`) with the count of cells per verdict.
:func:`report_markdown` is the design's ``report.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sbo.config import ConfigError
from sbo.seeds import derive_seed

__all__ = [
    "closing_line",
    "monte_carlo_argv",
    "report_markdown",
    "verify_schedule",
    "verify_seed",
]

#: Flights per look of the verification (at most its cap).
VERIFY_BATCH = 500
_STATUSES = ("demonstrated", "violated", "undecided")


def monte_carlo_argv(plan: Any, out: Path, resume: bool) -> list[str]:
    """The ``python -m sbo.montecarlo`` arguments of the verification."""
    n = plan.schedule.verify_flights
    argv = [
        "--schedule", str(out / "schedule.toml"),
        "--n", str(n),
        "--until-decided",
        "--batch-flights", str(min(VERIFY_BATCH, n)),
        "--requirements", plan.robust.requirements or "default",
        "--seed", str(verify_seed(plan)),
        "--turbulence", plan.robust.turbulence,
        "--workers", str(plan.run.workers),
        "--out", str(out / "verify"),
        "--quiet",
    ]  # fmt: skip
    spec = plan.robust.dispersions
    if spec:
        path = spec
        if not isinstance(spec, str):  # an inline table: written for the Monte Carlo
            from sbo.landing.schedule import _toml_value

            path = str(out / "verify-dispersions.toml")
            lines = ["[dispersions]"]
            for k, v in spec.items():
                if isinstance(v, dict):
                    body = ", ".join(f"{a} = {_toml_value(b)}" for a, b in v.items())
                    lines.append(f"{k} = {{ {body} }}")
                else:
                    lines.append(f"{k} = {_toml_value(v)}")
            Path(path).write_text("\n".join(lines) + "\n")
        argv += ["--dispersions", path]
    if plan.run.aero:
        argv += ["--aero", plan.run.aero]
    if resume:
        argv.append("--resume")
    return argv


def verify_schedule(plan: Any, out: Path) -> dict[str, Any] | None:
    """Fly the schedule (module docstring); None when interrupted. A finished verification
    (``verify/summary.json``) is read, not re-flown."""
    from sbo.landing.montecarlo.cli import main as monte_carlo

    summary = out / "verify" / "summary.json"
    if not summary.exists():
        resume = plan.resume and (out / "verify" / "store.sqlite").exists()
        print(f"sbo.optimize: verifying the schedule: at most {plan.schedule.verify_flights} "
              "flights until decided")  # fmt: skip
        code = monte_carlo(monte_carlo_argv(plan, out, resume))
        if code == 130:
            return None
        if code != 0:
            raise ConfigError(f"the schedule's verification failed (exit {code}); see {summary}")
    s = json.loads(summary.read_text())
    by_cell = s.get("verdict_by_cell", {})
    counts = {k: sum(1 for d in by_cell.values() if d["overall"] == k) for k in _STATUSES}
    return {
        "n_flights": s["n"],
        "overall": s["verdict"].get("overall"),
        "verdict_by_cell": by_cell,
        "counts": counts,
        "dir": "verify",
    }


def report_markdown(doc: dict[str, Any]) -> str:
    """The design's ``report.md``: the node i-loads table and the verdict by cell."""
    from sbo.landing.montecarlo.by_cell import cell_table_markdown

    sched = doc["schedule"]
    rows = sched["nodes_designed"]
    variables = sched["variables"]
    names = list(rows[0]["iloads"])
    lines = [
        "# I-load schedule design",
        "",
        closing_line(doc) + f"; wall time {doc['wall_s']:.0f} s.",
        "",
        f"Robust design per node: N = {doc['robust']['n']} flights per query, statistic "
        f"{doc['robust']['statistic']}, requirements "
        f"{doc['robust']['requirements'] or 'none (unconstrained)'}. The schedule file is "
        "`schedule.toml`; every node's run is in its `node-<i>-<j>/` directory.",
        "",
        "## Node i-loads",
        "",
        "| " + " | ".join(["i-load", *(r["name"] for r in rows)]) + " |",
        "|---|" + "---:|" * len(rows),
    ]
    for v in variables:
        lines.append(f"| *{v}* | " + " | ".join(f"{r['point'][v]:g}" for r in rows) + " |")
    for n in names:
        lines.append(f"| {n} | " + " | ".join(f"{r['iloads'][n]:.4g}" for r in rows) + " |")
    for label, key in (("loss", "loss"), ("nominal loss", "nominal_loss")):
        vals = (f"{r[key]:.4g}" if r[key] is not None else "n/a" for r in rows)
        lines.append(f"| **{label}** | " + " | ".join(vals) + " |")
    lines.append("| **verdict** | " + " | ".join(r["verdict"] for r in rows) + " |")
    v = doc.get("verification")
    lines += ["", "## Verification by schedule cell", ""]
    if not v:
        lines.append("Not verified (`--verify-schedule 0`).")
    else:
        lines += [
            f"{v['n_flights']} Monte Carlo flights of the schedule on the run's day set, until "
            f"decided (`verify/`); overall **{v['overall']}**. A cell's flights are the days "
            "whose weight and forecast headwind fall in it.",
            "",
            cell_table_markdown(v["verdict_by_cell"]),
        ]
    return "\n".join(lines) + "\n"


def verify_seed(plan: Any) -> int:
    """Seed of the verification's draws (derived: other days than every node's)."""
    return derive_seed(plan.run.seed, 0, "schedule-verify") % 2**31


def closing_line(doc: dict[str, Any]) -> str:
    """``schedule of K nodes designed ...; verification: a demonstrated, b violated, ...``."""
    rows = doc["schedule"]["nodes_designed"]
    losses = ", ".join(f"{r['loss']:.3g}" for r in rows if r["loss"] is not None)
    line = f"schedule of {len(rows)} nodes designed (node losses {losses})"
    v = doc.get("verification")
    if not v:
        return line + "; not verified (--verify-schedule 0)"
    c = v["counts"]
    return (
        f"{line}; verification ({v['n_flights']} flights): {c['demonstrated']} cells "
        f"demonstrated, {c['violated']} violated, {c['undecided']} undecided"
    )
