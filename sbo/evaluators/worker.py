"""Entry point of a :class:`~sbo.evaluators.pool.ProcessEvaluator` worker process.

The pool starts ``python -c "from sbo.evaluators.worker import main; main(fd, deathsig)"`` with
one end of a socket pair; the worker serves ``("problem", token, blob)`` and ``("task", x)``
messages until it gets ``None`` or its parent dies.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
import time
from multiprocessing.connection import Connection
from typing import Any

from sbo.evaluators.base import evaluate_once, exception_reason, pack_outcome
from sbo.problems.protocol import Outcome

__all__ = ["main"]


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


def main(fd: int, deathsig: int = 0) -> None:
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
                problem, load_error = None, exception_reason(exc)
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
            conn.send(pack_outcome(out))
        except (OSError, ValueError):
            return
