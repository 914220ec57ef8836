"""Run simulations serially, on a pool of persistent worker processes, or on Dask.

Every backend turns each :class:`Task` into exactly one :class:`~sbo.problems.Outcome` and never
raises for a failing task:

* an exception in ``problem.evaluate`` -> ``"error"`` with the exception type, text and location;
* a return value that is not an ``Outcome`` or has the wrong number of outputs -> ``"error"``;
* non-finite outputs -> ``"diverged"`` (done by :class:`~sbo.problems.Outcome`);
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

Layout (imports point downwards only): :mod:`~sbo.evaluators.base` (``Task``, ``Evaluator``,
``EvaluatorError``, the configuration checks, :func:`evaluate_once` and the outcome wire form) <-
:mod:`~sbo.evaluators.serial`, :mod:`~sbo.evaluators.pool` (+ its worker entry point
:mod:`~sbo.evaluators.worker`), :mod:`~sbo.evaluators.dask_backend` (which runs timed-out-able
tasks in a one-worker pool) <- this package, which holds only the factory.
"""

from __future__ import annotations

from sbo.evaluators.base import (
    Evaluator,
    EvaluatorError,
    Task,
    check_timeout,
    check_workers,
    evaluate_once,
)
from sbo.evaluators.dask_backend import DaskEvaluator
from sbo.evaluators.pool import ProcessEvaluator
from sbo.evaluators.serial import SerialEvaluator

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
    workers = check_workers(workers)
    timeout_s = check_timeout(timeout_s)
    if dask is not None:
        if not isinstance(dask, str) or not dask.strip():
            raise EvaluatorError(f"dask must be 'local' or a scheduler address, got {dask!r}")
        return DaskEvaluator(dask.strip(), workers=workers, timeout_s=timeout_s)
    if workers == 1 and timeout_s is None:
        return SerialEvaluator()
    return ProcessEvaluator(workers, timeout_s)
