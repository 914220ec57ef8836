"""The dispersion sources: one distribution each, the named day sets, and their limits.

:data:`DEFAULT_SOURCES` (day set ``"limits"``) and :data:`MILD_SOURCES` (``"mild"``, the default
before issue 21) name the same sources in the same order, the draw order of every set;
:data:`NAV_ERRORS` is the navigation-error budget (:func:`nav_field` names its sources, the
fields of :class:`twin.SensorErrors`). Basis of every default: docs/dispersions.md (and
:mod:`twin.dispersions`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

__all__ = [
    "DAY_SETS",
    "DEFAULT_SOURCES",
    "DISTRIBUTIONS",
    "HARD_LIMITS",
    "MILD_SOURCES",
    "NAV_ERRORS",
    "NOMINAL",
    "SHEAR_CAP_BY_WIND",
    "SHEAR_EXPONENT",
    "DispersionsError",
    "FORECAST_ERROR_SIGMA_KT",
    "Source",
    "WIND_LIMITS_KT",
    "nav_field",
    "shear_exponent_cap",
]

DISTRIBUTIONS = ("normal", "uniform", "fixed")

#: Orbiter landing wind limits, kt: headwind <= 25, tailwind <= 10 (average), crosswind <= 15.
WIND_LIMITS_KT = {"headwind_kt": (-10.0, 25.0), "crosswind_kt": (-15.0, 15.0)}
#: 1-sigma error of the headwind forecast the i-loads are chosen by, kt (the project's choice:
#: no public error statistic of the Spaceflight Meteorology Group's landing forecast was
#: found; docs/dispersions.md "Forecast error").
FORECAST_ERROR_SIGMA_KT = 4.0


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


def _u(lo: float, hi: float, unit: str) -> Source:
    """Uniform on [lo, hi]; its mean and sigma fields are the distribution's own (reports)."""
    return Source("uniform", 0.5 * (lo + hi), (hi - lo) / math.sqrt(12.0), lo, hi, unit)


def _fixed(value: float, lo: float, hi: float, unit: str) -> Source:
    return Source("fixed", value, 0.0, lo, hi, unit)


#: The navigation errors added by the full navigation model (issue 21), in draw order:
#: ``name: (bias 1 sigma, white-noise 1 sigma, unit of the bias, hard limit of the bias,
#: hard limit of the noise)``; biases are N(0, sigma) clipped to +-3 sigma (basis:
#: docs/dispersions.md, "Error budget").
NAV_ERRORS: dict[str, tuple[float, float, str, float, float]] = {
    "x": (50.0, 2.0, "ft", 500.0, 50.0),
    "y": (10.0, 1.0, "ft", 100.0, 20.0),
    "hdot": (0.3, 0.2, "ft/s", 5.0, 2.0),
    "vg": (0.5, 0.2, "ft/s", 10.0, 5.0),
    "ydot": (0.5, 0.2, "ft/s", 10.0, 5.0),
    "theta": (0.1, 0.02, "deg", 2.0, 1.0),
    "phi": (0.1, 0.02, "deg", 5.0, 1.0),
    "p": (0.05, 0.05, "deg/s", 3.0, 1.0),
    "r": (0.05, 0.05, "deg/s", 3.0, 1.0),
    "beta": (0.25, 0.1, "deg", 3.0, 1.0),
}
_NAV_UNIT = {"deg/s": "dps", "ft/s": "fps"}


def nav_field(channel: str, kind: str) -> str:
    """The source (and :class:`twin.SensorErrors` field) name of a navigation error.

    ``nav_field("hdot", "bias")`` is ``"hdot_bias_fps"``; ``kind`` is ``"bias"`` or ``"noise"``.
    """
    unit = NAV_ERRORS[channel][2]
    return f"{channel}_{kind}_{_NAV_UNIT.get(unit, unit)}"


def _nav_sources(on: bool) -> dict[str, Source]:
    out: dict[str, Source] = {"airspeed_noise_kt": _fixed(0.5 if on else 0.0, 0.0, 5.0, "kt")}
    for channel, (bias, noise, unit, bias_max, noise_max) in NAV_ERRORS.items():
        if on:
            clip = round(3.0 * bias, 9)  # +-3 sigma, written as a TOML file would
            out[nav_field(channel, "bias")] = _n(0.0, bias, -clip, clip, unit)
        else:
            out[nav_field(channel, "bias")] = _fixed(0.0, -bias_max, bias_max, unit)
        out[nav_field(channel, "noise")] = _fixed(noise if on else 0.0, 0.0, noise_max, unit)
    return out


#: The previous default set (before issue 21), by name ``"mild"``: headwind N(5, 7) kt,
#: crosswind N(0, 5) kt, weight N(215, 5) klb, a fixed 1/7 shear exponent and errors on the
#: radar altitude, KEAS, n_z and q only. Its draws of the sources it shares with the default
#: set are those of the earlier twin, value for value (the new sources come last).
MILD_SOURCES: dict[str, Source] = {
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
    **_nav_sources(on=False),
    # the error of the day's headwind forecast (what a schedule of i-loads reads; it does not
    # change the flight): last, so that every other value of a draw is that of the earlier twin
    "headwind_forecast_error_kt": _n(0.0, FORECAST_ERROR_SIGMA_KT, -12.0, 12.0, "kt"),
}

#: Shear exponent of the default set: N(1/7, 0.06) clipped to [0.07, 0.35] (neutral mean;
#: unstable 0.07 to stable 0.35 over open terrain; docs/dispersions.md, "Wind-shear exponent").
SHEAR_EXPONENT = _n(1.0 / 7.0, 0.06, 0.07, 0.35, "")

#: The largest shear exponent a dispersed (not fixed) source gives at a surface wind speed:
#: (wind speed at 20 ft, kt; exponent) breakpoints, linear between and held outside. Stable
#: profiles need a light wind: Pasquill's stable classes E and F occur only with surface winds
#: below about 5 m/s (10 kt); stronger winds mix the layer to neutral (class D, p = 0.15 rural,
#: EPA ISC3; 0.20 leaves room for rougher terrain and frontal shear). docs/dispersions.md.
SHEAR_CAP_BY_WIND: tuple[tuple[float, float], ...] = ((10.0, 0.35), (15.0, 0.20))


def shear_exponent_cap(wind_kt: float) -> float:
    """The largest dispersed shear exponent at a surface wind speed ``wind_kt`` (kt, >= 0).

    Examples
    --------
    >>> shear_exponent_cap(5.0), shear_exponent_cap(12.5), shear_exponent_cap(25.0)
    (0.35, 0.275, 0.2)
    """
    (w0, p0), (w1, p1) = SHEAR_CAP_BY_WIND
    if wind_kt <= w0:
        return p0
    if wind_kt >= w1:
        return p1
    return p0 + (p1 - p0) * (wind_kt - w0) / (w1 - w0)


#: The named default set (``"limits"``; module docstring of :mod:`twin.dispersions` and
#: docs/dispersions.md give the basis): the orbiter's landing-limit envelope sampled uniformly
#: (winds and weight), a dispersed shear exponent and navigation errors on every state guidance
#: reads. Its names and their order are the draw order of every set.
DEFAULT_SOURCES: dict[str, Source] = {
    **MILD_SOURCES,
    "headwind_kt": _u(-10.0, 25.0, "kt"),
    "crosswind_kt": _u(-15.0, 15.0, "kt"),
    "wind_shear_exponent": SHEAR_EXPONENT,
    "weight_lb": _u(200_000.0, 230_000.0, "lb"),
    **_nav_sources(on=True),
}

#: The named day sets: ``Dispersions.default(day_set=...)`` and ``day_set = "..."`` in a
#: ``[dispersions]`` table.
DAY_SETS: dict[str, dict[str, Source]] = {"limits": DEFAULT_SOURCES, "mild": MILD_SOURCES}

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
    "airspeed_noise_kt": (0.0, 5.0),
    "headwind_forecast_error_kt": (-20.0, 20.0),
    **{
        name: lim
        for channel, (_, _, _, bias_max, noise_max) in NAV_ERRORS.items()
        for name, lim in (
            (nav_field(channel, "bias"), (-bias_max, bias_max)),
            (nav_field(channel, "noise"), (0.0, noise_max)),
        )
    },
}

#: Nominal value of each source (what a still, standard day with the model vehicle has).
NOMINAL: dict[str, float] = {
    **{name: 0.0 for name in DEFAULT_SOURCES},
    "gust_ramp_s": 2.0,
    "gust_time_fraction": 0.5,
    "weight_lb": 215_000.0,
    "cl_scale": 1.0,
    "cd_scale": 1.0,
    "cm_scale": 1.0,
    "elevon_scale": 1.0,
    "speedbrake_scale": 1.0,
    "ground_effect_scale": 1.0,
}
