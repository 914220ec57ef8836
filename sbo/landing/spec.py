"""What the landing problem is, without flying it: outputs, objective, tolerances, ``--aero``.

Kept free of :mod:`alip` and of the twin's flight so that light users (the analytic
``landing-like`` stand-in, command-line parsing) do not load casadi or JSBSim: the ``--aero``
parser, :func:`twin.vehicle.parse_aero`, is the twin's (importing :mod:`twin` starts no JSBSim).

Default objective (README, "Objective"): targets sink 2 ft/s, horizontal velocity 195 kt,
downrange 2500 ft; scales 0.5 ft/s, 5 kt, 500 ft (twice the goal tolerances, so an output at the
edge of its tolerance contributes ``weight/2``); weights 2 (sink), 1 (velocity), 0.1 (downrange);
alpha 1 on the normalised bound violation. Goal tolerances: 0.25 ft/s, 2 kt, 250 ft.
"""

from __future__ import annotations

from sbo.objective import Objective
from twin.vehicle import AERO_KEYS, parse_aero

__all__ = [
    "AERO_KEYS",
    "LANDING_FAILURE_STATUSES",
    "LANDING_OUTPUTS",
    "LANDING_SCALES",
    "LANDING_TARGETS",
    "LANDING_TOLERANCES",
    "LANDING_WEIGHTS",
    "landing_objective",
    "parse_aero",
]

LANDING_OUTPUTS: tuple[str, ...] = ("sink_rate_fps", "horizontal_velocity_kt", "downrange_ft")
LANDING_TARGETS: dict[str, float] = {
    "sink_rate_fps": 2.0,
    "horizontal_velocity_kt": 195.0,
    "downrange_ft": 2500.0,
}
LANDING_SCALES: dict[str, float] = {
    "sink_rate_fps": 0.5,
    "horizontal_velocity_kt": 5.0,
    "downrange_ft": 500.0,
}
LANDING_WEIGHTS: dict[str, float] = {
    "sink_rate_fps": 2.0,
    "horizontal_velocity_kt": 1.0,
    "downrange_ft": 0.1,
}
LANDING_TOLERANCES: dict[str, float] = {
    "sink_rate_fps": 0.25,
    "horizontal_velocity_kt": 2.0,
    "downrange_ft": 250.0,
}
#: The twin's failure kinds beyond the engine's core statuses (``sbo.problems.CORE_STATUSES``):
#: no main-gear contact, a crash (tail strike, over the structural sink limit, nose first,
#: overturn), and a touchdown off the runway (before the threshold, past the end, off the side).
LANDING_FAILURE_STATUSES: tuple[str, ...] = (
    "no_touchdown",
    "crashed",
    "undershoot",
    "overrun",
    "off_side",
)


def landing_objective() -> Objective:
    """The README's landing objective."""
    return Objective.from_mapping(
        LANDING_OUTPUTS, LANDING_TARGETS, LANDING_SCALES, LANDING_WEIGHTS, alpha=1.0
    )
