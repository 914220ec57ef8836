"""Disturbances of one flight: structural flex, propellant slosh, wind and turbulence (seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from twin.flex import FlexParams
from twin.slosh import SloshParams

__all__ = ["Disturbances", "TURBULENCE_LEVELS"]

#: Turbulence levels -> JSBSim MIL-F-8785C/MIL-HDBK-1797 (Tustin) probability-of-exceedance index
#: (3 = 1e-2 light, 4 = 1e-3 moderate, 6 = 1e-5 severe).
TURBULENCE_LEVELS = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
#: Wind speed at 20 ft AGL that sets the low-altitude turbulence intensity, kt.  Two thirds to one
#: half of MIL-F-8785C's 15 / 30 / 45 kt: at the full values the tracker loses the approach in
#: moderate and severe turbulence (the twin then reports crashed / diverged).
TURBULENCE_WIND_20FT_KT = {"none": 0.0, "light": 10.0, "moderate": 15.0, "severe": 22.5}
_WIND_MAX_KT = 40.0


@dataclass(frozen=True)
class Disturbances:
    """What perturbs the rigid-body flight.

    Attributes
    ----------
    flex : bool
        First symmetric bending mode on (:mod:`twin.flex`).
    slosh : bool
        Residual-propellant slosh on (:mod:`twin.slosh`).
    headwind_kt : float
        Steady wind along the runway, kt; positive = headwind, negative = tailwind (|w| <= 40).
    crosswind_kt : float
        Steady wind across the runway, kt; positive from the left (|w| <= 40).
    turbulence : str
        ``"none"``, ``"light"``, ``"moderate"`` or ``"severe"`` (JSBSim Tustin turbulence).
    seed : int
        Random seed of the turbulence (0 <= seed < 2**31).
    flex_params, slosh_params : FlexParams, SloshParams
        Mode parameters.
    """

    flex: bool = True
    slosh: bool = True
    headwind_kt: float = 0.0
    crosswind_kt: float = 0.0
    turbulence: str = "none"
    seed: int = 0
    flex_params: FlexParams = field(default_factory=FlexParams)
    slosh_params: SloshParams = field(default_factory=SloshParams)

    def __post_init__(self) -> None:
        for name in ("flex", "slosh"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        for name in ("headwind_kt", "crosswind_kt"):
            v = getattr(self, name)
            if (
                not isinstance(v, int | float)
                or isinstance(v, bool)
                or not math.isfinite(v)
                or abs(v) > _WIND_MAX_KT
            ):
                raise ValueError(
                    f"{name}={v!r} is out of range [-{_WIND_MAX_KT}, {_WIND_MAX_KT}] kt"
                )
        if not isinstance(self.flex_params, FlexParams):
            raise ValueError(f"flex_params must be a twin.FlexParams, got {self.flex_params!r}")
        if not isinstance(self.slosh_params, SloshParams):
            raise ValueError(f"slosh_params must be a twin.SloshParams, got {self.slosh_params!r}")
        if self.turbulence not in TURBULENCE_LEVELS:
            raise ValueError(
                f"turbulence={self.turbulence!r} is not one of {sorted(TURBULENCE_LEVELS)}"
            )
        if (
            not isinstance(self.seed, int)
            or isinstance(self.seed, bool)
            or not (0 <= self.seed < 2**31)
        ):
            raise ValueError(f"seed={self.seed!r} is out of range [0, 2**31)")

    @classmethod
    def off(cls) -> Disturbances:
        """Rigid vehicle, no slosh, still air (what ALIP's point mass assumes)."""
        return cls(flex=False, slosh=False)
