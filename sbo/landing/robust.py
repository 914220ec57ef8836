"""Robust landing design: every query flies its i-loads through N dispersion draws.

:class:`~sbo.landing.dispersed.DispersedFlight` (configuration ``robust_member``) is one member
flight (inputs: the 13 i-loads and the draw index): ALIP plans the i-loads with the designer's
nominal knowledge (as :class:`~sbo.landing.LandingProblem` and the Monte Carlo driver do), then
the twin flies that reference through draw ``dispersions.draw(seed, index)``
(:func:`twin.dispersions.flight_inputs`). The same ``(seed, index)`` gives the same flight in any
process, so every query sees the same N days (common random numbers) and a resumed run flies
nothing twice. The member flights are stored in the run ``<run_id>/flights``
(:attr:`RobustLandingProblem.member_run_suffix`).

:class:`RobustLandingProblem` is the expanded problem the loop optimises (:mod:`sbo.evaluators.expansion`):
its query's outcome is :func:`sbo.problems.robust.aggregate` of the member flights, scored with the
landing objective of one flight (:func:`~sbo.landing.landing_objective`) and the goal tolerances
(:data:`~sbo.landing.LANDING_TOLERANCES`). Its :meth:`~RobustLandingProblem.evaluate` flies the N
flights serially (same result, no per-flight storage).

**Chance constraints.** With ``robust.requirements`` the member flights record what the
requirements read, and the query's outputs go on with one normalised chance-constraint margin
per requirement (``cc_<name>``, :mod:`sbo.landing.robust_chance`), named by
:attr:`RobustLandingProblem.constraint_outputs` (outputs that must be >= 0; the engine's search
and ranking read only that). The robust loss is the same statistic of the same landing loss.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from sbo.config import ConfigError
from sbo.landing.dispersed import DispersedFlight
from sbo.landing.problem import LandingProblem, build_landing_problem
from sbo.landing.robust_chance import ChanceConstraints, member_flights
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
    "RobustLandingProblem",
    "build_robust_landing_problem",
    "load_dispersions",
]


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
    #: its member run is ``<run_id>/flights`` (:func:`sbo.evaluators.expansion.member_run_id`)
    member_run_suffix = "flights"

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
        self.chance = chance_constraints(config)
        #: outputs that must be >= 0 (the chance constraints; empty without requirements)
        self.constraint_outputs: tuple[str, ...] = self.chance.names if self.chance else ()
        self.output_names = (*self.output_names, *self.constraint_outputs)
        self._flight = DispersedFlight.robust_member(
            base, dispersions, config.seed, config.n, record=self.chance is not None
        )

    def default_objective(self) -> Objective:
        """Loss = the robust loss (auxiliary outputs weigh 0)."""
        return robust_objective(self.output_names)

    def fingerprint_extra(self) -> dict[str, Any]:
        """The still-air problem's, plus the robust settings and the resolved dispersion set."""
        robust = self.config.fingerprint_dict()
        robust.pop("dispersions")  # the resolved set below is what matters
        extra = {
            **self.base.fingerprint_extra(),
            "robust": robust,
            "dispersions": self.dispersions.to_dict(),
        }
        if self.chance is not None:  # the resolved requirement set, not the file name
            extra["chance"] = self.chance.to_dict()
        return extra

    # ------------------------------------------------------------------ expanded problem
    def member_problem(self) -> DispersedFlight:
        """The problem of one member flight."""
        return self._flight

    def member_inputs(self, x: Any, j: int) -> tuple[float, ...]:
        """Inputs of member flight ``j`` of query ``x``: the i-loads and the draw index."""
        return (*(float(v) for v in x), float(j))

    def aggregate(self, outcomes: list[Outcome]) -> Outcome:
        """The query's outcome from its N flights (in draw order): :func:`sbo.problems.robust.aggregate`,
        then the chance-constraint margins (module docstring)."""
        if self.chance is None:
            return aggregate(outcomes, self.flight_objective, self.flight_tolerances, self.config)
        k = len(LANDING_OUTPUTS)
        landing = [dataclasses.replace(o, y=o.y[:k]) if o.y else o for o in outcomes]
        out = aggregate(landing, self.flight_objective, self.flight_tolerances, self.config)
        if not out.ok:
            return out
        flights = member_flights(outcomes, self._flight.output_names)
        return dataclasses.replace(out, y=(*out.y, *self.chance.margins(flights)))

    def screen(self, x: np.ndarray) -> str | None:
        """ALIP's verdict on the i-loads (:meth:`LandingProblem.screen`): every member flight
        plans them the same way, so a rejected query would fail in all its N flights."""
        return self.base.screen(x)

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Fly the N draws one after the other and aggregate (no per-flight storage)."""
        from sbo.evaluators.base import evaluate_once

        flights = [
            evaluate_once(self._flight, self.member_inputs(x, j)) for j in range(self.n_members)
        ]
        return self.aggregate(flights)

    def __repr__(self) -> str:
        return f"RobustLandingProblem(base={self.base!r}, config={self.config!r})"


def chance_constraints(config: RobustConfig) -> ChanceConstraints | None:
    """The chance constraints of ``robust.requirements`` (None when not set)."""
    if not config.chance:
        return None
    from sbo.landing.dispersed import record_outputs
    from sbo.landing.montecarlo.decide import load_requirements
    from twin.runway import Runway

    return ChanceConstraints(
        load_requirements(config.requirements, Runway()), set(record_outputs()), config.estimator
    )


def load_dispersions(config: RobustConfig) -> Any:
    """The dispersion set of ``config``: a file, an inline table, or the default set.

    A file or table without its own ``turbulence`` takes ``config.turbulence``.

    Raises
    ------
    ConfigError
        Unreadable file, bad TOML, or a dispersion set ``twin`` refuses (the message names it).
    """
    from twin.dispersions import Dispersions, DispersionsError

    try:
        spec = config.dispersion_spec()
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
