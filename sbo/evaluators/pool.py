"""Persistent pool of worker processes: :class:`ProcessEvaluator`.

Workers are started once (``python -c`` with a socket pair, not ``fork``), receive the pickled
problem once per :meth:`ProcessEvaluator.run` call, then only ``(id, x)`` messages, so per-task
overhead is ~0.1 ms. A task longer than ``timeout_s`` gets ``"timeout"`` and its worker (with any
processes it started) is killed and replaced; a task whose worker dies is retried once on a fresh
worker, then stored as ``"error"``. A worker exits by itself when its parent dies (``kill -9`` of
the optimiser leaves no orphans computing).
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import signal
import subprocess
import sys
import threading
import time
import weakref
from collections import deque
from collections.abc import Iterator, Sequence
from multiprocessing.connection import Connection, wait
from typing import Any

from sbo.evaluators.base import (
    EvaluatorError,
    Task,
    check_tasks,
    check_timeout,
    check_workers,
    pickle_problem,
    unpack_outcome,
)
from sbo.problems.protocol import Outcome, Problem

__all__ = ["ProcessEvaluator"]

#: the logger name users configure (the historical module name, kept for logging configs)
_LOG = logging.getLogger("sbo.evaluator")
_MAX_ATTEMPTS = 2  # first try + one retry after a worker death
#: time a worker may take to start up and unpickle the problem before the timeout clock starts
_START_GRACE_S = 120.0


def _describe_exit(code: int | None) -> str:
    if code is None:
        return "unknown exit"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _child_env() -> dict[str, str]:
    env = dict(os.environ)
    paths = [os.getcwd() if p == "" else p for p in sys.path]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(p for p in paths if os.path.exists(p)))
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        env.setdefault(var, "1")  # one process per core: no oversubscription
    return env


class _Worker:
    """A persistent ``python -c`` worker connected through a socket pair."""

    def __init__(self, env: dict[str, str]) -> None:
        import socket

        parent, child = socket.socketpair()
        deathsig = int(threading.current_thread() is threading.main_thread())
        code = f"from sbo.evaluators.worker import main; main({child.fileno()}, {deathsig})"
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", code],
                pass_fds=(child.fileno(),),
                stdin=subprocess.DEVNULL,
                stdout=2,  # problem prints go to stderr, never into machine-readable stdout
                env=env,
                start_new_session=True,  # own process group: killpg also ends its subprocesses
            )
        except OSError as exc:
            parent.close()
            child.close()
            raise EvaluatorError(f"cannot start a worker process: {exc}") from exc
        child.close()
        self.conn = Connection(parent.detach())
        self.token: str | None = None
        self.task: Task | None = None
        self.attempt = 0
        self.deadline = math.inf
        self.dispatched = 0.0
        self.started: float | None = None  # when the worker began evaluating the task

    def send(self, msg: Any) -> None:
        self.conn.send(msg)

    def kill(self) -> int | None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            self.proc.kill()
        try:
            code = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover - unkillable (D state)
            code = None
        with contextlib.suppress(OSError):
            self.conn.close()
        return code

    def stop(self) -> None:
        with contextlib.suppress(OSError, ValueError):
            self.conn.send(None)
        try:
            self.proc.wait(timeout=2)
        except subprocess.TimeoutExpired:
            pass
        self.kill()


def _shutdown(workers: list[_Worker | None]) -> None:
    for w in workers:
        if w is not None:
            with contextlib.suppress(Exception):
                w.kill()


class ProcessEvaluator:
    """Persistent pool of ``workers`` processes with per-task timeout and crash recovery.

    Parameters
    ----------
    workers : int
        Number of worker processes (started lazily on the first :meth:`run`).
    timeout_s : float, optional
        Wall-clock limit per task, measured from dispatch to the worker.
    """

    def __init__(self, workers: int = 1, timeout_s: float | None = None) -> None:
        self.workers = check_workers(workers)
        self.timeout_s = check_timeout(timeout_s)
        self._slots: list[_Worker | None] = [None] * self.workers
        self._env = _child_env()
        self._closed = False
        self._finalizer = weakref.finalize(self, _shutdown, self._slots)
        #: number of workers started so far (replacements included), for tests and reports
        self.started = 0

    # ------------------------------------------------------------------------------ workers

    def _spawn(self, i: int) -> _Worker:
        w = _Worker(self._env)
        self._slots[i] = w
        self.started += 1
        return w

    def _replace(self, i: int) -> int | None:
        old = self._slots[i]
        code = old.kill() if old is not None else None
        self._slots[i] = None
        if not self._closed:
            self._spawn(i)
        return code

    def worker_pids(self) -> list[int]:
        """PIDs of the live workers (for fault-injection tests)."""
        return [w.proc.pid for w in self._slots if w is not None]

    # ------------------------------------------------------------------------------ run

    def run(self, problem: Problem, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        if self._closed:
            raise EvaluatorError("the evaluator is closed")
        tasks = check_tasks(tasks)
        if not tasks:
            return iter(())
        token, blob = pickle_problem(problem)
        for i in range(min(self.workers, len(tasks))):
            if self._slots[i] is None:
                self._spawn(i)
        return self._loop(token, blob, tasks)

    def _loop(self, token: str, blob: bytes, tasks: list[Task]) -> Iterator[tuple[Task, Outcome]]:
        pending: deque[tuple[Task, int]] = deque((t, 1) for t in tasks)
        busy: dict[int, _Worker] = {}
        try:
            while pending or busy:
                failed = self._dispatch(pending, busy, token, blob)
                for task, out in failed:
                    yield task, out
                if not busy:
                    continue
                now = time.monotonic()
                deadline = min(w.deadline for w in busy.values())
                timeout = None if math.isinf(deadline) else max(0.0, deadline - now)
                ready = wait([w.conn for w in busy.values()], timeout)
                for i, w in list(busy.items()):
                    if w.conn not in ready:
                        continue
                    result = self._receive(i, w, busy, pending)
                    if result is not None:
                        yield result
                now = time.monotonic()
                for i, w in list(busy.items()):
                    if w.deadline <= now:
                        task, started = w.task, w.started
                        del busy[i]
                        self._replace(i)
                        if started is None:
                            reason = (
                                f"the worker did not start the evaluation within "
                                f"{_START_GRACE_S + (self.timeout_s or 0):g} s (start-up or "
                                f"loading the problem hung); it was killed and replaced"
                            )
                            elapsed = now - w.dispatched
                        else:
                            reason = (
                                f"timed out after {self.timeout_s:g} s (limit timeout_s); the "
                                f"hung worker was killed and replaced"
                            )
                            elapsed = now - started
                        yield task, Outcome.failure("timeout", reason, elapsed)
        finally:
            for i in list(busy):  # consumer stopped early: abandon in-flight work
                self._replace(i)

    def _dispatch(
        self, pending: deque, busy: dict[int, _Worker], token: str, blob: bytes
    ) -> list[tuple[Task, Outcome]]:
        failed = []
        for i in range(self.workers):
            if not pending:
                break
            if i in busy:
                continue
            w = self._slots[i] or self._spawn(i)
            task, attempt = pending.popleft()
            try:
                if w.token != token:
                    w.send(("problem", token, blob))
                    w.token = token
                w.send(("task", task.x))
            except OSError as exc:  # worker died before we could talk to it
                code = self._replace(i)
                why = f"worker process died ({_describe_exit(code)}; {exc})"
                if attempt < _MAX_ATTEMPTS:
                    pending.appendleft((task, attempt + 1))
                else:
                    failed.append((task, Outcome.failure("error", why)))
                continue
            w.task, w.attempt, w.started = task, attempt, None
            w.dispatched = time.monotonic()
            # the clock starts when the worker reports it began (after start-up and unpickling)
            w.deadline = (
                w.dispatched + _START_GRACE_S + self.timeout_s if self.timeout_s else math.inf
            )
            busy[i] = w
        return failed

    def _receive(
        self, i: int, w: _Worker, busy: dict[int, _Worker], pending: deque
    ) -> tuple[Task, Outcome] | None:
        task, attempt = w.task, w.attempt
        try:
            msg = w.conn.recv()
        except (EOFError, OSError):
            msg = None
        if msg == ("start",):
            w.started = time.monotonic()
            if self.timeout_s:
                w.deadline = w.started + self.timeout_s
            return None
        del busy[i]
        w.task, w.deadline = None, math.inf
        if msg is not None:
            return task, unpack_outcome(msg)
        code = self._replace(i)
        why = f"worker process died while evaluating ({_describe_exit(code)})"
        if attempt < _MAX_ATTEMPTS:
            _LOG.warning("%s: %s; retrying once", task.key, why)
            pending.appendleft((task, attempt + 1))
            return None
        return task, Outcome.failure("error", f"{why}, also on the retry")

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for i, w in enumerate(self._slots):
            if w is not None:
                w.stop()
                self._slots[i] = None
        self._finalizer.detach()

    def __enter__(self) -> ProcessEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ProcessEvaluator(workers={self.workers}, timeout_s={self.timeout_s})"
