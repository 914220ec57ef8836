"""The dispersion sources: one distribution each, the named default set, and their limits.

Basis of every default: docs/dispersions.md (and :mod:`twin.dispersions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = [
    "DEFAULT_SOURCES",
    "DISTRIBUTIONS",
    "HARD_LIMITS",
    "NOMINAL",
    "DispersionsError",
    "Source",
    "WIND_LIMITS_KT",
]

DISTRIBUTIONS = ("normal", "uniform", "fixed")

#: Orbiter landing wind limits, kt: headwind <= 25, tailwind <= 10 (average), crosswind <= 15.
WIND_LIMITS_KT = {"headwind_kt": (-10.0, 25.0), "crosswind_kt": (-15.0, 15.0)}


class DispersionsError(ValueError):
    """A dispersion set that cannot be used; the message names the key and the allowed range."""


@dataclass(frozen=True)
class Source:
    """One dispersed quantity.

    Attributes
    ----------
    distribution : str
        ``"normal"`` (``mean``, ``sigma``), ``"uniform"`` (on [``lo``, ``hi``]) or ``"fixed"``
        (always ``mean``).
    mean, sigma : float
        Mean and standard deviation, in ``unit``.
    lo, hi : float
        Clip bounds of a normal draw, the range of a uniform one, in ``unit``.
    unit : str
        Physical unit, for reports.
    """

    distribution: str = "normal"
    mean: float = 0.0
    sigma: float = 0.0
    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""

    def validate(self, name: str) -> None:
        """Raise :class:`DispersionsError` naming ``name`` when the source is unusable."""
        if self.distribution not in DISTRIBUTIONS:
            raise DispersionsError(
                f"dispersions.{name}.distribution={self.distribution!r}: use one of {DISTRIBUTIONS}"
            )
        for attr in ("mean", "sigma", "lo", "hi"):
            v = getattr(self, attr)
            if not isinstance(v, int | float) or isinstance(v, bool) or math.isnan(v):
                raise DispersionsError(f"dispersions.{name}.{attr}={v!r} must be a number")
        if not math.isfinite(self.mean) or not math.isfinite(self.sigma):
            raise DispersionsError(f"dispersions.{name}: mean and sigma must be finite")
        if self.sigma < 0:
            raise DispersionsError(f"dispersions.{name}.sigma={self.sigma!r} must be >= 0")
        if not self.lo <= self.hi:
            raise DispersionsError(f"dispersions.{name}: lo={self.lo!r} must be <= hi={self.hi!r}")
        if self.distribution == "uniform" and not (
            math.isfinite(self.lo) and math.isfinite(self.hi)
        ):
            raise DispersionsError(f"dispersions.{name}: a uniform source needs finite lo and hi")
        if self.distribution != "uniform" and not self.lo <= self.mean <= self.hi:
            raise DispersionsError(
                f"dispersions.{name}.mean={self.mean!r} is outside [lo, hi] = [{self.lo}, {self.hi}]"
            )

    def sample(self, rng: np.random.Generator) -> float:
        """One value (always consumes exactly one standard variate, so the order stays fixed)."""
        z = float(rng.standard_normal())
        u = 0.5 * (1.0 + math.erf(z / math.sqrt(2.0)))
        if self.distribution == "fixed":
            return float(self.mean)
        if self.distribution == "uniform":
            return float(self.lo + (self.hi - self.lo) * u)
        return float(min(max(self.mean + self.sigma * z, self.lo), self.hi))

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (infinite bounds as None)."""
        d: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        for k in ("lo", "hi"):
            if not math.isfinite(d[k]):
                d[k] = None
        return d


def _n(mean: float, sigma: float, lo: float, hi: float, unit: str) -> Source:
    return Source("normal", mean, sigma, lo, hi, unit)


#: The named default set (module docstring and docs/dispersions.md give the basis).
DEFAULT_SOURCES: dict[str, Source] = {
    "headwind_kt": _n(5.0, 7.0, -10.0, 25.0, "kt"),
    "crosswind_kt": _n(0.0, 5.0, -15.0, 15.0, "kt"),
    "wind_shear_exponent": Source("fixed", 1.0 / 7.0, 0.0, 0.0, 0.5, ""),
    "gust_vertical_fps": _n(0.0, 4.0, -12.0, 12.0, "ft/s"),
    "gust_horizontal_fps": _n(0.0, 4.0, -12.0, 12.0, "ft/s"),
    "gust_ramp_s": Source("uniform", 2.0, 0.0, 1.0, 3.0, "s"),
    "gust_time_fraction": Source("uniform", 0.5, 0.0, 0.05, 0.95, ""),
    "weight_lb": _n(215_000.0, 5_000.0, 200_000.0, 230_000.0, "lb"),
    "cg_x_in": _n(0.0, 4.0, -12.0, 12.0, "in"),
    "cg_z_in": _n(0.0, 1.5, -4.0, 4.0, "in"),
    "cl_scale": _n(1.0, 0.02, 0.9, 1.1, ""),
    "cd_scale": _n(1.0, 0.037, 0.85, 1.15, ""),
    "cm_scale": _n(1.0, 0.043, 0.85, 1.15, ""),
    "elevon_scale": _n(1.0, 0.05, 0.8, 1.2, ""),
    "speedbrake_scale": _n(1.0, 0.05, 0.8, 1.2, ""),
    "ground_effect_scale": _n(1.0, 0.15, 0.5, 1.5, ""),
    "delta_t_r": _n(0.0, 9.0, -27.0, 27.0, "R"),
    "altitude_bias_ft": _n(0.0, 2.0, -6.0, 6.0, "ft"),
    "altitude_noise_ft": Source("fixed", 1.0, 0.0, 0.0, 10.0, "ft"),
    "airspeed_bias_kt": _n(0.0, 1.5, -4.5, 4.5, "kt"),
    "nz_bias_g": _n(0.0, 0.005, -0.015, 0.015, "g"),
    "nz_noise_g": Source("fixed", 0.005, 0.0, 0.0, 0.1, "g"),
    "q_bias_dps": _n(0.0, 0.05, -0.15, 0.15, "deg/s"),
    "q_noise_dps": Source("fixed", 0.05, 0.0, 0.0, 1.0, "deg/s"),
}

#: Hard physical limits of a drawn value (beyond these the twin cannot represent it).
HARD_LIMITS: dict[str, tuple[float, float]] = {
    **WIND_LIMITS_KT,
    "wind_shear_exponent": (0.0, 0.5),
    "gust_vertical_fps": (-30.0, 30.0),
    "gust_horizontal_fps": (-30.0, 30.0),
    "gust_ramp_s": (0.2, 10.0),
    "gust_time_fraction": (0.0, 1.0),
    "weight_lb": (180_000.0, 250_000.0),
    "cg_x_in": (-30.0, 30.0),
    "cg_z_in": (-10.0, 10.0),
    "cl_scale": (0.5, 1.5),
    "cd_scale": (0.5, 1.5),
    "cm_scale": (0.5, 1.5),
    "elevon_scale": (0.5, 1.5),
    "speedbrake_scale": (0.5, 1.5),
    "ground_effect_scale": (0.0, 2.0),
    "delta_t_r": (-60.0, 60.0),
    "altitude_bias_ft": (-50.0, 50.0),
    "altitude_noise_ft": (0.0, 10.0),
    "airspeed_bias_kt": (-15.0, 15.0),
    "nz_bias_g": (-0.1, 0.1),
    "nz_noise_g": (0.0, 0.1),
    "q_bias_dps": (-1.0, 1.0),
    "q_noise_dps": (0.0, 1.0),
}

#: Nominal value of each source (what a still, standard day with the model vehicle has).
NOMINAL: dict[str, float] = {
    "headwind_kt": 0.0,
    "crosswind_kt": 0.0,
    "wind_shear_exponent": 0.0,
    "gust_vertical_fps": 0.0,
    "gust_horizontal_fps": 0.0,
    "gust_ramp_s": 2.0,
    "gust_time_fraction": 0.5,
    "weight_lb": 215_000.0,
    "cg_x_in": 0.0,
    "cg_z_in": 0.0,
    "cl_scale": 1.0,
    "cd_scale": 1.0,
    "cm_scale": 1.0,
    "elevon_scale": 1.0,
    "speedbrake_scale": 1.0,
    "ground_effect_scale": 1.0,
    "delta_t_r": 0.0,
    "altitude_bias_ft": 0.0,
    "altitude_noise_ft": 0.0,
    "airspeed_bias_kt": 0.0,
    "nz_bias_g": 0.0,
    "nz_noise_g": 0.0,
    "q_bias_dps": 0.0,
    "q_noise_dps": 0.0,
}
