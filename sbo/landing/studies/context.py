"""What every analysis works with: :class:`Study` (budgets, problems, store, evaluator, outputs).

An analysis is a function ``run(study) -> dict`` (JSON-serialisable numbers) registered by name
(:mod:`sbo.landing.studies.runner`). :meth:`Study.need` gives the result of another analysis: computed
in this invocation, read back from its JSON when that was written with the same budgets, problem
and simulation version, or computed now. :meth:`Study.save` writes ``<name>.json`` (the numbers
plus provenance: commit, clean tree, simulation version, command, budgets, wall time) and the
CSV tables next to it; the analysis draws ``<name>.png`` from the same numbers.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sbo.config import LoopConfig
from sbo.landing.standin import FailingRegion
from sbo.landing.studies.config import StudyConfig
from sbo.landing.studies.provenance import provenance
from sbo.objective import Objective

__all__ = [
    "PAPER_AERO",
    "PerturbedLandingLike",
    "Study",
    "StudyProblems",
    "analytic_problems",
    "landing_problems",
    "write_csv",
]

#: The paper's second vehicle: drag +11 %, lift -1 %, pitching moment +13 %.
PAPER_AERO = "drag=1.11,lift=0.99,pitch_moment=1.13"


@dataclass(frozen=True)
class StudyProblems:
    """The simulations of the study.

    Attributes
    ----------
    still : Problem
        The vehicle the i-loads are designed for (Table I and analyses 1-7).
    perturbed : Problem
        The changed vehicle of the re-design (Table II).
    perturbation : str
        What changed, for the tables (e.g. :data:`PAPER_AERO`).
    """

    still: Any
    perturbed: Any
    perturbation: str


def landing_problems(aero: str = PAPER_AERO) -> StudyProblems:
    """The landing problem in still air, and with the aero scales ``aero`` flown by the twin."""
    from sbo.landing import build_landing_problem

    return StudyProblems(build_landing_problem(), build_landing_problem(aero=aero), aero)


class PerturbedLandingLike(FailingRegion):
    """Analytic stand-in for an aero change: :class:`~sbo.landing.standin.FailingRegion` with
    every output shifted (sink rate +0.6 ft/s, horizontal velocity -4 kt, downrange -300 ft)."""

    name = "landing-like-perturbed"
    identity_module = "sbo.studies.context"  # defined there when the existing stores were written
    shift = np.array([0.6, -4.0, -300.0])

    def f(self, x: np.ndarray) -> np.ndarray:
        return super().f(x) + self.shift


def analytic_problems() -> StudyProblems:
    """Cheap stand-ins (smoke tests): ``landing-like`` with a failing region, and it shifted."""
    return StudyProblems(FailingRegion(), PerturbedLandingLike(), "outputs shifted")


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    return value


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write dict rows as CSV (columns: the union of keys, in first-seen order)."""
    cols: list[str] = []
    for row in rows:
        cols += [k for k in row if k not in cols]
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for row in rows:
            w.writerow({k: _jsonable(v) for k, v in row.items()})


class Study:
    """Budgets, problems, store and outputs shared by the analyses.

    Parameters
    ----------
    config : StudyConfig
        Budgets.
    problems : StudyProblems
        Still-air and perturbed simulations.
    out : Path
        Output directory (JSON, CSV, PNG).
    store_path : Path
        SQLite store of every simulation of the study (one run per purpose; resumes).
    registry : mapping of str to callable
        The analyses by name (``run(study) -> dict``).
    workers : int
        Parallel simulations (:func:`sbo.evaluators.make_evaluator`).
    progress : bool
        tqdm progress bars.
    command : str
        The command line recorded in every JSON.
    """

    def __init__(
        self,
        config: StudyConfig,
        problems: StudyProblems,
        out: Path,
        store_path: Path,
        registry: Mapping[str, Callable[[Study], dict]],
        *,
        workers: int = 1,
        progress: bool = False,
        command: str = "",
    ) -> None:
        self.config = config
        self.problems = problems
        self.out = Path(out)
        self.store_path = Path(store_path)
        self.registry = dict(registry)
        self.workers = int(workers)
        self.progress = progress
        self.command = command
        self.results: dict[str, dict[str, Any]] = {}
        self.walls: dict[str, float] = {}
        #: objects the analyses share within one invocation (datasets, loop records, models)
        self.cache: dict[str, Any] = {}
        self._evaluator: Any = None
        self.out.mkdir(parents=True, exist_ok=True)
        self.store_path.parent.mkdir(parents=True, exist_ok=True)

    # ------------------------------------------------------------------ resources
    @property
    def evaluator(self) -> Any:
        """The product's evaluator with ``workers`` processes (created on first use)."""
        if self._evaluator is None:
            from sbo.evaluators import make_evaluator

            self._evaluator = make_evaluator(workers=self.workers)
        return self._evaluator

    def close(self) -> None:
        """Stop the evaluator's workers."""
        if self._evaluator is not None:
            self._evaluator.close()
            self._evaluator = None

    def objective(self, problem: Any | None = None) -> Objective:
        """The problem's default objective (the product's)."""
        return (problem or self.problems.still).default_objective()

    def loop_config(self, problem: Any | None = None) -> LoopConfig:
        """The configured loop with the problem's goal tolerances, as ``sbo.optimize`` sets them."""
        cfg = self.config.loop
        tol = getattr(problem or self.problems.still, "default_tolerances", None)
        if cfg.stop.tolerances is None and tol:
            cfg = cfg.replace(stop=dataclasses.replace(cfg.stop, tolerances=dict(tol)))
        return cfg

    @property
    def names(self) -> tuple[str, ...]:
        """Input names of the problem."""
        return tuple(self.problems.still.input_names)

    # ------------------------------------------------------------------ results
    def _valid(self, doc: dict[str, Any]) -> bool:
        src = doc.get("source", {})
        here = provenance(self.problems.still, "")
        return (
            self.store_path.exists()
            and doc.get("config") == _jsonable(self.config.to_dict())
            and src.get("simulation_version") == here["simulation_version"]
            and src.get("problem") == here["problem"]
        )

    def need(self, name: str) -> dict[str, Any]:
        """The numbers of analysis ``name`` (this run's, a matching JSON's, or computed now)."""
        if name in self.results:
            return self.results[name]["data"]
        path = self.out / f"{name}.json"
        if path.exists():
            doc = json.loads(path.read_text())
            if self._valid(doc):
                self.results[name] = doc
                return doc["data"]
        return self.run(name)

    def run(self, name: str) -> dict[str, Any]:
        """Compute analysis ``name`` now (its dependencies as needed) and save it."""
        t0 = time.perf_counter()
        data = self.registry[name](self)
        self.walls[name] = time.perf_counter() - t0
        return self.save(name, data, wall_s=self.walls[name])

    def save(self, name: str, data: dict[str, Any], *, wall_s: float = 0.0) -> dict[str, Any]:
        """Write ``<name>.json`` (numbers + provenance) and the CSV tables in ``data["csv"]``.

        ``data["csv"]`` maps a suffix to a list of rows: ``""`` -> ``<name>.csv``, ``"x"`` ->
        ``<name>_x.csv``; the rows stay in the JSON.
        """
        doc = {
            "analysis": name,
            "source": provenance(self.problems.still, self.command),
            "config": self.config.to_dict(),
            "wall_s": wall_s,
            "data": data,
        }
        doc = _jsonable(doc)
        (self.out / f"{name}.json").write_text(json.dumps(doc, indent=1) + "\n")
        for suffix, rows in data.get("csv", {}).items():
            fname = f"{name}.csv" if not suffix else f"{name}_{suffix}.csv"
            write_csv(self.out / fname, rows)
        self.results[name] = doc
        return doc["data"]

    def figure(self, name: str) -> Path:
        """Path of the PNG of analysis ``name``."""
        return self.out / f"{name}.png"
