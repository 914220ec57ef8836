"""The vehicle the twin flies: JSBSim model name, run-time aero scales, landing weight and CG.

Also the ``--aero`` option of every command line (:func:`parse_aero`): the text form of the
three aero scales.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import aircraft
from twin.checks import check_range

__all__ = [
    "AERO_KEYS",
    "CG_SHIFT_RANGE_IN",
    "GROUND_EFFECT_RANGE",
    "SCALE_RANGE",
    "WEIGHT_RANGE_LB",
    "Vehicle",
    "parse_aero",
]

#: Allowed range of each multiplicative aero scale.
SCALE_RANGE = (0.5, 1.5)
#: The aero scales that ``--aero`` sets (fields of :class:`Vehicle`): total CD, CL and Cm.
AERO_KEYS: tuple[str, ...] = ("drag", "lift", "pitch_moment")
#: Allowed landing weight, lb (orbiter-class: 200-230 klb typical; nominal end-of-mission limit
#: 211 klb, JSC-07700 Vol. X as transcribed by the Smithsonian NASM).
WEIGHT_RANGE_LB = (180_000.0, 250_000.0)
#: Allowed scale on the ground-effect increments (0 = no ground effect).
GROUND_EFFECT_RANGE = (0.0, 2.0)
#: Allowed CG shift from the model's CG, in: x (aft +) and z (up +).
CG_SHIFT_RANGE_IN = {"cg_dx_in": (-30.0, 30.0), "cg_dz_in": (-10.0, 10.0)}


@dataclass(frozen=True)
class Vehicle:
    """Vehicle configuration of one flight.

    Attributes
    ----------
    model : str
        JSBSim model under ``aircraft/`` (default ``"hv"``).
    drag, lift, pitch_moment : float
        Multiplicative scales on the total CD, CL and Cm (``aero/scale/*`` in the XML), 0.5-1.5.
    weight_lb : float or None
        Landing weight, lb; None = the model's own weight (215,000 lb for hv).  Extra (or
        missing) weight goes into a ballast point mass at the CG.
    elevon, speedbrake : float
        Effectiveness scales on the elevon and speedbrake increments of CL, CD and Cm
        (``aero/scale/elevon``, ``aero/scale/speedbrake``), 0.5-1.5.
    ground_effect : float
        Scale on the ground-effect increments of CL, CD and Cm (``aero/scale/ground_effect``),
        0-2.
    cg_dx_in, cg_dz_in : float
        CG shift from the model's CG, in (x aft +, -30..30; z up +, -10..10): a fixed weight
        moves from the ballast to the model's CG-trim point mass, placed so that the CG moves by
        exactly this much (the pitch inertia grows by < 0.4 % for a 10 in shift).
    """

    model: str = aircraft.DEFAULT_MODEL
    drag: float = 1.0
    lift: float = 1.0
    pitch_moment: float = 1.0
    weight_lb: float | None = None
    elevon: float = 1.0
    speedbrake: float = 1.0
    ground_effect: float = 1.0
    cg_dx_in: float = 0.0
    cg_dz_in: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.model, str) or not self.model:
            raise ValueError(f"model must be a non-empty model name, got {self.model!r}")
        for name in ("drag", "lift", "pitch_moment", "elevon", "speedbrake"):
            check_range(name, getattr(self, name), *SCALE_RANGE)
        check_range("ground_effect", self.ground_effect, *GROUND_EFFECT_RANGE)
        for name, (lo, hi) in CG_SHIFT_RANGE_IN.items():
            check_range(name, getattr(self, name), lo, hi)
        if self.weight_lb is not None:
            check_range("weight_lb", self.weight_lb, *WEIGHT_RANGE_LB)

    def perturbed(self, **scales: float) -> Vehicle:
        """A copy with some aero scales (``drag``, ``lift``, ``pitch_moment``, ...), the weight or
        the CG changed.

        Examples
        --------
        >>> Vehicle().perturbed(drag=1.11, lift=0.99, pitch_moment=1.13).drag
        1.11
        """
        allowed = {
            "drag",
            "lift",
            "pitch_moment",
            "weight_lb",
            "elevon",
            "speedbrake",
            "ground_effect",
            "cg_dx_in",
            "cg_dz_in",
        }
        unknown = set(scales) - allowed
        if unknown:
            raise ValueError(f"unknown perturbation {sorted(unknown)}; allowed {sorted(allowed)}")
        return replace(self, **scales)

    def planning_data(self) -> Any:
        """ALIP's vehicle data for this vehicle: nominal aerodynamics at its landing weight.

        The planner knows the weight but not the aero scales, CG shift or control
        effectiveness. None (ALIP's default, the shipped model at its own weight) when
        ``weight_lb`` is None.
        """
        if self.weight_lb is None:
            return None
        import alip

        return alip.load_vehicle(self.model).with_weight(self.weight_lb)

    def scales(self) -> dict[str, float]:
        """``{"drag": .., "lift": .., "pitch_moment": ..}``."""
        return {"drag": self.drag, "lift": self.lift, "pitch_moment": self.pitch_moment}


def parse_aero(text: str) -> dict[str, float]:
    """Parse ``"drag=1.11,lift=0.99,pitch_moment=1.13"`` (any non-empty subset of
    :data:`AERO_KEYS`) into ``{key: scale}``.

    Only the form is checked here; :class:`Vehicle` checks each scale's range
    (:data:`SCALE_RANGE`). A command line treats an empty ``--aero`` (its default) as no
    scales and does not call this.

    Raises
    ------
    ValueError
        One line starting ``--aero:`` naming the offending item: missing ``=``, unknown key, a
        key given twice, a value that is not a number, not finite or not positive, or no item.

    Examples
    --------
    >>> parse_aero("drag=1.11, pitch_moment=1.13")
    {'drag': 1.11, 'pitch_moment': 1.13}
    >>> parse_aero("cd=1.1")
    Traceback (most recent call last):
    ...
    ValueError: --aero: unknown key 'cd' (keys: drag, lift, pitch_moment)
    """
    keys = ", ".join(AERO_KEYS)
    out: dict[str, float] = {}
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not sep:
            raise ValueError(f"--aero: item {item!r} is not key=value (keys: {keys})")
        if key not in AERO_KEYS:
            raise ValueError(f"--aero: unknown key {key!r} (keys: {keys})")
        if key in out:
            raise ValueError(f"--aero: key {key!r} given twice")
        try:
            scale = float(value)
        except ValueError:
            raise ValueError(f"--aero: {key}={value!r} is not a number") from None
        if not math.isfinite(scale):
            raise ValueError(f"--aero: {key}={value!r} is not finite (a scale is a number > 0)")
        if scale <= 0:
            raise ValueError(f"--aero: {key}={value!r} is not positive (a scale is a number > 0)")
        out[key] = scale
    if not out:
        raise ValueError(f"--aero: needs at least one key=value (keys: {keys})")
    return out
