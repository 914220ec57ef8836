"""Analytic test problems with known optima (cheap stand-ins for the landing simulation).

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

from sbo.landing.spec import (
    LANDING_OUTPUTS,
    LANDING_SCALES,
    LANDING_TARGETS,
    LANDING_TOLERANCES,
    LANDING_WEIGHTS,
)
from sbo.objective import Objective
from sbo.problems.protocol import Outcome

__all__ = [
    "PROBLEMS",
    "AnalyticProblem",
    "Branin",
    "FailingRegion",
    "LandingLike",
    "NaNRegion",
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

    @property
    def problem_id(self) -> str:
        """Identity in store fingerprints: ``"sbo.problems.<Class>"`` for the classes here (their
        module path before the ``sbo.problems`` package, so existing stores still resume), else
        ``"<module>.<Class>"``."""
        cls = type(self)
        module = "sbo.problems" if cls.__module__ == __name__ else cls.__module__
        return f"{module}.{cls.__qualname__}"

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


def _landing_like_coefficients() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(20240613)
    a = rng.normal(size=(3, 13)) * np.linspace(1.5, 0.2, 13)  # a few inputs matter most
    b = rng.normal(size=(3, 13)) * 0.4 * np.linspace(1.0, 0.2, 13)
    u_star = 0.25 + 0.5 * rng.random(13)
    return a, b, u_star


class LandingLike(AnalyticProblem):
    """13 inputs, 3 outputs shaped like the landing problem, with a known zero-loss optimum.

    Inputs are the 13 i-load names with the wide original design boxes (wider than ILoads.bounds()); with ``u`` the input normalised
    to [0, 1] and ``u*`` a fixed interior point, sink rate and velocity are
    ``y_i = t_i + s_i * (A_i . (u - u*) + B_i . sin(pi (u - u*))^2)`` and downrange is
    ``t_3 - s_3 * sum_j c_j (u_j - u*_j)^2`` -- it reaches its target only at ``u*`` (as in the
    paper, where the downrange target cannot be reached and the optimiser maximises it). Smooth,
    nonlinear, with the unique zero-loss optimum ``u*`` and a loss of ~0.8 at the box centre.
    """

    name = "landing-like"
    input_names = (
        "qbar_ref_psf",
        "v_land_keas",
        "gamma_steep_deg",
        "x_zero_ft",
        "h_flare_ft",
        "h_cloop_ft",
        "r_flare_ft",
        "sigma_ft",
        "gamma_shallow_deg",
        "x_aim_ft",
        "h_final_flare_ft",
        "hdot_final_fps",
        "h_gear_ft",
    )
    output_names = LANDING_OUTPUTS
    bounds = np.array(
        [
            [230, 350],
            [170, 220],
            [-24, -15],
            [-9000, -5000],
            [1500, 2500],
            [1200, 2200],
            [15000, 45000],
            [400, 2000],
            [-3.5, -0.5],
            [0, 2500],
            [20, 100],
            [-5, -1],
            [150, 500],
        ],
        dtype=float,
    )
    targets = tuple(LANDING_TARGETS[n] for n in LANDING_OUTPUTS)
    scales = tuple(LANDING_SCALES[n] for n in LANDING_OUTPUTS)
    weights = tuple(LANDING_WEIGHTS[n] for n in LANDING_OUTPUTS)
    default_tolerances = dict(LANDING_TOLERANCES)

    def __init__(self, delay_s: float = 0.0) -> None:
        super().__init__(delay_s)
        self._a, self._b, self._u_star = _landing_like_coefficients()
        self._c = 4.0 * np.abs(self._a).mean(axis=0)
        self.optimum = self.bounds[:, 0] + self._u_star * np.ptp(self.bounds, axis=1)

    def f(self, x: np.ndarray) -> np.ndarray:
        u = (x - self.bounds[:, 0]) / np.ptp(self.bounds, axis=1)
        du = u - self._u_star
        z = self._a @ du + self._b @ np.sin(math.pi * du) ** 2
        z[2] = -np.sum(self._c * du**2)
        return np.asarray(self.targets) + np.asarray(self.scales) * z


class FailingRegion(LandingLike):
    """:class:`LandingLike` whose evaluations fail (status ``crashed``) where ``u_0 > 0.8``."""

    name = "landing-like-failing"
    failure_statuses = ("crashed",)

    def evaluate(self, x: np.ndarray) -> Outcome:
        u0 = (x[0] - self.bounds[0, 0]) / (self.bounds[0, 1] - self.bounds[0, 0])
        if u0 > 0.8:
            return Outcome.failure("crashed", f"analytic failing region: u0={u0:.3f} > 0.8")
        return super().evaluate(x)


class NaNRegion(LandingLike):
    """:class:`LandingLike` returning NaN outputs (status becomes ``diverged``) where ``u_1 < 0.15``."""

    name = "landing-like-nan"

    def f(self, x: np.ndarray) -> np.ndarray:
        u1 = (x[1] - self.bounds[1, 0]) / (self.bounds[1, 1] - self.bounds[1, 0])
        y = super().f(x)
        return np.full_like(y, np.nan) if u1 < 0.15 else y


PROBLEMS: dict[str, Callable[[], AnalyticProblem]] = {
    p.name: p for p in (LandingLike, FailingRegion, NaNRegion, Quadratic, Branin, Rosenbrock)
}


def get_problem(name: str, **kwargs) -> AnalyticProblem:
    """Instantiate the analytic problem called ``name`` (one of :data:`PROBLEMS`)."""
    try:
        return PROBLEMS[name](**kwargs)
    except KeyError:
        raise ValueError(f"unknown analytic problem {name!r}; known: {sorted(PROBLEMS)}") from None
