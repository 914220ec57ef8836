"""The runway: a fixed geometry in the runway frame, and where a touchdown lands on it.

Runway frame: origin at the threshold on the centre line, +x down the runway, +y to the right
(looking down the runway). The default is the orbiter's: 15,000 ft x 300 ft (KSC Shuttle Landing
Facility, Edwards runway 15/33), touchdown zone 1,000-4,500 ft past the threshold.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["RUNWAY_STATUSES", "Runway"]

#: Statuses of a touchdown that misses the runway (beyond the twin's flight statuses).
RUNWAY_STATUSES: tuple[str, ...] = ("undershoot", "overrun", "off_side")


@dataclass(frozen=True)
class Runway:
    """Runway and touchdown-zone geometry, ft.

    Attributes
    ----------
    length_ft, width_ft : float
        Paved length from the threshold and full width.
    zone_start_ft, zone_end_ft : float
        Touchdown zone along the runway, past the threshold.
    """

    length_ft: float = 15_000.0
    width_ft: float = 300.0
    zone_start_ft: float = 1_000.0
    zone_end_ft: float = 4_500.0

    def __post_init__(self) -> None:
        for name in ("length_ft", "width_ft", "zone_start_ft", "zone_end_ft"):
            v = getattr(self, name)
            if not isinstance(v, int | float) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"runway.{name} must be a finite number, got {v!r}")
        if not (self.length_ft > 0 and self.width_ft > 0):
            raise ValueError(
                f"runway length_ft and width_ft must be > 0, got {self.length_ft}, {self.width_ft}"
            )
        if not 0 <= self.zone_start_ft < self.zone_end_ft <= self.length_ft:
            raise ValueError(
                "runway touchdown zone must satisfy 0 <= zone_start_ft < zone_end_ft <= "
                f"length_ft, got {self.zone_start_ft}, {self.zone_end_ft}, {self.length_ft}"
            )

    def classify(self, x_ft: float, y_ft: float) -> tuple[str, str]:
        """Status and reason of a main-gear touchdown at (x, y): ``ok`` when on the runway."""
        half = 0.5 * self.width_ft
        if x_ft < 0.0:
            return "undershoot", f"touchdown {-x_ft:.0f} ft before the threshold"
        if x_ft > self.length_ft:
            return (
                "overrun",
                f"touchdown at x={x_ft:.0f} ft, past the {self.length_ft:.0f} ft runway end",
            )
        if abs(y_ft) > half:
            return (
                "off_side",
                f"touchdown {abs(y_ft) - half:.0f} ft off the runway side (y={y_ft:.0f} ft)",
            )
        return "ok", ""

    def on_runway(self, x_ft: float, y_ft: float) -> bool:
        """True when (x, y) is on the paved surface."""
        return self.classify(x_ft, y_ft)[0] == "ok"

    def in_touchdown_zone(self, x_ft: float, y_ft: float) -> bool:
        """True when (x, y) lies in the touchdown zone (and on the runway)."""
        return self.zone_start_ft <= x_ft <= self.zone_end_ft and abs(y_ft) <= 0.5 * self.width_ft

    def to_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}
