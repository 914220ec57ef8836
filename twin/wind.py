"""Wind with height and the discrete gust, written to JSBSim during the flight.

Runway frame: the runway heads north, so a headwind blows from the north (north component < 0)
and a crosswind from the left blows east (east component > 0).

The steady wind goes to JSBSim's gust channel (``atmosphere/gust-{north,east}-fps``, added to the
total wind exactly as ``atmosphere/wind-*`` is), never to ``atmosphere/wind-*``: JSBSim 1.3
(``FGWinds::Turbulence``, MIL-F-8785C/Tustin) turns its turbulence by the steady wind's azimuth
``psiw``, the rotational components as well as the linear ones. The rotational gusts p_g, q_g,
r_g are aircraft-axis quantities (from the span and the along-track gradients of w_g and v_g),
so with a wind across the runway JSBSim put the roll gust (sigma about 12 deg/s below 60 ft in
moderate turbulence) into the pitch axis: q_g's sigma went from 3 to 10 deg/s with the wind
direction (docs/dispersions.md, "Turbulence axes"). With ``psiw`` held at 0 the turbulence axes
are the runway's, which on final are the vehicle's; the linear components keep their
intensities and scale lengths (equal for u and v below 1,000 ft).
"""

from __future__ import annotations

from typing import Any

from twin.constants import KT_PER_FPS
from twin.day import Gust
from twin.disturbances import WIND_PROFILE_TOP_FT, Disturbances

__all__ = ["WindProfile", "start_gust", "write_wind"]

_FPS_PER_KT = 1.0 / KT_PER_FPS
_H_REF_FT = 20.0
_H_MIN_FT = 1.0


def write_wind(fdm: Any, north_fps: float, east_fps: float) -> None:
    """Write the steady wind (ft/s, NED) to JSBSim, with the turbulence axes on the runway.

    Through ``atmosphere/gust-*`` (module docstring); ``atmosphere/psiw-rad`` = 0 also zeroes
    ``atmosphere/wind-*``, so the turbulence azimuth stays on the runway heading.
    """
    fdm["atmosphere/psiw-rad"] = 0.0
    fdm["atmosphere/gust-north-fps"] = north_fps
    fdm["atmosphere/gust-east-fps"] = east_fps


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
        write_wind(fdm, self.north20 * f, self.east20 * f)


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
