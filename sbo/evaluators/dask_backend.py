"""Evaluation on a Dask cluster: :class:`DaskEvaluator`.

Each Dask task unpickles the problem once per worker process (cached by its hash) and evaluates
with :func:`~sbo.evaluators.base.evaluate_once`; with a timeout, the simulation runs in a killable
child process of the Dask worker (a one-worker :class:`~sbo.evaluators.pool.ProcessEvaluator`).

Named ``dask_backend`` (not ``dask``) so that ``import dask`` always means the real package.
"""

from __future__ import annotations

import contextlib
import logging
import pickle
import uuid
from collections.abc import Iterator, Sequence
from typing import Any

from sbo.evaluators.base import (
    EvaluatorError,
    Task,
    check_tasks,
    check_timeout,
    check_workers,
    evaluate_once,
    exception_reason,
    pack_outcome,
    pickle_problem,
    unpack_outcome,
)
from sbo.evaluators.pool import ProcessEvaluator
from sbo.problems.protocol import Outcome, Problem

__all__ = ["DaskEvaluator"]

_DASK_PROBLEMS: dict[str, Any] = {}
_DASK_POOL: dict[float, ProcessEvaluator] = {}


def _dask_task(token: str, blob: bytes, x: tuple[float, ...], timeout_s: float | None) -> tuple:
    """Body of one Dask task (runs in a Dask worker process)."""
    problem = _DASK_PROBLEMS.get(token)
    if problem is None:
        try:
            problem = pickle.loads(blob)
        except Exception as exc:
            return pack_outcome(
                Outcome.failure("error", f"cannot load the problem: {exception_reason(exc)}")
            )
        _DASK_PROBLEMS.clear()
        _DASK_PROBLEMS[token] = problem
    if timeout_s is None:
        return pack_outcome(evaluate_once(problem, x))
    # a hung simulation cannot be interrupted inside the Dask worker: run it in a persistent
    # child process of this worker, which is killed and replaced on timeout
    pool = _DASK_POOL.get(timeout_s)
    if pool is None:
        pool = _DASK_POOL[timeout_s] = ProcessEvaluator(1, timeout_s)
    (_, out), *_ = list(pool.run(problem, [Task("dask", x)]))
    return pack_outcome(out)


class DaskEvaluator:
    """Evaluate on a Dask cluster: a private ``LocalCluster`` or an existing scheduler.

    Parameters
    ----------
    address : str
        ``"local"`` to start (and own) a ``LocalCluster(n_workers=workers, threads_per_worker=1,
        processes=True)``, else a scheduler address such as ``"tcp://host:8786"``.
    workers : int
        Workers of the local cluster (ignored for an external scheduler).
    timeout_s : float, optional
        Per-task limit; each Dask worker runs the simulation in a killable child process.
    """

    def __init__(self, address: str = "local", workers: int = 1, timeout_s: float | None = None):
        try:
            import dask
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - dask is a dependency
            raise EvaluatorError(f"--dask needs dask.distributed: {exc}") from exc
        self.workers = check_workers(workers)
        self.timeout_s = check_timeout(timeout_s)
        self.address = address
        self._cluster = None
        try:
            if address == "local":
                # "retried once, then error": a task may be on one worker that dies, not two;
                # worker-saturation 1.0: a worker holds only the task it runs (the scheduler
                # keeps the queue), so a worker that dies takes no innocent queued task with it
                settings = {
                    "distributed.scheduler.allowed-failures": 1,
                    "distributed.scheduler.worker-saturation": 1.0,
                }
                with dask.config.set(settings):
                    self._cluster = LocalCluster(
                        n_workers=self.workers,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=logging.ERROR,
                    )
                self._client = Client(self._cluster)
            else:
                self._client = Client(address, timeout="10s")
        except Exception as exc:
            if self._cluster is not None:
                with contextlib.suppress(Exception):
                    self._cluster.close()
            raise EvaluatorError(f"cannot connect to Dask scheduler {address!r}: {exc}") from exc

    @property
    def client(self) -> Any:
        """The ``distributed.Client`` (for fault-injection tests and dashboards)."""
        return self._client

    def run(self, problem: Problem, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        tasks = check_tasks(tasks)
        token, blob = pickle_problem(problem)
        return self._loop(token, blob, tasks)

    def _loop(self, token: str, blob: bytes, tasks: list[Task]) -> Iterator[tuple[Task, Outcome]]:
        from distributed import as_completed

        batch = uuid.uuid4().hex[:8]
        futures = {}
        for i, t in enumerate(tasks):
            fut = self._client.submit(
                _dask_task, token, blob, t.x, self.timeout_s, key=f"sbo-{batch}-{i}", pure=False
            )
            futures[fut.key] = (t, fut)
        try:
            for fut in as_completed([f for _, f in futures.values()]):
                task = futures[fut.key][0]
                try:
                    out = unpack_outcome(fut.result())
                except Exception as exc:
                    out = Outcome.failure("error", _dask_failure(exc))
                yield task, out
        finally:
            for _, fut in futures.values():
                if not fut.done():
                    fut.cancel()

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._client.close()
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close()
            self._cluster = None

    def __enter__(self) -> DaskEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (
            f"DaskEvaluator({self.address!r}, workers={self.workers}, timeout_s={self.timeout_s})"
        )


def _dask_failure(exc: BaseException) -> str:
    name = type(exc).__name__
    if name == "KilledWorker":
        return f"Dask worker process died while evaluating, also on the retry ({name}: {exc})"
    return f"Dask task failed ({name}: {exc})"[:2000]
