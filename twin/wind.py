"""Wind with height and the discrete gust, written to JSBSim during the flight.

Runway frame: the runway heads north, so a headwind blows from the north (``wind-north`` < 0)
and a crosswind from the left blows east (``wind-east`` > 0).
"""

from __future__ import annotations

from typing import Any

from twin.constants import KT_PER_FPS
from twin.day import Gust
from twin.disturbances import WIND_PROFILE_TOP_FT, Disturbances

__all__ = ["WindProfile", "start_gust"]

_FPS_PER_KT = 1.0 / KT_PER_FPS
_H_REF_FT = 20.0
_H_MIN_FT = 1.0


class WindProfile:
    """Power-law wind ``w(h) = w20 (h / 20 ft)^p`` (h of the CG, held above the surface layer).

    Built only for a sheared wind (:meth:`of` returns None for a constant one, which the
    flight sets once).
    """

    __slots__ = ("north20", "east20", "p")

    def __init__(self, north20_fps: float, east20_fps: float, p: float) -> None:
        self.north20 = north20_fps
        self.east20 = east20_fps
        self.p = p

    @classmethod
    def of(cls, dist: Disturbances) -> WindProfile | None:
        """The profile of ``dist``, or None when the wind is the same at every height."""
        if dist.wind_shear_exponent == 0.0 or (
            dist.headwind_kt == 0.0 and dist.crosswind_kt == 0.0
        ):
            return None
        return cls(
            -dist.headwind_kt * _FPS_PER_KT,
            dist.crosswind_kt * _FPS_PER_KT,
            dist.wind_shear_exponent,
        )

    def factor(self, h_ft: float) -> float:
        """w(h) / w20 at CG height ``h_ft`` (NaN-safe: a NaN height gives the 20 ft wind)."""
        h = min(max(h_ft, _H_MIN_FT), WIND_PROFILE_TOP_FT) if h_ft == h_ft else _H_REF_FT
        return (h / _H_REF_FT) ** self.p

    def apply(self, fdm: Any, h_ft: float) -> None:
        """Write the wind at ``h_ft`` to the FDM."""
        f = self.factor(h_ft)
        fdm["atmosphere/wind-north-fps"] = self.north20 * f
        fdm["atmosphere/wind-east-fps"] = self.east20 * f


def start_gust(fdm: Any, gust: Gust) -> None:
    """Start the 1 - cos gust now (JSBSim ``atmosphere/cosine-gust``, local NED frame)."""
    if gust.magnitude_fps == 0.0:
        return
    fdm["atmosphere/cosine-gust/startup-duration-sec"] = gust.ramp_s
    fdm["atmosphere/cosine-gust/steady-duration-sec"] = gust.ramp_s
    fdm["atmosphere/cosine-gust/end-duration-sec"] = gust.ramp_s
    fdm["atmosphere/cosine-gust/magnitude-ft_sec"] = gust.magnitude_fps
    fdm["atmosphere/cosine-gust/frame"] = 3  # local north-east-down
    fdm["atmosphere/cosine-gust/X-velocity-ft_sec"] = -gust.horizontal_fps  # headwind: from north
    fdm["atmosphere/cosine-gust/Y-velocity-ft_sec"] = 0.0
    fdm["atmosphere/cosine-gust/Z-velocity-ft_sec"] = -gust.vertical_fps  # updraft: up
    fdm["atmosphere/cosine-gust/start"] = 1
