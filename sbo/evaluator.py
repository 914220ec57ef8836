"""Run simulations serially, on a pool of persistent worker processes, or on Dask.

Every backend turns each :class:`Task` into exactly one :class:`~sbo.problem.Outcome` and never
raises for a failing task:

* an exception in ``problem.evaluate`` -> ``"error"`` with the exception type, text and location;
* a return value that is not an ``Outcome`` or has the wrong number of outputs -> ``"error"``;
* non-finite outputs -> ``"diverged"`` (done by :class:`~sbo.problem.Outcome`);
* longer than ``timeout_s`` -> ``"timeout"``; the hung worker (with any processes it started) is
  killed and replaced;
* the worker process dies (SIGKILL, segfault, OOM killer) -> the task is retried once on a fresh
  worker, then stored as ``"error"`` with the cause.

All backends evaluate through the same function (:func:`evaluate_once`), so a deterministic problem
gives the same outcome whatever the backend. Results are yielded as they finish (any order): sort
them by key before using them.

Process workers are started once (``python -c`` with a socket pair, not ``fork``), receive the
pickled problem once per :meth:`Evaluator.run` call, then only ``(id, x)`` messages, so per-task
overhead is ~0.1 ms. A worker exits by itself when its parent dies (``kill -9`` of the optimiser
leaves no orphans computing).
"""

from __future__ import annotations

import hashlib
import math
import pickle
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from sbo._lazy import lazy_exports
from sbo._outcomes import evaluate_once
from sbo.problem import Outcome, Problem

if TYPE_CHECKING:
    from sbo._dask import DaskEvaluator
    from sbo._pool import ProcessEvaluator

__all__ = [
    "DaskEvaluator",
    "Evaluator",
    "EvaluatorError",
    "ProcessEvaluator",
    "SerialEvaluator",
    "Task",
    "evaluate_once",
    "make_evaluator",
]

#: backends in their own modules (:mod:`sbo._pool`, :mod:`sbo._dask`), imported on first use:
#: they import :class:`Task` and the checks below from here, so an eager import would be circular
__getattr__, __dir__ = lazy_exports(
    globals(), {"DaskEvaluator": "sbo._dask", "ProcessEvaluator": "sbo._pool"}
)


class EvaluatorError(ValueError):
    """Bad evaluator configuration, or a problem that cannot be shipped to workers."""


@dataclass(frozen=True)
class Task:
    """One simulation to run.

    Attributes
    ----------
    key : str
        Store key of the evaluation (e.g. ``"iter/000005"``).
    x : tuple of float, shape (d,)
        Inputs, physical units.
    """

    key: str
    x: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", tuple(float(v) for v in np.asarray(self.x, float).ravel()))


@runtime_checkable
class Evaluator(Protocol):
    """Runs :class:`Task` s of a :class:`~sbo.problem.Problem`."""

    def run(self, problem: Problem, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        """Yield ``(task, outcome)`` for every task as it finishes (any order); never raises
        for a failing task."""
        ...

    def close(self) -> None:
        """Release workers (idempotent)."""
        ...


# --------------------------------------------------------------------------------------------
# checks shared by the backends
# --------------------------------------------------------------------------------------------


def _pickle_problem(problem: Problem) -> tuple[str, bytes]:
    cls = type(problem)
    if cls.__module__ == "__main__":
        raise EvaluatorError(
            f"the problem class {cls.__qualname__} is defined in the __main__ script, which "
            f"worker processes cannot import; move it into an importable module"
        )
    try:
        blob = pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:
        raise EvaluatorError(
            f"the problem {type(problem).__name__} cannot be pickled for worker processes "
            f"({type(exc).__name__}: {exc}); define it at module level (no lambdas or open "
            f"handles), or use workers=1 without a timeout"
        ) from exc
    return hashlib.sha1(blob).hexdigest(), blob


def _check_tasks(tasks: Sequence[Task]) -> list[Task]:
    tasks = list(tasks)
    for t in tasks:
        if not isinstance(t, Task):
            raise TypeError(f"Evaluator.run expects Task objects, got {type(t).__name__}")
    return tasks


# --------------------------------------------------------------------------------------------
# serial
# --------------------------------------------------------------------------------------------


class SerialEvaluator:
    """Evaluate in this process, one task after the other (no timeout, no isolation)."""

    workers = 1

    def run(self, problem: Problem, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        for task in _check_tasks(tasks):
            yield task, evaluate_once(problem, task.x)

    def close(self) -> None:
        pass

    def __enter__(self) -> SerialEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return "SerialEvaluator()"


# --------------------------------------------------------------------------------------------
# factory
# --------------------------------------------------------------------------------------------


def _check_workers(workers: int) -> int:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise EvaluatorError(f"workers must be an integer >= 1, got {workers!r}")
    return int(workers)


def _check_timeout(timeout_s: float | None) -> float | None:
    if timeout_s is None:
        return None
    try:
        value = float(timeout_s)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise EvaluatorError(f"timeout_s must be a positive number of seconds, got {timeout_s!r}")
    return value


def make_evaluator(
    workers: int = 1, dask: str | None = None, timeout_s: float | None = None
) -> Evaluator:
    """Choose a backend.

    Parameters
    ----------
    workers : int
        Parallel simulations.
    dask : str, optional
        ``None``: local processes; ``"local"``: a private Dask ``LocalCluster``; else the address
        of a Dask scheduler.
    timeout_s : float, optional
        Per-simulation wall-clock limit (enforced by every backend).

    Returns
    -------
    Evaluator
        :class:`SerialEvaluator` (``workers == 1`` and no timeout), :class:`ProcessEvaluator`,
        or :class:`DaskEvaluator`.

    Raises
    ------
    EvaluatorError
        Invalid ``workers``/``timeout_s`` or unreachable Dask scheduler.
    """
    workers = _check_workers(workers)
    timeout_s = _check_timeout(timeout_s)
    if dask is not None:
        if not isinstance(dask, str) or not dask.strip():
            raise EvaluatorError(f"dask must be 'local' or a scheduler address, got {dask!r}")
        from sbo._dask import DaskEvaluator

        return DaskEvaluator(dask.strip(), workers=workers, timeout_s=timeout_s)
    if workers == 1 and timeout_s is None:
        return SerialEvaluator()
    from sbo._pool import ProcessEvaluator

    return ProcessEvaluator(workers, timeout_s)
