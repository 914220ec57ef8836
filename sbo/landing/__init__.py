"""The landing problem: the only part of :mod:`sbo` that knows :mod:`alip` and :mod:`twin`.

:mod:`~sbo.landing.spec` (outputs, objective, tolerances, failure kinds, ``--aero``; no alip or
twin) <- :mod:`~sbo.landing.problem` (:class:`LandingProblem`: i-loads -> ALIP -> twin).
"""

from sbo.landing.problem import (
    LandingProblem,
    build_landing_problem,
    planning_vehicle,
    simulation_version,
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
    "LandingProblem",
    "build_landing_problem",
    "landing_objective",
    "parse_aero",
    "planning_vehicle",
    "simulation_version",
]
