"""Digital twin: JSBSim 6-DOF flight of an ALIP reference with flex, slosh, wind and a tracker.

Importing :mod:`twin` does not start JSBSim; :func:`fly` does, once per flight.
"""

from twin.constants import GEAR_DEPLOY_TIME_S, SPEEDBRAKE_RATE_DPS
from twin.day import Gust, SensorErrors
from twin.dispersions import Dispersions, DispersionsError, Draw, flight_inputs
from twin.disturbances import Disturbances
from twin.flex import FlexMode, FlexParams
from twin.flight import fly
from twin.runway import Runway
from twin.slosh import Slosh, SloshParams
from twin.touchdown import STATUSES, FlightLog, Touchdown
from twin.vehicle import Vehicle

__all__ = [
    "GEAR_DEPLOY_TIME_S",
    "SPEEDBRAKE_RATE_DPS",
    "STATUSES",
    "Dispersions",
    "DispersionsError",
    "Disturbances",
    "Draw",
    "FlexMode",
    "FlexParams",
    "FlightLog",
    "Gust",
    "Runway",
    "SensorErrors",
    "Slosh",
    "SloshParams",
    "Touchdown",
    "Vehicle",
    "fly",
    "flight_inputs",
]
