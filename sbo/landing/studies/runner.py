"""Run the analyses in order, time them, and write the results section of docs/RESULTS.md.

:data:`ANALYSES` names every analysis in the order ``make studies`` runs them (each pulls what it
needs from the ones before through :meth:`~sbo.landing.studies.context.Study.need`). :func:`run_studies`
runs the requested ones (all by default), records the wall times in ``run.json`` and renders
the markdown section (:mod:`sbo.landing.studies.report`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from sbo.landing.studies.accuracy import run_accuracy, run_epochs
from sbo.landing.studies.config import StudyConfig
from sbo.landing.studies.context import Study, StudyProblems
from sbo.landing.studies.datasize import run_datasize
from sbo.landing.studies.landscape import run_landscape, run_paths
from sbo.landing.studies.provenance import provenance
from sbo.landing.studies.redesign import run_table2
from sbo.landing.studies.report import render_section, splice
from sbo.landing.studies.runs import run_history, run_table1
from sbo.landing.studies.sensitivity import run_sensitivity
from sbo.landing.studies.shared import run_data

__all__ = ["ANALYSES", "run_studies"]

#: every analysis, in run order: name -> ``run(study) -> dict``
ANALYSES: dict[str, Callable[[Study], dict]] = {
    "data": run_data,
    "table1": run_table1,
    "datasize": run_datasize,
    "accuracy": run_accuracy,
    "epochs": run_epochs,
    "sensitivity": run_sensitivity,
    "landscape": run_landscape,
    "paths": run_paths,
    "table2": run_table2,
    "history": run_history,
}


def run_studies(
    config: StudyConfig,
    problems: StudyProblems,
    out: Path,
    store_path: Path,
    *,
    only: Sequence[str] | None = None,
    workers: int = 1,
    progress: bool = False,
    command: str = "",
    results: Path | None = None,
) -> dict[str, Any]:
    """Run the analyses ``only`` (default: all) and render their markdown.

    Parameters
    ----------
    config : StudyConfig
        Budgets (:meth:`StudyConfig.smoke` for a run of seconds).
    problems : StudyProblems
        Still-air and perturbed simulations.
    out : Path
        Where the JSON, CSV and PNG files go; also ``studies.md`` (the section) and ``run.json``.
    store_path : Path
        SQLite store of the study's simulations (resumes).
    only : sequence of str, optional
        Analyses to (re)compute; others they depend on are read from their JSON when it matches.
    workers : int
        Parallel simulations.
    progress : bool
        tqdm progress bars.
    command : str
        Recorded in every JSON.
    results : Path, optional
        A markdown file (docs/RESULTS.md) whose studies section is replaced by the new one.

    Returns
    -------
    dict
        ``run.json``: wall time in total and per analysis, workers, command, provenance.
    """
    names = list(ANALYSES) if not only else list(only)
    unknown = [n for n in names if n not in ANALYSES]
    if unknown:
        raise ValueError(f"unknown analyses {unknown}; known: {', '.join(ANALYSES)}")
    study = Study(
        config,
        problems,
        out,
        store_path,
        ANALYSES,
        workers=workers,
        progress=progress,
        command=command,
    )
    t0 = time.perf_counter()
    try:
        for name in names:
            if name not in study.walls:
                study.run(name)
    finally:
        study.close()
    info = {
        "wall_s": time.perf_counter() - t0,
        "walls_s": study.walls,
        "analyses": names,
        "complete": names == list(ANALYSES),
        "workers": workers,
        "source": provenance(problems.still, command),
    }
    if info["complete"]:
        (Path(out) / "run.json").write_text(json.dumps(info, indent=1) + "\n")
    render(Path(out), results)
    return info


def redraw(docs: dict[str, dict[str, Any]], out: Path) -> None:
    """Draw every figure again from the analyses' JSON documents (by name)."""
    from sbo.landing.studies import plots_design as pd
    from sbo.landing.studies import plots_model as pm

    d = {k: v["data"] for k, v in docs.items()}
    draw = {
        "data": lambda: pd.plot_data(d["data"], out / "data.png"),
        "table1": lambda: pd.plot_inputs(d["table1"]["inputs"], out / "table1.png"),
        "datasize": lambda: pm.plot_datasize(d["datasize"], out / "datasize.png"),
        "accuracy": lambda: pm.plot_accuracy(d["accuracy"], out / "accuracy.png"),
        "epochs": lambda: pm.plot_epochs(d["epochs"], out / "epochs.png"),
        "sensitivity": lambda: pm.plot_sensitivity(d["sensitivity"], out / "sensitivity.png"),
        "landscape": lambda: pd.plot_landscape(d["landscape"], out / "landscape.png"),
        "paths": lambda: pd.plot_paths(d["paths"], d["landscape"], out / "paths.png"),
        "table2": lambda: pd.plot_redesign(d["table2"], out / "table2.png"),
        "history": lambda: pd.plot_history(d["history"]["runs"], out / "history.png"),
    }
    for name, fn in draw.items():
        if name in d and (name != "paths" or "landscape" in d):
            fn()


def render(out: Path, results: Path | None = None, *, figures: bool = False) -> str:
    """Render ``studies.md`` from the JSON files in ``out`` (and, with ``figures``, draw the
    figures again); splice it into ``results``."""
    docs = {}
    for name in ANALYSES:
        path = out / f"{name}.json"
        if path.exists():
            docs[name] = json.loads(path.read_text())
    run_path = out / "run.json"
    run_info = json.loads(run_path.read_text()) if run_path.exists() else None
    if figures:
        redraw(docs, out)
    base = results.parent if results is not None else out
    section = render_section(docs, run_info, out, base)
    (out / "studies.md").write_text(section)
    if results is not None:
        splice(results, section)
    return section
