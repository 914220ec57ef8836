"""Autolanding I-load Program (ALIP): 13 i-loads -> approach-and-landing reference trajectory.

Importing :mod:`alip` is cheap: the casadi functions are built on the first :func:`solve`.
"""

from alip.errors import ILoadsError, InfeasibleILoads
from alip.geometry import Geometry
from alip.iloads import ILoads
from alip.reference import PredictedTouchdown, Reference, SolveStats, SpeedbrakeSchedule
from alip.solve import solve
from alip.vehicle import VehicleData, VehicleDataError, load_vehicle

__all__ = [
    "Geometry",
    "ILoads",
    "ILoadsError",
    "InfeasibleILoads",
    "PredictedTouchdown",
    "Reference",
    "SolveStats",
    "SpeedbrakeSchedule",
    "VehicleData",
    "VehicleDataError",
    "load_vehicle",
    "solve",
]
