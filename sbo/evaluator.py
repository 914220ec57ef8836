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

import contextlib
import hashlib
import logging
import math
import os
import pickle
import signal
import subprocess
import sys
import threading
import time
import traceback
import uuid
import weakref
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Protocol, runtime_checkable

import numpy as np

from sbo.problem import Outcome, Problem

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

_LOG = logging.getLogger(__name__)
_MAX_ATTEMPTS = 2  # first try + one retry after a worker death
#: time a worker may take to start up and unpickle the problem before the timeout clock starts
_START_GRACE_S = 120.0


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
# the one evaluation function every backend uses
# --------------------------------------------------------------------------------------------


def _exception_reason(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}".strip()
    tb = traceback.extract_tb(exc.__traceback__)
    if tb:
        frame = tb[-1]
        text += f" (at {os.path.basename(frame.filename)}:{frame.lineno} in {frame.name})"
    return text[:2000]


def evaluate_once(problem: Problem, x: Sequence[float]) -> Outcome:
    """Evaluate ``problem`` at ``x`` and always return an :class:`~sbo.problem.Outcome`.

    ``wall_s`` is the measured wall time unless the problem reported its own (> 0).
    """
    t0 = time.perf_counter()
    try:
        out = problem.evaluate(np.array(x, dtype=float))
    except (Exception, SystemExit) as exc:  # a failing simulation never stops the run
        return Outcome.failure("error", _exception_reason(exc), time.perf_counter() - t0)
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
    return Outcome(y=out.y, status=out.status, reason=out.reason, wall_s=out.wall_s or wall)


def _pack(out: Outcome) -> tuple:
    return (out.y, out.status, out.reason, out.wall_s)


def _unpack(msg: tuple) -> Outcome:
    y, status, reason, wall_s = msg
    return Outcome(y=y, status=status, reason=reason, wall_s=wall_s)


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
# persistent worker processes
# --------------------------------------------------------------------------------------------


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
        code = f"from sbo.evaluator import _worker_main; _worker_main({child.fileno()}, {deathsig})"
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
        self.workers = _check_workers(workers)
        self.timeout_s = _check_timeout(timeout_s)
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
        tasks = _check_tasks(tasks)
        if not tasks:
            return iter(())
        token, blob = _pickle_problem(problem)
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
            return task, _unpack(msg)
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


def _watch_parent(ppid: int) -> None:
    while True:
        time.sleep(0.25)
        if os.getppid() != ppid:
            with contextlib.suppress(OSError):
                os.killpg(os.getpgid(0), signal.SIGKILL)
            os._exit(1)


def _set_parent_death_signal() -> None:
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG


def _worker_main(fd: int, deathsig: int = 0) -> None:
    """Entry point of a worker process: serve ``("problem", ...)`` and ``("task", x)``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's business
    ppid = os.getppid()
    if deathsig:
        _set_parent_death_signal()
    threading.Thread(target=_watch_parent, args=(ppid,), daemon=True).start()
    conn = Connection(fd)
    problem: Any = None
    load_error = ""
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        if msg[0] == "problem":
            try:
                problem, load_error = pickle.loads(msg[2]), ""
            except BaseException as exc:  # noqa: BLE001 - reported per task
                problem, load_error = None, _exception_reason(exc)
            continue
        try:
            conn.send(("start",))  # the parent's timeout clock starts now
        except (OSError, ValueError):
            return
        if problem is None:
            out = Outcome.failure("error", f"cannot load the problem in the worker: {load_error}")
        else:
            out = evaluate_once(problem, msg[1])
        try:
            conn.send(_pack(out))
        except (OSError, ValueError):
            return


# --------------------------------------------------------------------------------------------
# dask
# --------------------------------------------------------------------------------------------

_DASK_PROBLEMS: dict[str, Any] = {}
_DASK_POOL: dict[float, ProcessEvaluator] = {}


def _dask_task(token: str, blob: bytes, x: tuple[float, ...], timeout_s: float | None) -> tuple:
    """Body of one Dask task (runs in a Dask worker process)."""
    problem = _DASK_PROBLEMS.get(token)
    if problem is None:
        try:
            problem = pickle.loads(blob)
        except Exception as exc:
            return _pack(
                Outcome.failure("error", f"cannot load the problem: {_exception_reason(exc)}")
            )
        _DASK_PROBLEMS.clear()
        _DASK_PROBLEMS[token] = problem
    if timeout_s is None:
        return _pack(evaluate_once(problem, x))
    # a hung simulation cannot be interrupted inside the Dask worker: run it in a persistent
    # child process of this worker, which is killed and replaced on timeout
    pool = _DASK_POOL.get(timeout_s)
    if pool is None:
        pool = _DASK_POOL[timeout_s] = ProcessEvaluator(1, timeout_s)
    (_, out), *_ = list(pool.run(problem, [Task("dask", x)]))
    return _pack(out)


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
        self.workers = _check_workers(workers)
        self.timeout_s = _check_timeout(timeout_s)
        self.address = address
        self._cluster = None
        try:
            if address == "local":
                # "retried once, then error": a task may be on one worker that dies, not two
                with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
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
        tasks = _check_tasks(tasks)
        token, blob = _pickle_problem(problem)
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
                    out = _unpack(fut.result())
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
        return DaskEvaluator(dask.strip(), workers=workers, timeout_s=timeout_s)
    if workers == 1 and timeout_s is None:
        return SerialEvaluator()
    return ProcessEvaluator(workers, timeout_s)
