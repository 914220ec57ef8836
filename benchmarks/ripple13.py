"""A 13-input multimodal test problem with an infeasible region, for the comparison study.

:class:`Ripple13Infeasible` (``ripple13-infeasible``) is an evaluation problem that nothing in
the project was tuned on (``benchmarks/problem_sets.py``). It has the landing problem's shape
where it matters to the optimisers -- 13 inputs, a few of which matter most, an optimum close to
the edge of a feasible region, and a box of which more than half cannot be evaluated, with a
cheap screen for it (as ALIP's solve is for the landing problem) -- but is a known analytic
function: with ``u`` the input in [0, 1]^13, ``Q`` a fixed rotation and ``z = Q (u - u*)``,

``f(u) = sum_i w_i (z_i^2 + a (1 - cos(2 pi k z_i)))``, ``w_i`` from 1.5 down to 0.3,
``a = 0.1``, ``k = 3``,

a rotated, weighted Rastrigin bowl (about three wells per coordinate across the box, coupled by
the rotation) with ``f* = 0`` at ``u*``. The evaluation fails (status ``infeasible``, no output)
where either smooth constraint is violated:

* ``g1(u) = v . (u - 0.5) + 0.1 sin(2 pi (u_3 + u_7)) - b1 > 0`` (a curved half-space; ``v`` a
  fixed unit vector, ``b1`` puts ``u*`` 0.02 inside it), or
* ``g2(u) = mean(((u - 0.5) / 0.5)^2) - 0.38 > 0`` (too far from the box centre on average,
  like extreme i-loads).

About 58 % of the box is infeasible (4,096 scrambled Sobol points; the landing problem's Sobol
designs fly 37-50 % of their points); the optimum is feasible, 0.02 from the curved boundary.
The nominal is ``1 - u*`` (feasible, f = 1.93). Benchmark code, not the product's.
"""

from __future__ import annotations

import math

import numpy as np

from sbo.problems.analytic import AnalyticProblem
from sbo.problems.protocol import Outcome

__all__ = ["Ripple13Infeasible"]

_D = 13
_A, _K = 0.1, 3  # ripple amplitude and wells per unit length
_MARGIN = 0.02  # g1(u*) = -margin: the optimum lies just inside the curved boundary
_R2 = 0.38  # g2's threshold (the mean squared normalised distance from the centre)


def _coefficients() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(rotation Q, weights w, optimum u*, constraint normal v), fixed by one seed."""
    rng = np.random.default_rng(20261225)
    q, _ = np.linalg.qr(rng.normal(size=(_D, _D)))
    u_star = 0.3 + 0.4 * rng.random(_D)
    v = rng.normal(size=_D)
    return q, np.linspace(1.5, 0.3, _D), u_star, v / np.linalg.norm(v)


class Ripple13Infeasible(AnalyticProblem):
    """13-D rotated Rastrigin bowl on [0, 1]^13 with a screened infeasible region (module doc)."""

    name = "ripple13-infeasible"
    identity_module = "benchmarks.ripple13"
    input_names = tuple(f"x{i}" for i in range(_D))
    output_names = ("y",)
    bounds = np.tile([0.0, 1.0], (_D, 1))
    f_star = 0.0
    #: loss levels (gaps to f*) of the study
    levels: tuple[float, ...] = (1.0, 0.5, 0.25, 0.1)

    def __init__(self, delay_s: float = 0.0) -> None:
        super().__init__(delay_s)
        self._q, self._w, self.optimum, self._v = _coefficients()
        self._b1 = self._g1_raw(self.optimum) + _MARGIN

    @property
    def targets(self) -> tuple[float, ...]:  # type: ignore[override]
        return (self.f_star,)

    @property
    def nominal(self) -> np.ndarray:
        return 1.0 - self.optimum

    def _g1_raw(self, u: np.ndarray) -> float:
        return float(self._v @ (u - 0.5) + 0.1 * math.sin(2 * math.pi * (u[3] + u[7])))

    def constraints(self, x: np.ndarray) -> tuple[float, float]:
        """(g1, g2) at ``x``; the point is feasible where both are <= 0 (dimensionless)."""
        u = np.asarray(x, dtype=float)
        return self._g1_raw(u) - self._b1, float(np.mean(((u - 0.5) / 0.5) ** 2)) - _R2

    def screen(self, x: np.ndarray) -> str | None:
        """None where the problem evaluates; else which constraint is violated (no evaluation)."""
        g1, g2 = self.constraints(x)
        if g1 > 0:
            return f"analytic infeasible region: g1={g1:.3f} > 0 (curved half-space)"
        if g2 > 0:
            return f"analytic infeasible region: g2={g2:.3f} > 0 (far from the centre)"
        return None

    def evaluate(self, x: np.ndarray) -> Outcome:
        if np.shape(x) == (_D,):
            reason = self.screen(x)
            if reason is not None:
                return Outcome.failure("infeasible", reason)
        return super().evaluate(x)

    def f(self, x: np.ndarray) -> np.ndarray:
        z = self._q @ (np.asarray(x, dtype=float) - self.optimum)
        return np.array([float(np.sum(self._w * (z**2 + _A * (1 - np.cos(2 * math.pi * _K * z)))))])
