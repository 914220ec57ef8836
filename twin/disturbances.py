"""Disturbances of one flight: structural flex, propellant slosh, wind, turbulence, gust,
atmosphere and sensor errors (seeded)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from twin.day import Gust, SensorErrors
from twin.flex import FlexParams
from twin.slosh import SloshParams

__all__ = [
    "Disturbances",
    "Gust",
    "SensorErrors",
    "TURBULENCE_LEVELS",
    "TURBULENCE_SEEDS",
    "TURBULENCE_WIND_20FT_KT",
    "jsbsim_seed",
]

#: Turbulence levels -> JSBSim MIL-F-8785C/MIL-HDBK-1797 (Tustin) probability-of-exceedance index
#: (3 = 1e-2 light, 4 = 1e-3 moderate, 6 = 1e-5 severe).
TURBULENCE_LEVELS = {"none": 0, "light": 3, "moderate": 4, "severe": 6}
#: Number of distinct turbulence seeds: ``seed`` is in ``[0, TURBULENCE_SEEDS)``. JSBSim's
#: generator is a minimal-standard linear congruential engine modulo 2**31 - 1, which takes a
#: seed modulo 2**31 - 1 and a seed of 0 as 1 (so 0, 1 and 2**31 - 1 gave the same turbulence);
#: it has 2**31 - 2 distinct seeds, 1 .. 2**31 - 2.
TURBULENCE_SEEDS = 2**31 - 2


def jsbsim_seed(seed: int) -> int:
    """JSBSim's ``simulation/randomseed`` for a turbulence seed in ``[0, TURBULENCE_SEEDS)``.

    One to one: every seed from 1 is passed on unchanged, and 0, which JSBSim would take as 1,
    becomes 2**31 - 2, the one JSBSim seed no other ``seed`` reaches.

    Examples
    --------
    >>> jsbsim_seed(0), jsbsim_seed(1), jsbsim_seed(TURBULENCE_SEEDS - 1)
    (2147483646, 1, 2147483645)
    """
    return seed if seed else TURBULENCE_SEEDS


#: Wind speed at 20 ft AGL that sets the low-altitude turbulence intensity, kt: MIL-F-8785C
#: (3.7.2.1) and MIL-HDBK-1797 light / moderate / severe, W20 = 15 / 30 / 45 kt (full intensity).
TURBULENCE_WIND_20FT_KT = {"none": 0.0, "light": 15.0, "moderate": 30.0, "severe": 45.0}
_WIND_MAX_KT = 40.0
#: The wind profile w(h) = w20 (h / 20 ft)^p holds above this height (top of the surface layer).
WIND_PROFILE_TOP_FT = 1000.0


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
        Random seed of the turbulence (0 <= seed < 2**31 - 2, :data:`TURBULENCE_SEEDS`; each
        gives its own turbulence, :func:`jsbsim_seed`).
    flex_params, slosh_params : FlexParams, SloshParams
        Mode parameters.
    wind_shear_exponent : float
        p of the power-law wind profile ``w(h) = w(20 ft) (h / 20 ft)^p``, held constant above
        :data:`WIND_PROFILE_TOP_FT`; ``headwind_kt`` and ``crosswind_kt`` are then the 20 ft
        winds. 0 (default) = the same wind at every height; 1/7 is the neutral open-terrain
        profile (0 <= p <= 0.5).
    turbulence_w20_kt : float or None
        Wind at 20 ft that sets the turbulence intensity, kt (0-90); None = the level's
        MIL-spec value (:data:`TURBULENCE_WIND_20FT_KT`).
    gust : Gust or None
        One discrete 1 - cos gust.
    delta_t_r : float
        Temperature offset of the standard atmosphere, deg R (|dT| <= 60).
    sensors : SensorErrors or None
        Navigation and air-data errors (None = perfect sensors).
    """

    flex: bool = True
    slosh: bool = True
    headwind_kt: float = 0.0
    crosswind_kt: float = 0.0
    turbulence: str = "none"
    seed: int = 0
    flex_params: FlexParams = field(default_factory=FlexParams)
    slosh_params: SloshParams = field(default_factory=SloshParams)
    wind_shear_exponent: float = 0.0
    turbulence_w20_kt: float | None = None
    gust: Gust | None = None
    delta_t_r: float = 0.0
    sensors: SensorErrors | None = None

    def __post_init__(self) -> None:
        self._check_day()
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
            or not (0 <= self.seed < TURBULENCE_SEEDS)
        ):
            raise ValueError(f"seed={self.seed!r} is out of range [0, 2**31 - 2)")

    def _check_day(self) -> None:
        checks = {"wind_shear_exponent": (0.0, 0.5), "delta_t_r": (-60.0, 60.0)}
        if self.turbulence_w20_kt is not None:
            checks["turbulence_w20_kt"] = (0.0, 90.0)
        for name, (lo, hi) in checks.items():
            v = getattr(self, name)
            if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"{name} must be a finite number in [{lo}, {hi}], got {v!r}")
            if not lo <= v <= hi:
                raise ValueError(f"{name}={v!r} is out of range [{lo}, {hi}]")
        if self.gust is not None and not isinstance(self.gust, Gust):
            raise ValueError(f"gust must be a twin.Gust or None, got {self.gust!r}")
        if self.sensors is not None and not isinstance(self.sensors, SensorErrors):
            raise ValueError(f"sensors must be a twin.SensorErrors or None, got {self.sensors!r}")

    @property
    def w20_kt(self) -> float:
        """Wind at 20 ft that sets the turbulence intensity, kt."""
        if self.turbulence_w20_kt is not None:
            return float(self.turbulence_w20_kt)
        return TURBULENCE_WIND_20FT_KT[self.turbulence]

    @classmethod
    def off(cls) -> Disturbances:
        """Rigid vehicle, no slosh, still air (what ALIP's point mass assumes)."""
        return cls(flex=False, slosh=False)
