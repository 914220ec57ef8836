"""The landing application: everything that knows the landing, on top of the :mod:`sbo` engine.

The problem and its pieces: :mod:`~sbo.landing.spec` (outputs, objective, tolerances, failure
kinds, ``--aero``; no casadi or JSBSim) <- :mod:`~sbo.landing.problem` (:class:`LandingProblem`:
i-loads -> ALIP -> twin) and :mod:`~sbo.landing.standin` (analytic stand-ins with the same
inputs and outputs) <- :mod:`~sbo.landing.dispersed` (:class:`DispersedFlight`: a reference
through one dispersion draw, for the robust problem and the Monte Carlo) <-
:mod:`~sbo.landing.robust` (:class:`RobustLandingProblem`: the i-loads over N dispersed flights;
its ``[robust]`` table is :mod:`~sbo.landing.robust_config`).

Above them: the Monte Carlo (:mod:`sbo.landing.montecarlo`, ``python -m sbo.montecarlo``), the
paper's studies (:mod:`sbo.landing.studies`), the run report's trajectory section
(:mod:`sbo.landing.report`) and the flags of ``python -m sbo.optimize``
(:mod:`sbo.landing.optimize_cli`). Nothing in the engine, :mod:`twin` or :mod:`alip` imports
this package. The landing requirements and the 3-sigma verdict of a set of flights:
:mod:`sbo.landing.requirements`, :mod:`sbo.landing.verdict` (docs/requirements.md; not yet
called by the Monte Carlo).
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
