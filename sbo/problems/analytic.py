"""Analytic test problems with known optima (cheap, deterministic problems for the engine).

Every problem implements :class:`sbo.Problem` (fingerprint identity ``sbo.problems.<Class>``)
and additionally offers

* ``nominal`` -- the input the "designer" starts from (shape (d,)),
* ``default_objective()`` -- the :class:`sbo.Objective` it is meant to be optimised with,
* ``default_tolerances`` -- per-output goal tolerances (physical units),
* ``optimum`` -- one input where that objective attains its minimum ``optimal_loss``.

:func:`get_problem` resolves the names used by ``--problem``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from sbo.objective import Objective
from sbo.problems.protocol import Outcome

__all__ = [
    "PROBLEMS",
    "AnalyticProblem",
    "Branin",
    "Quadratic",
    "Rosenbrock",
    "get_problem",
]


class AnalyticProblem:
    """Base class: a deterministic function ``f(x)`` on a box, optionally with a sleep per call.

    Subclasses set ``input_names``, ``bounds`` (d, 2), ``output_names``, ``targets``,
    ``optimum`` and implement :meth:`f` (shape (d,) -> (n,)).
    """

    name = "analytic"
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    bounds: np.ndarray
    targets: tuple[float, ...] = ()
    scales: tuple[float, ...] | None = None
    weights: tuple[float, ...] | None = None
    optimum: np.ndarray
    optimal_loss: float = 0.0
    default_tolerances: dict[str, float] | None = None
    #: failure kinds beyond the core statuses that :meth:`evaluate` may return
    failure_statuses: tuple[str, ...] = ()

    def __init__(self, delay_s: float = 0.0) -> None:
        self.delay_s = float(delay_s)

    #: Module part of :attr:`problem_id` when it is not the defining module's name: where the
    #: class was defined when existing stores were written, so they still resume after a move.
    identity_module: str | None = None

    @property
    def problem_id(self) -> str:
        """Identity in store fingerprints: ``"sbo.problems.<Class>"`` for the classes here (their
        module path before the ``sbo.problems`` package), ``"<identity_module>.<Class>"`` when a
        class sets it, else ``"<module>.<Class>"``."""
        cls = type(self)
        module = "sbo.problems" if cls.__module__ == __name__ else cls.__module__
        return f"{cls.identity_module or module}.{cls.__qualname__}"

    @property
    def nominal(self) -> np.ndarray:
        """Box centre, shape (d,)."""
        return self.bounds.mean(axis=1)

    def default_objective(self) -> Objective:
        return Objective(self.targets, self.scales, self.weights, 1.0, self.output_names)

    def f(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Evaluate ``f`` at ``x`` (shape (d,)); wall_s includes the optional delay."""
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self.input_names),):
            return Outcome.failure(
                "error", f"x has shape {x.shape}, expected ({len(self.input_names)},)"
            )
        if self.delay_s:
            time.sleep(self.delay_s)
        y = self.f(x)
        return Outcome(tuple(float(v) for v in y), wall_s=time.perf_counter() - t0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class Quadratic(AnalyticProblem):
    """2 inputs, 1 output ``(x0 - 0.3)^2 + (x1 + 0.2)^2`` on [-1, 1]^2; optimum (0.3, -0.2)."""

    name = "quadratic"
    input_names = ("x0", "x1")
    output_names = ("y",)
    bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    targets = (0.0,)
    optimum = np.array([0.3, -0.2])
    default_tolerances = {"y": 1e-3}

    def f(self, x: np.ndarray) -> np.ndarray:
        return np.array([(x[0] - 0.3) ** 2 + (x[1] + 0.2) ** 2])


class Branin(AnalyticProblem):
    """Branin-Hoo on [-5, 10] x [0, 15]; target its minimum 0.397887 (three minimisers)."""

    name = "branin"
    input_names = ("x0", "x1")
    output_names = ("y",)
    bounds = np.array([[-5.0, 10.0], [0.0, 15.0]])
    targets = (0.397887,)
    optimum = np.array([math.pi, 2.275])
    default_tolerances = {"y": 0.01}

    def f(self, x: np.ndarray) -> np.ndarray:
        b, c, t = 5.1 / (4 * math.pi**2), 5 / math.pi, 1 / (8 * math.pi)
        y = (x[1] - b * x[0] ** 2 + c * x[0] - 6) ** 2 + 10 * (1 - t) * math.cos(x[0]) + 10
        return np.array([y])


class Rosenbrock(AnalyticProblem):
    """Rosenbrock ``(1 - x0)^2 + 100 (x1 - x0^2)^2`` on [-2, 2] x [-1, 3]; optimum (1, 1)."""

    name = "rosenbrock"
    input_names = ("x0", "x1")
    output_names = ("y",)
    bounds = np.array([[-2.0, 2.0], [-1.0, 3.0]])
    targets = (0.0,)
    optimum = np.array([1.0, 1.0])
    default_tolerances = {"y": 0.01}

    def f(self, x: np.ndarray) -> np.ndarray:
        return np.array([(1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2])


PROBLEMS: dict[str, Callable[[], AnalyticProblem]] = {
    p.name: p for p in (Quadratic, Branin, Rosenbrock)
}


def get_problem(name: str, **kwargs) -> AnalyticProblem:
    """Instantiate the analytic problem called ``name`` (one of :data:`PROBLEMS`)."""
    try:
        return PROBLEMS[name](**kwargs)
    except KeyError:
        raise ValueError(f"unknown analytic problem {name!r}; known: {sorted(PROBLEMS)}") from None
