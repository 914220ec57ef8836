"""Result of one twin flight: the touchdown state, its status, and the optional flight log."""

from __future__ import annotations

import csv
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Touchdown", "FlightLog", "STATUSES", "LOG_COLUMNS"]

#: Every flight ends in exactly one of these: ``undershoot``, ``overrun`` and ``off_side`` are
#: touchdowns before the runway threshold, past its end or off its side (twin.Runway).
STATUSES = (
    "ok",
    "no_touchdown",
    "crashed",
    "diverged",
    "timeout",
    "error",
    "undershoot",
    "overrun",
    "off_side",
)

#: Columns of the flight log (one row per 25 Hz control cycle), with units in the names.
LOG_COLUMNS = (
    "t_s",
    "x_ft",
    "h_ft",
    "h_ref_ft",
    "hdot_fps",
    "hdot_ref_fps",
    "keas",
    "keas_ref",
    "qbar_psf",
    "alpha_deg",
    "theta_deg",
    "nz_g",
    "nz_cmd_g",
    "nz_sensed_g",
    "q_sensed_dps",
    "elevon_deg",
    "speedbrake_deg",
    "speedbrake_ref_deg",
    "gear_norm",
    "phi_deg",
    "y_ft",
    "flex_eta_ft",
    "slosh_xi_ft",
    "phase",
)


@dataclass(frozen=True)
class FlightLog:
    """Time histories of one flight (arrays of equal length, see :data:`LOG_COLUMNS`)."""

    columns: dict[str, np.ndarray] = field(repr=False)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __len__(self) -> int:
        return len(self.columns["t_s"])

    def to_csv(self, path: str | Path) -> Path:
        """Write the log as CSV with a header row; returns the path."""
        path = Path(path)
        names = list(self.columns)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in zip(*(self.columns[n] for n in names), strict=True):
                w.writerow([f"{v:.6g}" for v in row])
        return path


@dataclass(frozen=True)
class Touchdown:
    """Outcome of :func:`twin.fly`.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`.
    reason : str
        Human-readable explanation ("" when ok and nothing notable).
    sink_rate_fps : float
        -hdot of the main gear at first main-gear contact, ft/s (positive down); NaN if none.
    horizontal_velocity_kt : float
        Horizontal ground speed at that instant, kt.
    downrange_ft : float
        x of the main gear at that instant (past the threshold), ft.
    crossrange_ft : float
        Cross-track offset from the runway centre line at that instant (east +), ft.
    keas : float
        Equivalent airspeed at touchdown, kt.
    pitch_deg, alpha_deg : float
        Pitch attitude and angle of attack at touchdown, deg.
    nz_max_g : float
        Largest normal load factor over the flight (incl. the touchdown impact and the run to
        nose-gear contact), g.
    nz_flare_max_g : float
        Largest normal load factor from the start of the flare to the first main-gear contact
        (the touchdown impact excluded), g; NaN if the flare was never reached.
    bounced : bool
        Main gear left the ground again after the first contact (``bounce_count > 0``).
    bounce_count : int
        Main-gear airborne spells longer than 0.2 s after the first contact (0 without a
        touchdown).
    bounce_height_ft : float
        Highest main-gear point above the runway after the first contact, ft (0 if it never
        left the ground).
    derotation_rate_dps : float
        Peak nose-down pitch rate from derotation start to nose-gear contact, deg/s (down +).
    nose_gear_keas, nose_gear_kt : float
        Equivalent airspeed and ground speed at nose-gear contact, kt.
    rollout_ft : float
        Main-gear ground run from the first main-gear contact to the stop, ft: flown to
        nose-gear contact, then the braking rollout model (:mod:`twin.rollout`, with the drag chute).
    stop_x_ft : float
        Main-gear x at the stop (past the threshold), ft.
    brake_energy_ftlb : float
        Energy absorbed by the brakes, ft*lb (the rollout model).
    time_s : float
        Flight time from the start of the approach to touchdown (or to the end), s.
    end_s : float
        Flight time at which the JSBSim flight ended (nose-gear contact + 1 s), s.
    wall_s : float
        Wall-clock time of the flight, s.
    log : FlightLog or None
        Time histories when ``fly(..., log=True)``.

    The touchdown and runway quantities are NaN when not reached (no touchdown; the rollout
    ones without nose-gear contact).
    """

    status: str
    reason: str
    sink_rate_fps: float = math.nan
    horizontal_velocity_kt: float = math.nan
    downrange_ft: float = math.nan
    crossrange_ft: float = math.nan
    keas: float = math.nan
    pitch_deg: float = math.nan
    alpha_deg: float = math.nan
    nz_max_g: float = math.nan
    nz_flare_max_g: float = math.nan
    bounced: bool = False
    bounce_count: int = 0
    bounce_height_ft: float = math.nan
    derotation_rate_dps: float = math.nan
    nose_gear_keas: float = math.nan
    nose_gear_kt: float = math.nan
    rollout_ft: float = math.nan
    stop_x_ft: float = math.nan
    brake_energy_ftlb: float = math.nan
    time_s: float = math.nan
    end_s: float = math.nan
    wall_s: float = 0.0
    log: FlightLog | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status={self.status!r} is not one of {STATUSES}")

    @property
    def ok(self) -> bool:
        """True when the status is ``ok``."""
        return self.status == "ok"

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict of the scalar fields (NaN becomes None)."""
        d = asdict(self)
        d.pop("log", None)
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}
