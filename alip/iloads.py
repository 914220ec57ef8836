"""The 13 i-loads that define an approach-and-landing reference trajectory."""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from alip.errors import ILoadsError

__all__ = ["ILoads", "ILOAD_SPECS", "ILoadSpec"]


@dataclass(frozen=True)
class ILoadSpec:
    """Meaning, unit, nominal value and bounds of one i-load."""

    name: str
    meaning: str
    unit: str
    nominal: float
    lo: float
    hi: float


#: The i-loads in vector order. Nominal values are the Shuttle light-weight, nominal-aim-point set
#: (GLS-SSV ``SimpleGPCSystem.cpp`` i-loads, docs/sources.md). Bounds are each i-load's
#: engineering range (docs/alip.md, "Bounds"): wide enough for the heavy-weight orbiter set
#: (-18 deg steep glide, ~32,000 ft flare radius, ~205 KEAS touchdown) and for re-design after
#: an aero change. Much of the box has no ALIP solution (no circle-exponential junction, beyond
#: speedbrake authority, over the load limit); the optimiser's feasibility model learns that part.
#: h_flare and h_cloop meet at 1,800 ft so that the two ranges cannot put the flares out of order.
ILOAD_SPECS: tuple[ILoadSpec, ...] = (
    ILoadSpec(
        "qbar_ref_psf", "dynamic pressure held on the steep glide", "psf", 305.0, 260.0, 360.0
    ),
    ILoadSpec(
        "v_land_keas",
        "touchdown equivalent airspeed the energy solution aims for",
        "KEAS",
        195.0,
        175.0,
        215.0,
    ),
    ILoadSpec("gamma_steep_deg", "steep (outer) glide-slope angle", "deg", -20.0, -22.0, -17.0),
    ILoadSpec(
        "x_zero_ft",
        "steep glide-slope aim point (ground intercept)",
        "ft",
        -7500.0,
        -9000.0,
        -5000.0,
    ),
    ILoadSpec("h_flare_ft", "open-loop pre-flare altitude", "ft", 2000.0, 1800.0, 2500.0),
    ILoadSpec(
        "h_cloop_ft", "closed-loop circular flare altitude (tangency)", "ft", 1700.0, 1200.0, 1800.0
    ),
    ILoadSpec("r_flare_ft", "circular flare radius", "ft", 26000.0, 20000.0, 40000.0),
    ILoadSpec("sigma_ft", "exponential decay distance", "ft", 920.0, 400.0, 2000.0),
    ILoadSpec("gamma_shallow_deg", "shallow (inner) glide-slope angle", "deg", -1.5, -3.0, -0.5),
    ILoadSpec("x_aim_ft", "shallow glide-slope aim point", "ft", 1000.0, 0.0, 2500.0),
    ILoadSpec("h_final_flare_ft", "final flare entry altitude", "ft", 60.0, 30.0, 120.0),
    ILoadSpec(
        "hdot_final_fps", "final flare sink-rate target at touchdown", "ft/s", -3.0, -5.0, -1.0
    ),
    ILoadSpec("h_gear_ft", "landing-gear deploy altitude", "ft", 300.0, 150.0, 500.0),
)

_SPEC_BY_NAME = {s.name: s for s in ILOAD_SPECS}


def _range_text(spec: ILoadSpec) -> str:
    return f"[{spec.lo:g}, {spec.hi:g}] {spec.unit}"


@dataclass(frozen=True)
class ILoads:
    """The 13 approach-and-landing i-loads (validated on construction).

    Every field's unit is in its name. Construction raises :class:`alip.ILoadsError` naming the field,
    the value and the allowed range for a non-number, non-finite or out-of-bounds value.
    """

    qbar_ref_psf: float
    v_land_keas: float
    gamma_steep_deg: float
    x_zero_ft: float
    h_flare_ft: float
    h_cloop_ft: float
    r_flare_ft: float
    sigma_ft: float
    gamma_shallow_deg: float
    x_aim_ft: float
    h_final_flare_ft: float
    hdot_final_fps: float
    h_gear_ft: float

    def __post_init__(self) -> None:
        for spec in ILOAD_SPECS:
            value = getattr(self, spec.name)
            if isinstance(value, bool) or not isinstance(
                value, (int, float, np.integer, np.floating)
            ):
                raise ILoadsError(
                    f"i-load {spec.name}: expected a number in {_range_text(spec)}, got {value!r}",
                    spec.name,
                )
            value = float(value)
            if not math.isfinite(value):
                raise ILoadsError(
                    f"i-load {spec.name} = {value}: not finite; allowed range {_range_text(spec)}",
                    spec.name,
                )
            if not spec.lo <= value <= spec.hi:
                raise ILoadsError(
                    f"i-load {spec.name} = {value:g} {spec.unit} is out of range; allowed {_range_text(spec)}",
                    spec.name,
                )
            object.__setattr__(self, spec.name, value)

    # ----------------------------------------------------------------- class-level facts
    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The 13 i-load names in vector order."""
        return tuple(s.name for s in ILOAD_SPECS)

    @classmethod
    def bounds(cls) -> dict[str, tuple[float, float]]:
        """Allowed range ``{name: (lo, hi)}`` of every i-load (units in the names)."""
        return {s.name: (s.lo, s.hi) for s in ILOAD_SPECS}

    @classmethod
    def specs(cls) -> tuple[ILoadSpec, ...]:
        """Meaning, unit, nominal and bounds of every i-load."""
        return ILOAD_SPECS

    @classmethod
    def nominal(cls) -> ILoads:
        """The nominal (Shuttle light-weight) i-load set."""
        return cls(**{s.name: s.nominal for s in ILOAD_SPECS})

    @classmethod
    def sobol(cls, n: int, seed: int) -> list[ILoads]:
        """``n`` scrambled-Sobol i-load sets spread over the bounds (seeded, deterministic)."""
        from scipy.stats import qmc

        b = np.array([[s.lo, s.hi] for s in ILOAD_SPECS])
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # n need not be a power of 2
                u = qmc.Sobol(d=len(b), scramble=True, seed=seed).random(n)
        return [cls.from_vector(x) for x in qmc.scale(u, b[:, 0], b[:, 1])]

    # ----------------------------------------------------------------- conversions
    @classmethod
    def from_dict(cls, values: Mapping[str, Any], *, partial: bool = True) -> ILoads:
        """Build from a mapping; with ``partial`` (default) missing names take nominal values.

        Raises
        ------
        ILoadsError
            Unknown name, missing name (``partial=False``) or a bad value.
        """
        if not isinstance(values, Mapping):
            raise ILoadsError(
                f"i-loads must be a table of name = number, got {type(values).__name__}"
            )
        unknown = sorted(str(k) for k in values if k not in _SPEC_BY_NAME)
        if unknown:
            raise ILoadsError(
                f"unknown i-load name(s) {', '.join(unknown)}; known names: {', '.join(cls.names())}",
                unknown[0],
            )
        missing = [n for n in cls.names() if n not in values]
        if missing and not partial:
            raise ILoadsError(f"missing i-load(s): {', '.join(missing)}", missing[0])
        merged = {s.name: values.get(s.name, s.nominal) for s in ILOAD_SPECS}
        return cls(**merged)

    def to_dict(self) -> dict[str, float]:
        """``{name: value}`` in vector order."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_vector(cls, x: Any) -> ILoads:
        """Build from a length-13 sequence in :meth:`names` order."""
        arr = np.asarray(x, dtype=float).reshape(-1)
        if arr.size != len(ILOAD_SPECS):
            raise ILoadsError(f"i-load vector must have {len(ILOAD_SPECS)} values, got {arr.size}")
        return cls(**dict(zip(cls.names(), arr.tolist(), strict=True)))

    def to_vector(self) -> np.ndarray:
        """Values as a float array, shape (13,), in :meth:`names` order."""
        return np.array([getattr(self, n) for n in self.names()], dtype=float)

    def replace(self, **changes: float) -> ILoads:
        """A copy with some values changed (validated)."""
        return self.from_dict({**self.to_dict(), **changes})

    @classmethod
    def from_file(cls, path: str | Path) -> ILoads:
        """Read a JSON (``.json``) or TOML (any other suffix) file of ``name = value`` pairs.

        A file may give only some i-loads; the rest take nominal values. A TOML file may put them
        at top level or in an ``[iloads]`` table; a JSON file is one object (optionally ``{"iloads": {...}}``).
        """
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ILoadsError(f"cannot read i-load file {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise ILoadsError(f"i-load file {path} is not UTF-8 text") from None
        if path.suffix.lower() == ".json":
            try:
                data = json.loads(text, parse_constant=_reject_constant)
            except (json.JSONDecodeError, ValueError) as exc:
                raise ILoadsError(f"i-load file {path} is not valid JSON: {exc}") from None
        else:
            try:
                data = tomllib.loads(text)
            except tomllib.TOMLDecodeError as exc:
                raise ILoadsError(f"i-load file {path} is not valid TOML: {exc}") from None
        if isinstance(data, dict) and set(data) == {"iloads"}:
            data = data["iloads"]
        return cls.from_dict(data)


def _reject_constant(name: str) -> float:
    # json accepts NaN/Infinity by default; keep them so validation names the field.
    return float(name.replace("Infinity", "inf"))
