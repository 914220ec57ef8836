"""Standard black-box test functions from the BO literature, for the method comparison study.

Ackley, Styblinski-Tang and Levy in 10 dimensions, with the usual domains (Surjanovic & Bingham, "Virtual Library of
Simulation Experiments"; the BoTorch test-function suite). Each has one output ``y``; the
objective is ``|y - f*|`` (the gap to the known global minimum ``f*``), so a loss level is a gap.
``levels`` are the gaps the study reports simulations-to-level for. Some of their seeds chose
defaults (the ensemble's on Ackley-10 and Styblinski-Tang-10): ``benchmarks/problem_sets.py``
declares which seeds are tuning and which evaluation seeds. :data:`STUDY_PROBLEMS` also holds
the 13-D ``ripple13-infeasible`` (``benchmarks/ripple13.py``). Benchmark code, not the
product's: ``benchmarks/study_comparison.py`` imports it as ``from testfunctions import ...``.
"""

from __future__ import annotations

import math

import numpy as np
from ripple13 import Ripple13Infeasible

from sbo.problems.analytic import AnalyticProblem

__all__ = ["STUDY_PROBLEMS", "Ackley10", "Levy10", "StyblinskiTang10"]

_D = 10


class _Literature(AnalyticProblem):
    identity_module = "sbo.baselines.testfunctions"  # where the published stores were written
    input_names = tuple(f"x{i}" for i in range(_D))
    output_names = ("y",)
    #: loss levels (gaps to f*) of the study
    levels: tuple[float, ...] = ()
    f_star = 0.0

    @property
    def targets(self) -> tuple[float, ...]:  # type: ignore[override]
        return (self.f_star,)


class Ackley10(_Literature):
    """Ackley on [-32.768, 32.768]^10, f* = 0 at 0; nominal: the box centre shifted (the
    optimum itself is the centre)."""

    name = "ackley10"
    bounds = np.tile([-32.768, 32.768], (_D, 1))
    optimum = np.zeros(_D)
    levels = (10.0, 5.0, 3.0, 1.0)

    @property
    def nominal(self) -> np.ndarray:
        return np.full(_D, 16.384)

    def f(self, x: np.ndarray) -> np.ndarray:
        a, b, c = 20.0, 0.2, 2 * math.pi
        r = -a * math.exp(-b * math.sqrt(np.mean(x**2))) - math.exp(np.mean(np.cos(c * x)))
        return np.array([r + a + math.e])


class StyblinskiTang10(_Literature):
    """Styblinski-Tang on [-5, 5]^10, f* = -39.16599 d at x_i = -2.903534."""

    name = "styblinski-tang10"
    bounds = np.tile([-5.0, 5.0], (_D, 1))
    optimum = np.full(_D, -2.903534)
    f_star = -39.16599 * _D
    levels = (150.0, 100.0, 50.0, 25.0)

    def f(self, x: np.ndarray) -> np.ndarray:
        return np.array([0.5 * float(np.sum(x**4 - 16 * x**2 + 5 * x))])


class Levy10(_Literature):
    """Levy on [-10, 10]^10, f* = 0 at x_i = 1; nominal x_i = -6."""

    name = "levy10"
    bounds = np.tile([-10.0, 10.0], (_D, 1))
    optimum = np.ones(_D)
    levels = (10.0, 5.0, 2.0, 1.0)

    @property
    def nominal(self) -> np.ndarray:  # the box centre is already within 1.5 of f*
        return np.full(_D, -6.0)

    def f(self, x: np.ndarray) -> np.ndarray:
        w = 1 + (x - 1) / 4
        s = math.sin(math.pi * w[0]) ** 2
        s += float(np.sum((w[:-1] - 1) ** 2 * (1 + 10 * np.sin(math.pi * w[:-1] + 1) ** 2)))
        s += (w[-1] - 1) ** 2 * (1 + math.sin(2 * math.pi * w[-1]) ** 2)
        return np.array([s])


STUDY_PROBLEMS = {p.name: p for p in (Ackley10, StyblinskiTang10, Levy10, Ripple13Infeasible)}
