"""Monte Carlo dispersions: what varies from one real landing day to the next.

A :class:`Dispersions` is a validated set of :class:`Source` s (distribution, parameters, clip
bounds, units). :meth:`Dispersions.draw` turns ``(seed, index)`` into one fully specified
:class:`Draw`: the same pair gives the same draw, bit for bit, in any process and in any order
(NumPy ``SeedSequence([seed, index])`` with a fixed order of sources). :func:`flight_inputs`
turns a draw into the twin's inputs (:class:`twin.Vehicle`, :class:`twin.Disturbances`,
:class:`twin.SensorErrors`).

Day sets (``Dispersions.default(day_set=...)``, ``day_set = "..."`` in a ``[dispersions]``
table; docs/dispersions.md has the table of sources with their basis):

* ``"limits"`` (the default): every day the orbiter's landing flight rules allow is a design
  day, so the winds and the weight are sampled uniformly over the limits: headwind U(-10, 25)
  kt (tailwind <= 10 kt average, headwind <= 25 kt), crosswind U(-15, 15) kt, landing weight
  U(200,000, 230,000) lb; the power-law shear exponent ``w(h) = w20 (h / 20 ft)^p`` is
  dispersed, p ~ N(1/7, 0.06) clipped to [0.07, 0.35] (neutral mean; unstable to stable over
  open terrain), and capped by the wind speed (a stable profile needs a light wind:
  :func:`twin.dispersion_sources.shear_exponent_cap`, 0.35 up to 10 kt, 0.20 from 15 kt); navigation errors on every state the guidance reads (runway x and y, h-dot,
  ground and cross-track speed, pitch and bank, p, q, r, sideslip, n_z, radar altitude and air
  data; the flight-path angle, the gear's h-dot, q-bar and true airspeed consistent with them;
  :mod:`twin.sensor_model`, docs/dispersions.md "Error budget");
* ``"mild"`` (the default before issue 21): headwind N(5, 7) kt clipped to [-10, 25],
  crosswind N(0, 5) kt clipped to +-15, weight N(215,000, 5,000) lb clipped to [200,000,
  230,000], a fixed 1/7 shear exponent, and errors on the radar altitude, KEAS, n_z and q
  only (the others fixed at 0).

Both sets share the other sources:

* turbulence: JSBSim's MIL-F-8785C / MIL-HDBK-1797 model at the full MIL-spec intensity of the
  chosen level (W20 = 15 / 30 / 45 kt), its seed from the draw; plus one discrete 1 - cos gust
  (vertical and along-track magnitudes N(0, 4) ft/s clipped to +-12, ramp 1-3 s, at a uniform
  time of the approach);
* CG x N(0, 4) in clipped +-12 in, CG z N(0, 1.5) in clipped +-4 in;
* aerodynamic uncertainty, multiplicative 1-sigma: CD 3.7 %, Cm 4.3 % (the paper's re-design case
  drag +11 %, pitching moment +13 % is "within 3 sigma"), CL 2 %, elevon effectiveness 5 %,
  speedbrake effectiveness 5 %, ground-effect increments 15 % (orbiter ADDB-style variations;
  the values are this project's stated choice);
* atmosphere: temperature offset N(0, 9) R (5 K) clipped +-27 R;
* radar-altitude bias N(0, 2) ft and noise 1 ft, airspeed bias N(0, 1.5) kt,
  normal-accelerometer bias N(0, 0.005) g and noise 0.005 g, pitch-rate-gyro bias
  N(0, 0.05) deg/s and noise 0.05 deg/s.

Day classes: :data:`DAY_CLASSES` names the bands of the drawn values that the per-class verdict
tables split the flights by (``{source name: ((lo, hi, label), ...)}``, each band [lo, hi),
the last one [lo, hi]); :func:`day_class` gives the label of one value, :func:`day_classes`
the labels of a draw. The default set covers every band.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from twin.dispersion_sources import (
    DAY_SETS,
    DEFAULT_SOURCES,
    HARD_LIMITS,
    NOMINAL,
    DispersionsError,
    Source,
    shear_exponent_cap,
)
from twin.disturbances import TURBULENCE_LEVELS, TURBULENCE_SEEDS, Disturbances, Gust, SensorErrors
from twin.vehicle import Vehicle

__all__ = [
    "DAY_CLASSES",
    "Dispersions",
    "DispersionsError",
    "Draw",
    "Source",
    "day_class",
    "day_classes",
    "flight_inputs",
]

#: Day classes of the per-class verdict tables: ``{source name: ((lo, hi, label), ...)}``, each
#: band [lo, hi) and the last [lo, hi], in the source's unit. Headwind (kt, negative =
#: tailwind): the tailwinds to the 10 kt limit, light headwinds, strong ones to the 25 kt
#: limit. Weight (lb): at or below the 211,000 lb nominal end-of-mission limit, up to the
#: ~220,000 lb steep-glide switch (-20 deg to -18 deg), and heavy to 230,000 lb. Shear
#: exponent: unstable (daytime), near neutral around 1/7, stable (night).
DAY_CLASSES: dict[str, tuple[tuple[float, float, str], ...]] = {
    "headwind_kt": ((-10.0, 0.0, "tailwind"), (0.0, 15.0, "light"), (15.0, 25.0, "strong")),
    "weight_lb": (
        (200_000.0, 211_000.0, "light"),
        (211_000.0, 220_000.0, "mid"),
        (220_000.0, 230_000.0, "heavy"),
    ),
    "wind_shear_exponent": (
        (0.0, 0.12, "unstable"),
        (0.12, 0.2, "neutral"),
        (0.2, 0.5, "stable"),
    ),
}


def day_class(name: str, value: float) -> str | None:
    """The :data:`DAY_CLASSES` label of ``value`` of source ``name`` (None: outside every band)."""
    bands = DAY_CLASSES[name]
    for i, (lo, hi, label) in enumerate(bands):
        if lo <= value < hi or (i == len(bands) - 1 and value == hi):
            return label
    return None


def day_classes(values: Mapping[str, float]) -> dict[str, str | None]:
    """``{source name: label}`` of a draw's values (e.g. :attr:`Draw.values`)."""
    return {name: day_class(name, float(values[name])) for name in DAY_CLASSES}


def _day_set(name: object) -> Mapping[str, Source]:
    if not isinstance(name, str) or name not in DAY_SETS:
        raise DispersionsError(f"dispersions.day_set={name!r}: use one of {tuple(DAY_SETS)}")
    return DAY_SETS[name]


@dataclass(frozen=True)
class Draw:
    """One fully specified dispersed flight: a value for every source plus its noise seeds.

    Attributes
    ----------
    seed, index : int
        The address of the draw.
    values : dict
        ``{source name: value}`` in the units of the source.
    turbulence : str
        Turbulence level of the set (not drawn).
    turbulence_seed, noise_seed : int
        Seeds of the JSBSim turbulence and of the sensor noise (derived from ``(seed, index)``).
    """

    seed: int
    index: int
    values: Mapping[str, float]
    turbulence: str
    turbulence_seed: int
    noise_seed: int

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (stored with every Monte Carlo flight)."""
        return {
            "seed": self.seed,
            "index": self.index,
            "turbulence": self.turbulence,
            "turbulence_seed": self.turbulence_seed,
            "noise_seed": self.noise_seed,
            **{k: float(v) for k, v in self.values.items()},
        }


@dataclass(frozen=True)
class Dispersions:
    """A validated dispersion set.

    Attributes
    ----------
    sources : dict
        ``{name: Source}`` for every name of :data:`DEFAULT_SOURCES` (missing names take the
        default source; unknown names are an error).
    turbulence : str
        ``"none"``, ``"light"``, ``"moderate"`` (default) or ``"severe"``: full MIL-spec
        intensity of that level.
    """

    sources: Mapping[str, Source] = field(default_factory=lambda: dict(DEFAULT_SOURCES))
    turbulence: str = "moderate"

    def __post_init__(self) -> None:
        unknown = sorted(set(self.sources) - set(DEFAULT_SOURCES))
        if unknown:
            raise DispersionsError(
                f"unknown dispersion keys {unknown}; known: {', '.join(DEFAULT_SOURCES)}"
            )
        merged = {**DEFAULT_SOURCES, **dict(self.sources)}
        for name, src in merged.items():
            if not isinstance(src, Source):
                raise DispersionsError(f"dispersions.{name} must be a twin.Source, got {src!r}")
            src.validate(name)
            lo, hi = HARD_LIMITS[name]
            span = (src.lo, src.hi) if src.distribution == "uniform" else (src.mean, src.mean)
            if src.distribution == "normal":
                span = (
                    max(src.lo, src.mean - 6 * src.sigma),
                    min(src.hi, src.mean + 6 * src.sigma),
                )
            if span[0] < lo or span[1] > hi:
                raise DispersionsError(
                    f"dispersions.{name} can draw values in [{span[0]:g}, {span[1]:g}] "
                    f"{src.unit}, beyond the allowed [{lo:g}, {hi:g}] {src.unit}; set lo/hi "
                    "(clip bounds) inside it"
                )
        object.__setattr__(self, "sources", merged)
        levels = tuple(TURBULENCE_LEVELS)
        if self.turbulence not in levels:  # (a tuple: an unhashable value is refused too)
            raise DispersionsError(
                f"dispersions.turbulence={self.turbulence!r}: use one of {levels}"
            )

    # ------------------------------------------------------------------ constructors
    @classmethod
    def default(cls, turbulence: str = "moderate", day_set: str = "limits") -> Dispersions:
        """A named day set (module docstring; ``"limits"``, the default, or ``"mild"``) at a
        turbulence level."""
        return cls(sources=dict(_day_set(day_set)), turbulence=turbulence)

    @classmethod
    def mild(cls, turbulence: str = "moderate") -> Dispersions:
        """The default set before issue 21 (``day_set="mild"``, module docstring)."""
        return cls.default(turbulence, day_set="mild")

    @classmethod
    def none(cls) -> Dispersions:
        """Every source fixed at its nominal value, no turbulence: each draw flies the nominal day.

        Nominal means still air, the model's weight and CG, unscaled aerodynamics, standard
        atmosphere and perfect sensors.
        """
        fixed = {
            name: Source("fixed", NOMINAL[name], 0.0, *HARD_LIMITS[name], src.unit)
            for name, src in DEFAULT_SOURCES.items()
        }
        return cls(sources=fixed, turbulence="none")

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any]) -> Dispersions:
        """From a ``[dispersions]`` table: ``turbulence = "severe"``, ``day_set = "mild"`` (the
        sources the others start from; default ``"limits"``) and, per source, a table such as
        ``headwind_kt = {mean = 0, sigma = 8}`` (missing fields keep the day set's; mean or
        sigma without a distribution on a uniform source make it normal, clipped to its lo and
        hi) or a number (a fixed value)."""
        if not isinstance(table, Mapping):
            raise DispersionsError("[dispersions] must be a table")
        table = dict(table)
        turbulence = table.pop("turbulence", "moderate")
        base_set = _day_set(table.pop("day_set", "limits"))
        sources: dict[str, Source] = dict(base_set)
        for name, spec in table.items():
            if name not in DEFAULT_SOURCES:
                raise DispersionsError(
                    f"unknown dispersion key {name!r}; known: turbulence, day_set, "
                    + ", ".join(DEFAULT_SOURCES)
                )
            base = base_set[name]
            if isinstance(spec, int | float) and not isinstance(spec, bool):
                sources[name] = replace(
                    base,
                    distribution="fixed",
                    mean=float(spec),
                    sigma=0.0,
                    lo=min(base.lo, float(spec)),
                    hi=max(base.hi, float(spec)),
                )
                continue
            if not isinstance(spec, Mapping):
                raise DispersionsError(
                    f"dispersions.{name} must be a number or a table of "
                    "distribution/mean/sigma/lo/hi"
                )
            bad = sorted(set(spec) - {"distribution", "mean", "sigma", "lo", "hi"})
            if bad:
                raise DispersionsError(
                    f"dispersions.{name}: unknown fields {bad}; use distribution, mean, sigma, lo, hi"
                )
            spec = dict(spec)
            if (
                base.distribution == "uniform"
                and "distribution" not in spec
                and ("mean" in spec or "sigma" in spec)
            ):
                spec["distribution"] = "normal"
            sources[name] = replace(base, **spec)
        return cls(sources=sources, turbulence=turbulence)

    @classmethod
    def from_file(cls, path: str | Path) -> Dispersions:
        """From a TOML file with a ``[dispersions]`` table (or the table's keys at top level)."""
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text())
        except OSError as exc:
            raise DispersionsError(f"cannot read dispersion file {p}: {exc.strerror}") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise DispersionsError(f"dispersion file {p} is not valid TOML: {exc}") from None
        table = data.get("dispersions", data)
        return cls.from_mapping(table)

    # ------------------------------------------------------------------ use
    def draw(self, seed: int, index: int) -> Draw:
        """The draw addressed by ``(seed, index)`` (both integers >= 0)."""
        for label, v in (("seed", seed), ("index", index)):
            if not isinstance(v, int | np.integer) or isinstance(v, bool) or v < 0:
                raise DispersionsError(f"draw {label}={v!r} must be an integer >= 0")
        seq = np.random.SeedSequence([int(seed), int(index)])
        rng = np.random.Generator(np.random.PCG64(seq))
        values = {name: self.sources[name].sample(rng) for name in DEFAULT_SOURCES}
        if self.sources["wind_shear_exponent"].distribution != "fixed":
            # a stable (steep) profile needs a light wind (shear_exponent_cap)
            wind = math.hypot(values["headwind_kt"], values["crosswind_kt"])
            cap = shear_exponent_cap(wind)
            if values["wind_shear_exponent"] > cap:
                values["wind_shear_exponent"] = cap
        turb_seed, noise_seed = (int(s) for s in seq.generate_state(2) % (2**31 - 1))
        turb_seed %= TURBULENCE_SEEDS  # 2**31 - 2 (odds 5e-10) -> 0: the same JSBSim seed
        return Draw(
            seed=int(seed),
            index=int(index),
            values=values,
            turbulence=self.turbulence,
            turbulence_seed=turb_seed,
            noise_seed=noise_seed,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (summaries, store fingerprints)."""
        return {
            "turbulence": self.turbulence,
            "sources": {k: v.to_dict() for k, v in self.sources.items()},
        }


def flight_inputs(
    draw: Draw, vehicle: Vehicle, flight_time_s: float
) -> tuple[Vehicle, Disturbances]:
    """The twin's inputs for ``draw``: the vehicle and the disturbances of that day.

    Parameters
    ----------
    draw : Draw
        One dispersed flight.
    vehicle : Vehicle
        The vehicle before dispersions; its aero scales are multiplied by the drawn ones, its
        weight and CG are replaced by the drawn ones.
    flight_time_s : float
        ALIP's predicted flight time, s (places the discrete gust).

    A draw of :meth:`Dispersions.none` gives ``vehicle`` unchanged (bar the model weight written
    out) and still-air :class:`Disturbances` with flex and slosh on, so it flies exactly as
    ``twin.fly(reference, vehicle=vehicle)``.
    """
    v = draw.values
    weight = None if v["weight_lb"] == NOMINAL["weight_lb"] else v["weight_lb"]
    flown = replace(
        vehicle,
        drag=vehicle.drag * v["cd_scale"],
        lift=vehicle.lift * v["cl_scale"],
        pitch_moment=vehicle.pitch_moment * v["cm_scale"],
        elevon=vehicle.elevon * v["elevon_scale"],
        speedbrake=vehicle.speedbrake * v["speedbrake_scale"],
        ground_effect=vehicle.ground_effect * v["ground_effect_scale"],
        weight_lb=vehicle.weight_lb if weight is None else weight,
        cg_dx_in=vehicle.cg_dx_in + v["cg_x_in"],
        cg_dz_in=vehicle.cg_dz_in + v["cg_z_in"],
    )
    gust = None
    if v["gust_vertical_fps"] != 0.0 or v["gust_horizontal_fps"] != 0.0:
        gust = Gust(
            vertical_fps=v["gust_vertical_fps"],
            horizontal_fps=v["gust_horizontal_fps"],
            start_s=v["gust_time_fraction"] * flight_time_s,
            ramp_s=v["gust_ramp_s"],
        )
    sensor_values = {k: v[k] for k in SensorErrors.field_names()}
    sensors = None
    if any(x != 0.0 for x in sensor_values.values()):
        sensors = SensorErrors(**sensor_values, seed=draw.noise_seed)
    disturbances = Disturbances(
        headwind_kt=v["headwind_kt"],
        crosswind_kt=v["crosswind_kt"],
        wind_shear_exponent=v["wind_shear_exponent"],
        turbulence=draw.turbulence,
        seed=draw.turbulence_seed if draw.turbulence != "none" else 0,
        gust=gust,
        delta_t_r=v["delta_t_r"],
        sensors=sensors,
    )
    return flown, disturbances
