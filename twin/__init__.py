"""Digital twin: JSBSim 6-DOF flight of an ALIP reference with flex, slosh, wind and a tracker.

Importing :mod:`twin` does not start JSBSim; :func:`fly` does, once per flight.
"""

from twin.constants import GEAR_DEPLOY_TIME_S, SPEEDBRAKE_RATE_DPS
from twin.disturbances import Disturbances
from twin.flex import FlexMode, FlexParams
from twin.flight import fly
from twin.slosh import Slosh, SloshParams
from twin.touchdown import STATUSES, FlightLog, Touchdown
from twin.vehicle import Vehicle

__all__ = [
    "GEAR_DEPLOY_TIME_S",
    "SPEEDBRAKE_RATE_DPS",
    "STATUSES",
    "Disturbances",
    "FlexMode",
    "FlexParams",
    "FlightLog",
    "Slosh",
    "SloshParams",
    "Touchdown",
    "Vehicle",
    "fly",
]
