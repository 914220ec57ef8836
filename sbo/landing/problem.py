"""The landing problem: i-loads -> ALIP reference trajectory -> digital-twin flight -> touchdown.

Inputs are the 13 i-loads (``alip.ILoads.names()``, boxes ``alip.ILoads.bounds()``); outputs are
``sink_rate_fps`` (positive down), ``horizontal_velocity_kt`` and ``downrange_ft`` at first
main-gear contact. ALIP plans with the nominal aerodynamic data (the designer's knowledge) at the
landing weight of the vehicle flown (the designer knows the weight); the twin flies ``vehicle``
(possibly with perturbed aerodynamics) under ``disturbances``.

:mod:`alip` and :mod:`twin` are imported inside the functions that fly, so that importing this
module (e.g. to build a command line) does not load casadi or JSBSim.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.config import ConfigError
from sbo.landing.spec import (
    LANDING_FAILURE_STATUSES,
    LANDING_OUTPUTS,
    LANDING_TOLERANCES,
    landing_objective,
    parse_aero,
)
from sbo.objective import Objective
from sbo.problems.protocol import Outcome, bounds_array, statuses_of

__all__ = ["LandingProblem", "build_landing_problem", "planning_vehicle", "simulation_version"]


def simulation_version() -> str:
    """SHA-256 (16 hex digits) of the alip and twin code and the vehicle models
    (:func:`twin.version.simulation_version`)."""
    from twin.version import simulation_version as version

    return version()


def planning_vehicle(vehicle: Any) -> Any:
    """ALIP's vehicle data for the vehicle flown: nominal aerodynamics at its landing weight.

    Returns None (ALIP's default, the shipped model at its own weight) when ``vehicle`` is None
    or has no weight of its own.
    """
    return None if vehicle is None else vehicle.planning_data()


class LandingProblem:
    """:class:`sbo.problems.Problem` wiring ``ILoads -> alip.solve -> twin.fly``.

    Parameters
    ----------
    vehicle : twin.Vehicle, optional
        Vehicle flown by the twin (default ``twin.Vehicle()``). Its landing weight is also the
        weight ALIP plans with.
    disturbances : twin.Disturbances, optional
        Disturbance settings of the twin (default ``twin.Disturbances()``).
    """

    problem_id = "landing"
    output_names = LANDING_OUTPUTS
    default_tolerances = LANDING_TOLERANCES
    failure_statuses = LANDING_FAILURE_STATUSES

    def __init__(self, vehicle: Any = None, disturbances: Any = None) -> None:
        from alip import ILoads

        self.vehicle = vehicle
        self.disturbances = disturbances
        self.input_names = tuple(ILoads.names())
        self.bounds = bounds_array(ILoads.bounds(), self.input_names)
        self.nominal = np.asarray(ILoads.nominal().to_vector(), dtype=float)
        self._planner = planning_vehicle(vehicle)

    def __getstate__(self) -> dict[str, Any]:
        return {"vehicle": self.vehicle, "disturbances": self.disturbances}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["vehicle"], state["disturbances"])

    def default_objective(self) -> Objective:
        """The README's landing objective."""
        return landing_objective()

    def fingerprint_extra(self) -> dict[str, Any]:
        """What besides the boxes must match on ``--resume``.

        Includes :func:`simulation_version`, so a store written by another version of ALIP, the
        twin or the vehicle model is refused instead of silently mixing evaluations.
        """
        return {
            "vehicle": repr(self.vehicle),
            "disturbances": repr(self.disturbances),
            "simulation_version": simulation_version(),
        }

    def plan(self, x: np.ndarray) -> Any:
        """ALIP's reference for i-loads ``x`` (raises ``alip.InfeasibleILoads``)."""
        from alip import ILoads, solve

        return solve(ILoads.from_vector(np.asarray(x, dtype=float)), vehicle=self._planner)

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Plan with ALIP and fly with the twin; never raises."""
        t0 = time.perf_counter()
        try:
            import twin
            from alip import InfeasibleILoads

            try:
                reference = self.plan(x)
            except InfeasibleILoads as exc:
                return Outcome.failure("infeasible", str(exc), time.perf_counter() - t0)
            kwargs: dict[str, Any] = {}
            if self.vehicle is not None:
                kwargs["vehicle"] = self.vehicle
            if self.disturbances is not None:
                kwargs["disturbances"] = self.disturbances
            td = twin.fly(reference, **kwargs)
        except Exception as exc:  # noqa: BLE001 - every failure becomes a stored outcome
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        return self.outcome(td, time.perf_counter() - t0)

    def outcome(self, td: Any, wall_s: float) -> Outcome:
        """The :class:`Outcome` of a twin touchdown (statuses the problem does not know: error)."""
        known = statuses_of(self)
        status = td.status if td.status in known else "error"
        reason = td.reason if status == td.status else f"{td.status}: {td.reason}"
        y = (td.sink_rate_fps, td.horizontal_velocity_kt, td.downrange_ft)
        if any(v is None for v in y):
            return Outcome.failure(status if status != "ok" else "error", reason, wall_s)
        return Outcome(y, status=status, reason=reason, wall_s=wall_s)

    def __repr__(self) -> str:
        return f"LandingProblem(vehicle={self.vehicle!r}, disturbances={self.disturbances!r})"


def build_landing_problem(aero: str = "", weight_lb: float | None = None) -> LandingProblem:
    """The landing problem of the command line: ``--aero`` scales and a landing weight, lb.

    Raises
    ------
    ConfigError
        A bad ``--aero`` text or a value outside the twin's range (the message names it).
    """
    try:
        scales = parse_aero(aero) if aero else {}
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    try:
        import twin

        vehicle = None
        if scales or weight_lb is not None:
            vehicle = twin.Vehicle(weight_lb=weight_lb).perturbed(**scales)
        return LandingProblem(vehicle=vehicle)
    except ImportError as exc:
        raise ConfigError(f"the landing problem needs alip and twin: {exc}") from None
    except ValueError as exc:  # e.g. a scale factor outside the twin's range
        raise ConfigError(f"--aero {aero}: {exc}") from None
