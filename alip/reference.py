"""The reference trajectory ALIP hands to the twin: geometry, energy, touchdown, samplers."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from alip.atmosphere import KT_PER_FPS, keas_from_qbar
from alip.geometry import Geometry
from alip.iloads import ILoads

__all__ = ["Reference", "PredictedTouchdown", "SpeedbrakeSchedule", "SolveStats"]


@dataclass(frozen=True)
class PredictedTouchdown:
    """ALIP's point-mass prediction at main-gear touchdown.

    Attributes
    ----------
    x_ft : float
        Downrange of the main gear past the threshold, ft.
    v_keas : float
        Equivalent airspeed, kt (equals v_land_keas at a converged solution).
    v_ground_kt : float
        Horizontal ground speed (still air), kt.
    hdot_fps : float
        Vertical speed, ft/s, negative down (equals hdot_final_fps).
    time_s : float
        Time from the start of the approach (h_start on the steep glide), s.
    alpha_deg : float
        Trimmed angle of attack, deg.
    """

    x_ft: float
    v_keas: float
    v_ground_kt: float
    hdot_fps: float
    time_s: float
    alpha_deg: float


@dataclass(frozen=True)
class SpeedbrakeSchedule:
    """Speedbrake plan: closed loop on q̄ down to h_flare, then a ramp to a constant.

    Attributes
    ----------
    steep_deg : float
        Setting that holds qbar_ref at h_flare (the closed-loop value there), deg.
    final_deg : float
        Constant setting from h_flare to touchdown (the TPBVP unknown), deg.
    rate_dps : float
        Ramp rate between them, deg/s.
    steep_h_ft, steep_setting_deg : tuple of float
        Equilibrium setting holding qbar_ref along the steep glide, by height (decreasing).
    """

    steep_deg: float
    final_deg: float
    rate_dps: float
    steep_h_ft: tuple[float, ...]
    steep_setting_deg: tuple[float, ...]


@dataclass(frozen=True)
class SolveStats:
    """How the casadi solve went.

    Attributes
    ----------
    newton_iterations : int
        Iterations of the speedbrake Newton solve (-1 if casadi did not report them).
    residual_kt : float
        Touchdown-speed residual, kt.
    wall_s : float
        Wall time of :func:`alip.solve`, s.
    nodes : int
        Integration nodes from h_flare to touchdown.
    """

    newton_iterations: int
    residual_kt: float
    wall_s: float
    nodes: int


@dataclass(frozen=True)
class Reference:
    """A consistent approach-and-landing reference trajectory.

    Runway frame: x (ft) of the main gear from the threshold (+ down the runway), h (ft) height of
    the main gear above the runway. Samplers take numpy arrays of x from :attr:`x_start_ft` to the
    touchdown ``touchdown.x_ft`` (values beyond are clamped to the ends).
    """

    iloads: ILoads
    geometry: Geometry
    touchdown: PredictedTouchdown
    speedbrake: SpeedbrakeSchedule
    stats: SolveStats
    tau_final_flare_s: float
    nz_max_g: float
    nz_pullup_g: float
    profile: dict[str, np.ndarray] = field(repr=False, compare=False)

    # ---------------------------------------------------------------- convenient facts
    @property
    def x_start_ft(self) -> float:
        """Start of the approach (h_start on the steep glide), ft."""
        return self.geometry.x_start_ft

    @property
    def h_start_ft(self) -> float:
        """Height at the start of the approach, ft."""
        return self.geometry.h_start_ft

    @property
    def qbar_ref_psf(self) -> float:
        """Dynamic pressure held on the steep glide, psf."""
        return self.iloads.qbar_ref_psf

    # ---------------------------------------------------------------- samplers
    def _flare_mask(self, x: np.ndarray) -> np.ndarray:
        return x >= self.geometry.x_final_flare_ft

    def altitude_ft(self, x: np.ndarray) -> np.ndarray:
        """Main-gear height h(x), ft."""
        x = self._clamp(x)
        h = self.geometry.altitude_ft(x)
        m = self._flare_mask(x)
        if np.any(m):
            h[m] = np.interp(x[m], self.profile["x_ft"], self.profile["h_ft"])
        return np.maximum(h, 0.0)

    def flight_path_deg(self, x: np.ndarray) -> np.ndarray:
        """Flight-path angle γ(x), deg, negative descending."""
        x = self._clamp(x)
        gam = np.degrees(np.arctan(self.geometry.slope(x)))
        m = self._flare_mask(x)
        if np.any(m):
            gam[m] = np.interp(x[m], self.profile["x_ft"], self.profile["gamma_deg"])
        return gam

    def curvature_per_ft(self, x: np.ndarray) -> np.ndarray:
        """d²h/dx², 1/ft (positive pulling up); in the final flare from the solved profile."""
        x = self._clamp(x)
        c = self.geometry.curvature_per_ft(x)
        m = self._flare_mask(x)
        if np.any(m):
            c[m] = np.interp(x[m], self.profile["x_ft"], self.profile["curvature_per_ft"])
        return c

    def speed_keas(self, x: np.ndarray) -> np.ndarray:
        """Equivalent airspeed, kt: constant on the steep glide, then the energy solution."""
        x = self._clamp(x)
        v = np.full_like(x, keas_from_qbar(self.iloads.qbar_ref_psf))
        m = x > self.geometry.x_flare_ft
        if np.any(m):
            v[m] = np.interp(x[m], self.profile["x_ft"], self.profile["v_keas"])
        return v

    def speedbrake_deg(self, x: np.ndarray) -> np.ndarray:
        """Planned speedbrake, deg: q̄-holding equilibrium on the steep glide, then the schedule."""
        x = self._clamp(x)
        sb = self.speedbrake
        h = self.geometry.altitude_ft(x)
        out = np.interp(h, sb.steep_h_ft[::-1], sb.steep_setting_deg[::-1])
        m = x > self.geometry.x_flare_ft
        if np.any(m):
            out[m] = np.interp(x[m], self.profile["x_ft"], self.profile["speedbrake_deg"])
        return out

    def gear_fraction(self, x: np.ndarray) -> np.ndarray:
        """Planned landing-gear extension (0 up, 1 down)."""
        x = self._clamp(x)
        out = np.zeros_like(x)
        m = x > self.geometry.x_flare_ft
        out[m] = np.interp(x[m], self.profile["x_ft"], self.profile["gear"])
        return out

    def time_s(self, x: np.ndarray) -> np.ndarray:
        """Planned time from the start of the approach, s."""
        x = np.asarray(x, dtype=float)
        return np.interp(self._clamp(x), self.profile["x_full_ft"], self.profile["t_full_s"])

    def final_flare_hdot_fps(self, h_ft: np.ndarray | float) -> np.ndarray | float:
        """Final-flare sink-rate law ḣ(h) = hdot_final - h/τ, ft/s (negative down), for h ≤ h_final_flare."""
        h = np.maximum(np.asarray(h_ft, dtype=float), 0.0)
        out = self.iloads.hdot_final_fps - h / self.tau_final_flare_s
        return float(out) if np.ndim(out) == 0 else out

    def _clamp(self, x: np.ndarray) -> np.ndarray:
        return np.clip(
            np.atleast_1d(np.asarray(x, dtype=float)), self.x_start_ft, self.touchdown.x_ft
        ).copy()

    # ---------------------------------------------------------------- export
    def summary(self) -> dict[str, Any]:
        """JSON-friendly summary: i-loads, derived geometry, speedbrake, touchdown, stats."""
        return {
            "iloads": self.iloads.to_dict(),
            "geometry": asdict(self.geometry),
            "speedbrake": {
                "steep_deg": self.speedbrake.steep_deg,
                "final_deg": self.speedbrake.final_deg,
                "rate_dps": self.speedbrake.rate_dps,
            },
            "touchdown": asdict(self.touchdown),
            "tau_final_flare_s": self.tau_final_flare_s,
            "nz_max_g": self.nz_max_g,
            "nz_pullup_g": self.nz_pullup_g,
            "stats": asdict(self.stats),
            "x_start_ft": self.x_start_ft,
            "h_start_ft": self.h_start_ft,
        }


def ground_speed_kt(v_tas_fps: float, gamma_rad: float) -> float:
    """Horizontal speed in still air, kt."""
    return float(v_tas_fps * np.cos(gamma_rad) * KT_PER_FPS)
