"""Picklable problems that misbehave on purpose (fault injection for evaluator/CLI tests).

Importable by worker processes because evaluators pass the parent's ``sys.path`` on. The CLI tests
reach them as ``--problem faults:<Class>`` with this directory on ``PYTHONPATH``.
"""

from __future__ import annotations

import math
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from sbo.problems.protocol import Outcome

MODES = (
    "ok",
    "raise",
    "nan",
    "inf",
    "hang",
    "sigkill",
    "sigkill_once",
    "exit",
    "wrong_type",
    "wrong_len",
    "print",
    "diverged",
    "crashed",
    "infeasible",
)


def sphere(x: np.ndarray) -> float:
    """Deterministic analytic value with awkward bits (not exactly representable)."""
    x = np.asarray(x, float)
    return float(np.sum((x - 0.3) ** 2) + 0.1 * np.sin(7.0 * x).sum())


@dataclass(frozen=True)
class Sphere:
    """``y = (sphere(x), x0 * x1)`` on ``[0, 1]^d``; sleeps ``sleep_s`` per call."""

    d: int = 2
    sleep_s: float = 0.0
    input_names: tuple[str, ...] = field(init=False)
    bounds: np.ndarray = field(init=False, compare=False)
    output_names: tuple[str, ...] = ("f", "g")

    def __post_init__(self) -> None:
        object.__setattr__(self, "input_names", tuple(f"x{i}" for i in range(self.d)))
        object.__setattr__(self, "bounds", np.array([[0.0, 1.0]] * self.d))

    def evaluate(self, x: np.ndarray) -> Outcome:
        if self.sleep_s:
            time.sleep(self.sleep_s)
        return Outcome(y=(sphere(x), float(x[0] * x[-1])))


@dataclass(frozen=True)
class Faulty:
    """Behaves as :class:`Sphere` except where ``x[0]`` (rounded to 6 digits) selects a fault.

    ``faults`` maps ``round(x0, 6)`` to one of :data:`MODES`; ``marker_dir`` is where
    ``sigkill_once`` remembers that it already killed its worker.
    """

    #: the one failure kind beyond the core statuses that the modes produce
    failure_statuses: ClassVar[tuple[str, ...]] = ("crashed",)
    faults: tuple[tuple[float, str], ...] = ()
    marker_dir: str = ""
    hang_s: float = 3600.0
    d: int = 2
    input_names: tuple[str, ...] = field(init=False)
    bounds: np.ndarray = field(init=False, compare=False)
    output_names: tuple[str, ...] = ("f", "g")

    def __post_init__(self) -> None:
        object.__setattr__(self, "input_names", tuple(f"x{i}" for i in range(self.d)))
        object.__setattr__(self, "bounds", np.array([[0.0, 1.0]] * self.d))

    def mode(self, x: np.ndarray) -> str:
        return dict(self.faults).get(round(float(x[0]), 6), "ok")

    def evaluate(self, x: np.ndarray) -> Outcome:
        mode = self.mode(x)
        y = (sphere(x), float(x[0] * x[-1]))
        if mode == "raise":
            raise RuntimeError(f"simulated solver failure at x0={x[0]:.3f}")
        if mode == "nan":
            return Outcome(y=(math.nan, y[1]))
        if mode == "inf":
            return Outcome(y=(y[0], math.inf))
        if mode == "hang":
            time.sleep(self.hang_s)
        if mode == "sigkill":
            os.kill(os.getpid(), signal.SIGKILL)
        if mode == "sigkill_once":
            marker = Path(self.marker_dir) / f"killed-{x[0]:.6f}"
            if not marker.exists():
                marker.write_text("1")
                os.kill(os.getpid(), signal.SIGKILL)
        if mode == "exit":
            raise SystemExit(3)
        if mode == "wrong_type":
            return y  # type: ignore[return-value]
        if mode == "wrong_len":
            return Outcome(y=(1.0, 2.0, 3.0))
        if mode == "print":
            print("noise on stdout from a simulation", flush=True)
        if mode in ("diverged", "crashed", "infeasible"):
            return Outcome.failure(mode, f"simulated {mode}")
        return Outcome(y=y)


def _slow_load(load_s: float) -> SlowToLoad:
    time.sleep(load_s)  # like importing JSBSim/casadi/torch in a fresh worker
    return SlowToLoad(load_s=load_s)


@dataclass(frozen=True)
class SlowToLoad(Sphere):
    """A problem whose unpickling takes ``load_s`` seconds."""

    load_s: float = 1.0

    def __reduce__(self):
        return (_slow_load, (self.load_s,))


class Unpicklable:
    """A problem holding a lambda: cannot be shipped to worker processes."""

    input_names = ("x0",)
    bounds = np.array([[0.0, 1.0]])
    output_names = ("f",)

    def __init__(self) -> None:
        self.fn = lambda v: v

    def evaluate(self, x: np.ndarray) -> Outcome:
        return Outcome(y=(float(x[0]),))


# ----------------------------------------------------------------------- plugin-style functions


def quad(x: dict[str, float]) -> dict[str, float]:
    """A user function for ``CallableProblem``: mapping in, mapping out (plus an extra key)."""
    return {"f": (x["a"] - 0.25) ** 2 + x["b"] ** 2, "g": x["a"] * x["b"], "extra": 1.0}


def quad_list(x: dict[str, float]) -> list[float]:
    return [(x["a"] - 0.25) ** 2 + x["b"] ** 2, x["a"] * x["b"]]


def user_fails(x: dict[str, float]) -> dict[str, float]:
    if x["a"] > 0.5:
        raise ArithmeticError("user model blew up")
    if x["a"] > 0.4:
        return {"status": "crashed", "reason": "tail strike"}
    if x["a"] > 0.3:
        return {"f": 1.0}  # missing g
    if x["a"] > 0.2:
        return "garbage"  # type: ignore[return-value]
    return {"f": float("nan"), "g": 0.0}


# ----------------------------------------------------------------------- CLI-level problems

from sbo.problems.analytic import Quadratic  # noqa: E402


def _log(event: str, x: np.ndarray) -> None:
    path = os.environ.get("SBO_CALL_LOG")
    if path:
        with open(path, "a") as fh:
            fh.write(f"{event} {os.getpid()} {' '.join(repr(float(v)) for v in x)}\n")
            fh.flush()


class SlowQuadratic(Quadratic):
    """The analytic quadratic, sleeping ``SBO_TEST_DELAY`` s per call and logging every call
    (``start``/``end`` lines in ``$SBO_CALL_LOG``) so tests can time kills and count calls."""

    name = "slow-quadratic"

    def __init__(self, delay_s: float | None = None) -> None:
        super().__init__(
            float(os.environ.get("SBO_TEST_DELAY", "0.1")) if delay_s is None else delay_s
        )

    def evaluate(self, x: np.ndarray) -> Outcome:
        _log("start", x)
        out = super().evaluate(x)
        _log("end", x)
        return out


class FaultyQuadratic(SlowQuadratic):
    """The quadratic with a band of ``x0`` for every failure kind (hang needs a --timeout)."""

    name = "faulty-quadratic"
    failure_statuses = ("crashed",)
    BANDS = (
        (-1.0, -0.85, "raise"),
        (-0.85, -0.7, "nan"),
        (-0.7, -0.6, "hang"),
        (-0.6, -0.45, "crashed"),
        (-0.45, -0.3, "infeasible"),
        (-0.3, -0.2, "diverged"),
    )

    def mode(self, x: np.ndarray) -> str:
        for lo, hi, mode in self.BANDS:
            if lo <= x[0] < hi:
                return mode
        return "ok"

    def evaluate(self, x: np.ndarray) -> Outcome:
        mode = self.mode(x)
        if mode == "raise":
            raise FloatingPointError(f"simulated integrator blow-up at x0={x[0]:.4f}")
        if mode == "nan":
            return Outcome(y=(math.nan,))
        if mode == "hang":
            time.sleep(3600)
        if mode in ("crashed", "infeasible", "diverged"):
            return Outcome.failure(mode, f"simulated {mode} at x0={x[0]:.4f}")
        return super().evaluate(x)
