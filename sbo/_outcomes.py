"""The one evaluation function every evaluator backend uses, and the wire form of its result.

:func:`evaluate_once` turns any call of ``problem.evaluate`` into an :class:`~sbo.problem.Outcome`
(never raises), so a deterministic problem gives the same outcome on every backend.
"""

from __future__ import annotations

import os
import time
import traceback
from collections.abc import Sequence

import numpy as np

from sbo.problem import Outcome, Problem

__all__ = ["evaluate_once"]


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
