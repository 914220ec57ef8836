"""Robust landing design: every query flies its i-loads through N dispersion draws.

:class:`DispersedFlight` is one member flight (inputs: the 13 i-loads and the draw index): ALIP
plans the i-loads with the designer's nominal knowledge (as :class:`~sbo.landing.LandingProblem`
and the Monte Carlo driver do), then the twin flies that reference through draw
``dispersions.draw(seed, index)`` (:func:`twin.dispersions.flight_inputs`). The same ``(seed,
index)`` gives the same flight in any process, so every query sees the same N days (common random
numbers) and a resumed run flies nothing twice.

:class:`RobustLandingProblem` is the expanded problem the loop optimises (:mod:`sbo.evaluators.expansion`):
its query's outcome is :func:`sbo.problems.robust.aggregate` of the member flights, scored with the
landing objective of one flight (:func:`~sbo.landing.landing_objective`) and the goal tolerances
(:data:`~sbo.landing.LANDING_TOLERANCES`). Its :meth:`~RobustLandingProblem.evaluate` flies the N
flights serially (same result, no per-flight storage).
"""

from __future__ import annotations

import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from sbo.config import ConfigError
from sbo.landing.problem import LandingProblem, build_landing_problem
from sbo.landing.robust_config import RobustConfig
from sbo.landing.spec import (
    LANDING_FAILURE_STATUSES,
    LANDING_OUTPUTS,
    LANDING_TOLERANCES,
    landing_objective,
)
from sbo.objective import Objective
from sbo.problems.protocol import Outcome
from sbo.problems.robust import aggregate, robust_objective, robust_output_names

__all__ = [
    "DispersedFlight",
    "RobustLandingProblem",
    "build_robust_landing_problem",
    "load_dispersions",
]


class DispersedFlight:
    """One dispersed flight of some i-loads: ``(i-loads..., draw index) -> touchdown``.

    Parameters
    ----------
    base : LandingProblem
        The still-air problem (its vehicle is the vehicle before dispersions; it plans).
    dispersions : twin.Dispersions
        The dispersion set.
    seed : int
        Seed of the draws.
    n : int
        Number of draws (the box of the index is [0, n - 1]).
    """

    problem_id = "landing-dispersed-flight"
    output_names = LANDING_OUTPUTS
    failure_statuses = LANDING_FAILURE_STATUSES

    def __init__(self, base: LandingProblem, dispersions: Any, seed: int, n: int) -> None:
        self.base = base
        self.dispersions = dispersions
        self.seed = int(seed)
        self.n = int(n)
        self.input_names = (*base.input_names, "draw_index")
        self.bounds = np.vstack([base.bounds, [[0.0, float(max(self.n - 1, 0))]]])
        self._last: tuple[tuple[float, ...], Any] | None = None  # the last plan (per process)

    def __getstate__(self) -> dict[str, Any]:
        return {"base": self.base, "d": self.dispersions, "seed": self.seed, "n": self.n}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["base"], state["d"], state["seed"], state["n"])

    def _plan(self, iloads: np.ndarray) -> Any:
        """ALIP's reference (or the ``InfeasibleILoads`` it raised), reused for the same i-loads."""
        key = tuple(float(v) for v in iloads)
        if self._last is None or self._last[0] != key:
            from alip import InfeasibleILoads

            try:
                self._last = (key, self.base.plan(iloads))
            except InfeasibleILoads as exc:
                self._last = (key, exc)
        return self._last[1]

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Plan the i-loads ``x[:-1]`` and fly draw ``x[-1]``; never raises."""
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=float)
        try:
            import twin
            from twin.dispersions import flight_inputs

            reference = self._plan(x[:-1])
            if isinstance(reference, Exception):
                return Outcome.failure("infeasible", str(reference), time.perf_counter() - t0)
            draw = self.dispersions.draw(self.seed, int(round(float(x[-1]))))
            vehicle = self.base.vehicle if self.base.vehicle is not None else twin.Vehicle()
            flown, disturbances = flight_inputs(draw, vehicle, float(reference.touchdown.time_s))
            td = twin.fly(reference, vehicle=flown, disturbances=disturbances)
        except Exception as exc:  # noqa: BLE001 - every failure becomes a stored outcome
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        return self.base.outcome(td, time.perf_counter() - t0)

    def __repr__(self) -> str:
        return f"DispersedFlight(base={self.base!r}, seed={self.seed}, n={self.n})"


class RobustLandingProblem:
    """The landing problem scored over N dispersed flights per query (module docstring).

    Parameters
    ----------
    base : LandingProblem
        The still-air problem.
    dispersions : twin.Dispersions
        The dispersion set of the flights.
    config : RobustConfig
        N, seed, statistic, surrogate target.
    """

    problem_id = "landing-robust"
    failure_statuses = LANDING_FAILURE_STATUSES

    def __init__(self, base: LandingProblem, dispersions: Any, config: RobustConfig) -> None:
        self.base = base
        self.dispersions = dispersions
        self.config = config
        self.input_names = base.input_names
        self.bounds = base.bounds
        self.nominal = base.nominal
        self.output_names = robust_output_names(config.surrogate, LANDING_OUTPUTS)
        self.n_members = config.n
        self.flight_objective = landing_objective()
        self.flight_tolerances = tuple(LANDING_TOLERANCES[n] for n in LANDING_OUTPUTS)
        self._flight = DispersedFlight(base, dispersions, config.seed, config.n)

    def default_objective(self) -> Objective:
        """Loss = the robust loss (auxiliary outputs weigh 0)."""
        return robust_objective(self.output_names)

    def fingerprint_extra(self) -> dict[str, Any]:
        """The still-air problem's, plus the robust settings and the resolved dispersion set."""
        robust = self.config.to_dict()
        robust.pop("dispersions")  # the resolved set below is what matters
        return {
            **self.base.fingerprint_extra(),
            "robust": robust,
            "dispersions": self.dispersions.to_dict(),
        }

    # ------------------------------------------------------------------ expanded problem
    def member_problem(self) -> DispersedFlight:
        """The problem of one member flight."""
        return self._flight

    def member_inputs(self, x: Any, j: int) -> tuple[float, ...]:
        """Inputs of member flight ``j`` of query ``x``: the i-loads and the draw index."""
        return (*(float(v) for v in x), float(j))

    def aggregate(self, outcomes: list[Outcome]) -> Outcome:
        """The query's outcome from its N flights (in draw order): :func:`sbo.problems.robust.aggregate`."""
        return aggregate(outcomes, self.flight_objective, self.flight_tolerances, self.config)

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Fly the N draws one after the other and aggregate (no per-flight storage)."""
        from sbo.evaluators.base import evaluate_once

        flights = [
            evaluate_once(self._flight, self.member_inputs(x, j)) for j in range(self.n_members)
        ]
        return self.aggregate(flights)

    def __repr__(self) -> str:
        return f"RobustLandingProblem(base={self.base!r}, config={self.config!r})"


def load_dispersions(config: RobustConfig) -> Any:
    """The dispersion set of ``config``: a file, an inline table, or the default set.

    A file or table without its own ``turbulence`` takes ``config.turbulence``.

    Raises
    ------
    ConfigError
        Unreadable file, bad TOML, or a dispersion set ``twin`` refuses (the message names it).
    """
    from twin.dispersions import Dispersions, DispersionsError

    spec = config.dispersions
    try:
        if isinstance(spec, str) and spec:
            try:
                data = tomllib.loads(Path(spec).read_text())
            except OSError as exc:
                raise ConfigError(
                    f"robust.dispersions: cannot read {spec}: {exc.strerror}"
                ) from None
            except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
                raise ConfigError(f"robust.dispersions: {spec} is not valid TOML: {exc}") from None
            spec = data.get("dispersions", data)
        if not spec:
            return Dispersions.default(config.turbulence)
        return Dispersions.from_mapping({"turbulence": config.turbulence, **dict(spec)})
    except DispersionsError as exc:
        raise ConfigError(f"robust.dispersions: {exc}") from None


def build_robust_landing_problem(aero: str, config: RobustConfig) -> RobustLandingProblem:
    """The robust landing problem of the command line (``--aero`` and ``[robust]``)."""
    base = build_landing_problem(aero)
    try:
        dispersions = load_dispersions(config)
    except ImportError as exc:
        raise ConfigError(f"--robust needs twin.dispersions: {exc}") from None
    return RobustLandingProblem(base, dispersions, config)
