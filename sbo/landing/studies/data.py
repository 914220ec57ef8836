"""The twin evaluations the analyses share, kept in one SQLite store and flown once.

* :func:`fly`: evaluate the tasks of a run that its store does not hold yet (in parallel with the
  product's evaluator), store each outcome as it finishes (:func:`sbo.evaluators.tasks.run_missing`),
  return the run's records by key;
* :func:`grow_sobol`: a scrambled-Sobol sequence flown in chunks until it holds enough
  successful flights (its first points are the Table I run's initial design: the sequence is
  :func:`sbo.search.input_search.sobol` with the loop's seed, and a Sobol prefix does not depend on its length);
* :class:`Dataset`: a run's records as arrays (failed flights keep NaN outputs);
* :class:`ReuseEvaluator`: an evaluator that answers inputs already flown from the store, so
  the Table I loop does not fly its initial design a second time.

Keys: ``design/000000`` (source ``initial``) and ``test/000000`` (source ``baseline``) in the
run ``data``; the other runs name theirs (``grid/005/017``, ``previous``, ...).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sbo.evaluators import Task
from sbo.evaluators.tasks import fixed_record, missing_tasks, run_missing
from sbo.problems.protocol import Outcome
from sbo.search.input_search import sobol
from sbo.store.fingerprint import fingerprint_of
from sbo.store.records import EvaluationRecord
from sbo.store.store import Store

__all__ = [
    "Dataset",
    "ReuseEvaluator",
    "finite_or_none",
    "fly",
    "grow_sobol",
    "read_records",
    "run_fingerprint",
    "status_shares",
]


def run_fingerprint(problem: Any, **extra: Any) -> dict[str, Any]:
    """Fingerprint of a study run: the problem's boxes, its ``fingerprint_extra()`` and ``extra``.

    The landing problem's extra holds the simulation version, so a store written by other ALIP or
    twin code (or another i-load box) is refused instead of mixed.
    """
    own = problem.fingerprint_extra() if hasattr(problem, "fingerprint_extra") else {}
    return fingerprint_of(problem, **own, **extra)


def fly(
    problem: Any,
    store_path: Path,
    run_id: str,
    tasks: Sequence[Task],
    evaluator: Any,
    *,
    fingerprint: dict[str, Any],
    source: str = "baseline",
    progress: bool = False,
    desc: str = "",
) -> list[EvaluationRecord]:
    """Evaluate the ``tasks`` missing from run ``run_id``; every record of the run, by key.

    Each outcome is stored (durably) as soon as it arrives, so an interrupted call resumes.
    """
    from tqdm.auto import tqdm

    with Store(store_path, run_id=run_id, fingerprint=fingerprint) as store:
        todo = missing_tasks(tasks, {r.key for r in store.records()})
        if todo:
            bar = tqdm(total=len(todo), desc=desc or run_id, disable=not progress, leave=False)
            record_of = fixed_record(run_id, source, 0)
            try:
                for _ in run_missing(evaluator, problem, todo, record_of, store=store):
                    bar.update(1)
            finally:
                bar.close()
        return sorted(store.records(), key=lambda r: r.key)


def grow_sobol(
    problem: Any,
    store_path: Path,
    run_id: str,
    evaluator: Any,
    *,
    prefix: str,
    seed: int,
    min_ok: int,
    chunk: int,
    cap: int,
    fingerprint: dict[str, Any],
    source: str,
    progress: bool = False,
) -> list[EvaluationRecord]:
    """Fly the scrambled-Sobol sequence ``sobol(n, bounds, seed)`` in chunks until ``min_ok``
    of its flights succeed (or ``cap`` points); its records ``<prefix>000000...`` in order."""
    bounds = np.asarray(problem.bounds, dtype=float)
    n = 0
    while True:
        n = min(cap, n + chunk)
        X = sobol(n, bounds, seed)
        tasks = [
            Task(key=f"{prefix}{j:06d}", x=tuple(float(v) for v in x)) for j, x in enumerate(X)
        ]
        records = fly(
            problem,
            store_path,
            run_id,
            tasks,
            evaluator,
            fingerprint=fingerprint,
            source=source,
            progress=progress,
            desc=f"{run_id}: {prefix.rstrip('/')} {n}",
        )
        mine = [r for r in records if r.key.startswith(prefix)][:n]
        if sum(r.ok for r in mine) >= min_ok or n >= cap:
            return mine


def read_records(store_path: Path, run_id: str) -> list[EvaluationRecord]:
    """Every record of an existing run, by key (no fingerprint check)."""
    with Store(store_path, run_id=run_id, create=False) as store:
        return sorted(store.records(), key=lambda r: r.key)


@dataclass(frozen=True)
class Dataset:
    """Records as arrays, in key order.

    Attributes
    ----------
    X : ndarray, shape (N, d)
        Inputs, physical units.
    Y : ndarray, shape (N, n)
        Outputs, physical units; NaN rows for failed flights.
    ok : ndarray of bool, shape (N,)
        Successful flights.
    status : tuple of str, length N
        Status of each flight.
    """

    X: np.ndarray
    Y: np.ndarray
    ok: np.ndarray
    status: tuple[str, ...]

    @classmethod
    def of(cls, records: Sequence[EvaluationRecord], n_outputs: int) -> Dataset:
        """The dataset of ``records`` (order kept)."""
        d = len(records[0].inputs) if records else 0
        X = np.asarray([r.inputs for r in records], dtype=float).reshape(-1, d)
        Y = np.full((len(records), n_outputs), np.nan)
        for i, r in enumerate(records):
            if r.ok:
                Y[i] = r.outputs
        ok = np.array([r.ok for r in records], dtype=bool)
        return cls(X, Y, ok, tuple(r.status for r in records))

    def __len__(self) -> int:
        return len(self.X)

    @property
    def n_ok(self) -> int:
        """Successful flights."""
        return int(self.ok.sum())

    def head(self, n: int) -> Dataset:
        """The first ``n`` flights (successful or not)."""
        return Dataset(self.X[:n], self.Y[:n], self.ok[:n], self.status[:n])

    def first_ok(self, n: int) -> tuple[np.ndarray, np.ndarray, int]:
        """The first ``n`` successful flights (X, Y) and the flights it took to get them."""
        idx = np.flatnonzero(self.ok)[:n]
        flown = int(idx[-1]) + 1 if len(idx) else 0
        return self.X[idx], self.Y[idx], flown

    def successful(self) -> tuple[np.ndarray, np.ndarray]:
        """Every successful flight (X, Y)."""
        return self.X[self.ok], self.Y[self.ok]


def status_shares(status: Sequence[str]) -> dict[str, Any]:
    """``{"n", "counts", "shares"}`` of a sequence of statuses (sorted by count)."""
    counts = collections.Counter(status)
    n = max(len(status), 1)
    ordered = dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
    return {
        "n": len(status),
        "counts": ordered,
        "shares": {k: v / n for k, v in ordered.items()},
    }


class ReuseEvaluator:
    """An evaluator that answers tasks whose inputs were already flown from their records.

    Parameters
    ----------
    inner : Evaluator
        Flies every other task.
    records : sequence of EvaluationRecord
        Flights of the *same* problem (a deterministic simulation: the same inputs give the same
        outcome); matched on the exact input values.
    """

    def __init__(self, inner: Any, records: Sequence[EvaluationRecord]) -> None:
        self.inner = inner
        self._known = {tuple(r.inputs): r.outcome for r in records}
        self.reused = 0

    @property
    def workers(self) -> int:
        return int(getattr(self.inner, "workers", 1))

    def run(self, problem: Any, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        todo = []
        for task in tasks:
            out = self._known.get(tuple(task.x))
            if out is None:
                todo.append(task)
            else:
                self.reused += 1
                yield task, out
        if todo:
            yield from self.inner.run(problem, todo)

    def close(self) -> None:
        """The inner evaluator is closed by its owner."""


def finite_or_none(v: float) -> float | None:
    """``v`` as a float, None when not finite (JSON has no inf)."""
    return float(v) if v is not None and math.isfinite(v) else None
