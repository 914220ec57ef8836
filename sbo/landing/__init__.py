"""The landing problem: the only part of :mod:`sbo` that knows :mod:`alip` and :mod:`twin`.

:mod:`~sbo.landing.spec` (outputs, objective, tolerances, failure kinds, ``--aero``; no alip or
twin) <- :mod:`~sbo.landing.problem` (:class:`LandingProblem`: i-loads -> ALIP -> twin) <-
:mod:`~sbo.landing.dispersed` (:class:`DispersedFlight`: a reference through one dispersion draw,
for the robust problem and the Monte Carlo) <- :mod:`~sbo.landing.robust`
(:class:`RobustLandingProblem`: the i-loads over N dispersed flights).
"""

from sbo.landing.dispersed import DispersedFlight
from sbo.landing.problem import (
    TRAJECTORY_COLUMNS,
    LandingProblem,
    Trajectory,
    build_landing_problem,
    planning_vehicle,
    simulation_version,
)
from sbo.landing.robust import (
    RobustLandingProblem,
    build_robust_landing_problem,
    load_dispersions,
)
from sbo.landing.spec import (
    AERO_KEYS,
    LANDING_FAILURE_STATUSES,
    LANDING_OUTPUTS,
    LANDING_SCALES,
    LANDING_TARGETS,
    LANDING_TOLERANCES,
    LANDING_WEIGHTS,
    landing_objective,
    parse_aero,
)

__all__ = [
    "AERO_KEYS",
    "LANDING_FAILURE_STATUSES",
    "LANDING_OUTPUTS",
    "LANDING_SCALES",
    "LANDING_TARGETS",
    "LANDING_TOLERANCES",
    "LANDING_WEIGHTS",
    "TRAJECTORY_COLUMNS",
    "DispersedFlight",
    "LandingProblem",
    "RobustLandingProblem",
    "Trajectory",
    "build_landing_problem",
    "build_robust_landing_problem",
    "load_dispersions",
    "landing_objective",
    "parse_aero",
    "planning_vehicle",
    "simulation_version",
]
