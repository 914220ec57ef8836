"""Run a schedule design: one robust design per node, the schedule file, its verification.

:func:`design_schedule` is what ``python -m sbo.optimize --schedule`` runs
(:mod:`sbo.landing.schedule_design` defines the nodes and their days). Under ``--out``:

* ``node-<i>-<j>/``: the node's own robust run (its store, ``results.json``, ``report.md``);
  ``node.json`` there marks it finished (written last, atomically): ``--resume`` skips a finished
  node, continues the one that was running and starts the others, so a killed design resumes
  exactly;
* ``schedule.toml``: the schedule of the nodes' best i-loads (:class:`ILoadSchedule` file form);
* ``verify/``: the Monte Carlo of the schedule on the run's days until decided
  (``python -m sbo.montecarlo --schedule``), when ``--verify-schedule N`` > 0;
* ``results.json`` (``"schedule"``: nodes, i-loads, per-node loss and verdict;
  ``"verification"``: the verdict by cell) and ``report.md``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from cli_common import fail
from sbo.config import ConfigError
from sbo.landing.schedule import ILoadSchedule
from sbo.landing.schedule_design import NodeSpec, base_table, node_grid, node_specs
from sbo.landing.schedule_verify import closing_line, verify_seed

__all__ = ["design_schedule", "node_plan", "prepare"]

PROG = "sbo.optimize"


def prepare(plan: Any) -> tuple[tuple[tuple[float, ...], ...], list[NodeSpec]]:
    """The node grid and every node's spec; a :class:`ConfigError` for bad nodes."""
    from sbo.landing.robust import load_dispersions

    dispersions = load_dispersions(plan.robust)
    nodes = node_grid(plan.schedule, dispersions)
    base = base_table(plan.robust)
    specs = node_specs(plan.schedule, base, dispersions, nodes, plan.robust, plan.run.seed)
    return nodes, specs


def node_plan(plan: Any, spec: NodeSpec, resume: bool) -> Any:
    """The single robust run of one node (its own out, seeds and days)."""
    robust = dataclasses.replace(
        plan.robust, dispersions=dict(spec.dispersions), seed=spec.robust_seed
    )
    run = dataclasses.replace(
        plan.run, out=str(Path(plan.run.out) / spec.name), seed=spec.run_seed, store=""
    )
    loop = plan.loop.replace(seed=spec.run_seed)
    return dataclasses.replace(
        plan, run=run, loop=loop, robust=robust, schedule=None, resume=resume
    )


def design_schedule(plan: Any, run_plan: Callable[[Any], int]) -> int:
    """Design, write and verify the schedule of ``plan``; returns the exit code."""
    t0 = time.perf_counter()
    out = Path(plan.run.out)
    try:
        nodes, specs = prepare(plan)
        out.mkdir(parents=True, exist_ok=True)
        if plan.overwrite:
            for spec in specs:
                (out / spec.name / "node.json").unlink(missing_ok=True)
            shutil.rmtree(out / "verify", ignore_errors=True)
        done = {s.name: _finished(out, s, plan.resume) for s in specs}
    except (ConfigError, OSError) as exc:
        return fail(PROG, exc)
    for k, spec in enumerate(specs):
        if done[spec.name] is not None:
            print(f"{PROG}: {spec.name} {_where(plan, spec)}: finished, not re-run")
            continue
        print(f"{PROG}: {spec.name} ({k + 1}/{len(specs)}) {_where(plan, spec)}")
        started = (out / spec.name / "store.sqlite").exists()
        code = run_plan(node_plan(plan, spec, resume=plan.resume and started))
        if code != 0:
            if code == 130:
                print(f"{PROG}: schedule design interrupted at {spec.name}; continue with --resume")
            return code
        done[spec.name] = _mark_finished(out, spec)
    sets = {s.point: [done[s.name]["iloads"][n] for n in _names()] for s in specs}
    source = {
        "designed_by": "python -m sbo.optimize --schedule",
        "robust_n": plan.robust.n,
        "statistic": plan.robust.statistic,
        "requirements": plan.robust.requirements,
        "seed": plan.run.seed,
    }
    schedule = ILoadSchedule.from_sets(plan.schedule.variables, nodes, sets, source)
    (out / "schedule.toml").write_text(schedule.to_toml())
    verification = None
    if plan.schedule.verify_flights > 0:
        from sbo.landing.schedule_verify import verify_schedule

        try:
            verification = verify_schedule(plan, out)
        except ConfigError as exc:
            return fail(PROG, exc)
        if verification is None:
            return 130
    doc = _results(plan, schedule, specs, done, verification, time.perf_counter() - t0)
    (out / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
    from sbo.landing.schedule_verify import report_markdown

    (out / "report.md").write_text(report_markdown(doc))
    print(f"{PROG}: {closing_line(doc)}")
    print(f"{PROG}: report: {out / 'report.md'}; schedule: {out / 'schedule.toml'}")
    return 0


def _names() -> tuple[str, ...]:
    from alip import ILoads

    return tuple(ILoads.names())


def _where(plan: Any, spec: NodeSpec) -> str:
    return ", ".join(f"{v} {x:g}" for v, x in zip(plan.schedule.variables, spec.point, strict=True))


def _finished(out: Path, spec: NodeSpec, resume: bool) -> dict[str, Any] | None:
    """The node's ``node.json`` when it finished (only read on ``--resume``; a node finished
    with other settings is refused)."""
    path = out / spec.name / "node.json"
    if not path.exists():
        return None
    if not resume:
        raise ConfigError(
            f"{out / spec.name} holds a finished node; pass --resume to continue the design or "
            "--overwrite to start over"
        )
    doc = json.loads(path.read_text())
    if doc.get("spec") != spec.to_dict():
        raise ConfigError(
            f"--resume: {spec.name} was designed with other nodes, days or seeds; "
            "use --overwrite to start over"
        )
    return doc


def _mark_finished(out: Path, spec: NodeSpec) -> dict[str, Any]:
    """Read the node run's ``results.json`` and write its ``node.json`` (atomically)."""
    res = json.loads((out / spec.name / "results.json").read_text())
    best, nominal = res.get("best") or {}, res.get("nominal") or {}
    verification = res.get("extra", {}).get("verification") or {}
    doc = {
        "spec": spec.to_dict(),
        "iloads": best.get("inputs"),
        "loss": best.get("loss"),
        "nominal_loss": nominal.get("loss"),
        "verdict": verification.get("status", "not verified"),
        "n_evaluations": res.get("n_evaluations"),
    }
    if doc["iloads"] is None:
        raise ConfigError(f"{spec.name}: the node's run has no successful design")
    tmp = out / spec.name / "node.json.tmp"
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    os.replace(tmp, out / spec.name / "node.json")
    return doc


def _results(
    plan: Any, schedule: ILoadSchedule, specs: list[NodeSpec], done: dict, verification: Any,
    wall_s: float,
) -> dict[str, Any]:  # fmt: skip
    from twin.version import source_state

    rows = []
    for s in specs:
        d = done[s.name]
        rows.append(
            {
                "name": s.name,
                "point": dict(zip(plan.schedule.variables, s.point, strict=True)),
                "iloads": d["iloads"],
                "loss": d["loss"],
                "nominal_loss": d["nominal_loss"],
                "verdict": d["verdict"],
                "n_evaluations": d["n_evaluations"],
            }
        )
    return {
        "schedule": {**schedule.to_dict(), "nodes_designed": rows, "file": "schedule.toml"},
        "robust": plan.robust.to_dict(),
        "verification": verification,
        "wall_s": wall_s,
        "verify_seed": verify_seed(plan),
        **source_state(),
    }
