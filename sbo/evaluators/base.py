"""What every evaluator backend shares: :class:`Task`, the :class:`Evaluator` protocol, the checks
of its configuration, and :func:`evaluate_once` with the wire form of its result.

:func:`evaluate_once` turns any call of ``problem.evaluate`` into an :class:`~sbo.problems.Outcome`
(never raises), so a deterministic problem gives the same outcome on every backend.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from sbo.problems.protocol import Outcome, Problem, statuses_of

__all__ = [
    "Evaluator",
    "EvaluatorError",
    "Task",
    "check_tasks",
    "check_timeout",
    "check_workers",
    "evaluate_once",
    "exception_reason",
    "pack_outcome",
    "pickle_problem",
    "unpack_outcome",
]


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
    """Runs :class:`Task` s of a :class:`~sbo.problems.Problem`."""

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


def pickle_problem(problem: Problem) -> tuple[str, bytes]:
    """Pickle ``problem`` for worker processes.

    Returns
    -------
    tuple of (str, bytes)
        SHA-1 hex digest of the pickle (workers cache the problem by it) and the pickle.

    Raises
    ------
    EvaluatorError
        The class lives in ``__main__`` or the problem cannot be pickled.
    """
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


def check_tasks(tasks: Sequence[Task]) -> list[Task]:
    """``tasks`` as a list; raises TypeError for anything that is not a :class:`Task`."""
    tasks = list(tasks)
    for t in tasks:
        if not isinstance(t, Task):
            raise TypeError(f"Evaluator.run expects Task objects, got {type(t).__name__}")
    return tasks


def check_workers(workers: int) -> int:
    """``workers`` as an int >= 1; raises :class:`EvaluatorError` otherwise."""
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
        raise EvaluatorError(f"workers must be an integer >= 1, got {workers!r}")
    return int(workers)


def check_timeout(timeout_s: float | None) -> float | None:
    """``timeout_s`` as a positive float (or None); raises :class:`EvaluatorError` otherwise."""
    if timeout_s is None:
        return None
    try:
        value = float(timeout_s)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise EvaluatorError(f"timeout_s must be a positive number of seconds, got {timeout_s!r}")
    return value


# --------------------------------------------------------------------------------------------
# one evaluation, and its wire form
# --------------------------------------------------------------------------------------------


def exception_reason(exc: BaseException) -> str:
    """``"Type: message (at file:line in function)"`` of ``exc``, at most 2000 characters."""
    text = f"{type(exc).__name__}: {exc}".strip()
    tb = traceback.extract_tb(exc.__traceback__)
    if tb:
        frame = tb[-1]
        text += f" (at {os.path.basename(frame.filename)}:{frame.lineno} in {frame.name})"
    return text[:2000]


def evaluate_once(problem: Problem, x: Sequence[float]) -> Outcome:
    """Evaluate ``problem`` at ``x`` and always return an :class:`~sbo.problems.Outcome`.

    ``wall_s`` is the measured wall time unless the problem reported its own (> 0). A status the
    problem does not declare (:func:`~sbo.problems.statuses_of`) becomes ``"error"``.
    """
    t0 = time.perf_counter()
    try:
        out = problem.evaluate(np.array(x, dtype=float))
    except (Exception, SystemExit) as exc:  # a failing simulation never stops the run
        return Outcome.failure("error", exception_reason(exc), time.perf_counter() - t0)
    wall = time.perf_counter() - t0
    if not isinstance(out, Outcome):
        return Outcome.failure(
            "error", f"evaluate returned {type(out).__name__}, expected sbo.Outcome", wall
        )
    n = len(getattr(problem, "output_names", ()) or ())
    if out.y is not None and n and len(out.y) != n:
        return Outcome.failure(
            "error", f"evaluate returned {len(out.y)} outputs, expected {n}: {out.y!r}", wall
        )
    try:
        allowed = statuses_of(problem)
    except ValueError as exc:
        return Outcome.failure("error", f"invalid problem: {exc}", wall)
    if out.status not in allowed:
        return Outcome.failure(
            "error",
            f"evaluate returned status {out.status!r}, which {type(problem).__name__} does not "
            f"declare (allowed: {', '.join(allowed)}; declare its own failure kinds in "
            f"failure_statuses); reason: {out.reason}"[:2000],
            wall,
        )
    return Outcome(y=out.y, status=out.status, reason=out.reason, wall_s=out.wall_s or wall)


def pack_outcome(out: Outcome) -> tuple:
    """The picklable message a worker sends back for ``out``."""
    return (out.y, out.status, out.reason, out.wall_s)


def unpack_outcome(msg: tuple) -> Outcome:
    """Inverse of :func:`pack_outcome`."""
    y, status, reason, wall_s = msg
    return Outcome(y=y, status=status, reason=reason, wall_s=wall_s)
