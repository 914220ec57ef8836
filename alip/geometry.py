"""Reference geometry: steep glide, circular flare, exponential decay, shallow glide.

Runway frame: x (ft) from the threshold, positive down the runway (the approach has x < 0);
h (ft) is the height of the main gear above the runway. Glide-slope angles are negative when
descending. The final flare is a sink-rate law in time (see :mod:`alip.energy`), so it is not
part of this purely geometric description.

Segments and joins (the Shuttle FSSR A/L reference, as in GLS-SSV ``AutolandGuidance.cpp``
ALGREF; docs/sources.md):

* steep glide  h1(x) = (x_zero - x)·tan|γ1|                       for x <= x_tangent
* circle       h2(x) = h_center - sqrt(R² - (x - x_center)²)      x_tangent <= x <= x_exp
  tangent to the steep glide at h = h_cloop (C1),
* exponential  h3(x) = (x_aim - x)·tan|γ2| + h_decay·exp((x_exp - x)/σ)   x >= x_exp
  with height and slope continuous at x_exp (C1); it decays onto the shallow glide slope.

The junction x_exp solves F(x) = h2(x) - (x_aim - x)·tan|γ2| + σ·(h2'(x) + tan|γ2|) = 0 on the
part of the circle steeper than the shallow slope. F falls, then rises; ALIP takes its first
root (the earliest junction). Only that root keeps a positive decay height once r_flare exceeds
the curvature-continuous radius; there the exponential is more curved than the circle, so the
normal load steps up at the junction. A double root is the Shuttle's curvature-continuous (C2)
design; no root means the circle never gets close enough to the shallow glide slope: the
i-loads are infeasible.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from alip.errors import InfeasibleILoads
from alip.iloads import ILoads

__all__ = ["Geometry", "build_geometry", "H_START_FT"]

#: Height of the start of the approach on the steep glide (TAEM / A-L interface), ft.
H_START_FT = 10_000.0

_JUNCTION_SCAN_POINTS = 400


@dataclass(frozen=True)
class Geometry:
    """Derived geometry of a reference trajectory (all ft unless stated).

    Attributes
    ----------
    tan_steep, tan_shallow : float
        tan|γ1| and tan|γ2| (dimensionless, positive).
    x_start_ft, h_start_ft : float
        Start of the approach on the steep glide.
    x_flare_ft : float
        Where the steep glide passes h_flare (pre-flare, speedbrake switch).
    x_tangent_ft : float
        Tangency of circle and steep glide (h = h_cloop).
    x_center_ft, h_center_ft, r_flare_ft : float
        Circle centre and radius.
    x_exp_ft, h_exp_ft, h_decay_ft, sigma_ft : float
        Circle-exponential junction, its height, the decay amplitude and e-folding distance.
    x_aim_ft : float
        Shallow glide-slope aim point.
    x_gear_ft : float
        Where the path passes h_gear.
    x_final_flare_ft : float
        Where the path passes h_final_flare (start of the final flare).
    x_zero_ft : float
        Steep glide-slope aim point.
    h_flare_ft, h_gear_ft, h_final_flare_ft : float
        Pre-flare, gear-deploy and final-flare heights (the i-loads).
    junction_slope_deg : float
        Flight-path angle at the circle-exponential junction, deg (negative).
    """

    tan_steep: float
    tan_shallow: float
    x_zero_ft: float
    x_start_ft: float
    h_start_ft: float
    x_flare_ft: float
    h_flare_ft: float
    x_tangent_ft: float
    h_cloop_ft: float
    x_center_ft: float
    h_center_ft: float
    r_flare_ft: float
    x_exp_ft: float
    h_exp_ft: float
    h_decay_ft: float
    sigma_ft: float
    x_aim_ft: float
    x_gear_ft: float
    h_gear_ft: float
    x_final_flare_ft: float
    h_final_flare_ft: float
    junction_slope_deg: float

    # ------------------------------------------------------------------ samplers (numpy)
    def altitude_ft(self, x: np.ndarray) -> np.ndarray:
        """Height h(x), ft, for x up to the final-flare entry (the exponential continues past it)."""
        h, _, _ = self._profile(np.asarray(x, dtype=float))
        return h

    def slope(self, x: np.ndarray) -> np.ndarray:
        """dh/dx (dimensionless, negative when descending)."""
        _, dh, _ = self._profile(np.asarray(x, dtype=float))
        return dh

    def curvature_per_ft(self, x: np.ndarray) -> np.ndarray:
        """d²h/dx², 1/ft (positive on the pull-up)."""
        _, _, d2h = self._profile(np.asarray(x, dtype=float))
        return d2h

    def x_at_height_ft(self, h_ft: float) -> float:
        """x (ft) where the geometric path (steep glide, circle, exponential) passes ``h_ft``."""
        if h_ft >= self.h_cloop_ft:
            return self.x_zero_ft - h_ft / self.tan_steep
        if h_ft >= self.h_exp_ft:  # circle: u = -sqrt(R² - (h_center - h)²)
            return self.x_center_ft - math.sqrt(self.r_flare_ft**2 - (self.h_center_ft - h_ft) ** 2)
        # exponential: monotone decreasing; Newton from the shallow-line estimate
        x = max(self.x_exp_ft, self.x_aim_ft - h_ft / self.tan_shallow)
        for _ in range(60):
            e = math.exp((self.x_exp_ft - x) / self.sigma_ft)
            f = (self.x_aim_ft - x) * self.tan_shallow + self.h_decay_ft * e - h_ft
            step = f / (-self.tan_shallow - self.h_decay_ft / self.sigma_ft * e)
            x -= step
            if abs(step) < 1e-9:
                break
        return x

    def _profile(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        h = np.empty_like(x)
        dh = np.empty_like(x)
        d2h = np.zeros_like(x)
        steep = x < self.x_tangent_ft
        circle = (~steep) & (x < self.x_exp_ft)
        expo = x >= self.x_exp_ft
        h[steep] = (self.x_zero_ft - x[steep]) * self.tan_steep
        dh[steep] = -self.tan_steep
        u = x[circle] - self.x_center_ft
        root = np.sqrt(self.r_flare_ft**2 - u**2)
        h[circle] = self.h_center_ft - root
        dh[circle] = u / root
        d2h[circle] = self.r_flare_ft**2 / root**3
        e = np.exp((self.x_exp_ft - x[expo]) / self.sigma_ft)
        h[expo] = (self.x_aim_ft - x[expo]) * self.tan_shallow + self.h_decay_ft * e
        dh[expo] = -self.tan_shallow - self.h_decay_ft / self.sigma_ft * e
        d2h[expo] = self.h_decay_ft / self.sigma_ft**2 * e
        return h, dh, d2h


@lru_cache(maxsize=1)
def _junction_newton() -> ca.Function:
    """casadi Newton solver for the junction equation F(x_exp; p) = 0 (derivatives by AD)."""
    x = ca.SX.sym("x")
    p = ca.SX.sym("p", 6)  # x_center, h_center, R, sigma, tan_shallow, x_aim
    xc, hc, r, sigma, t2, x_aim = (p[i] for i in range(6))
    u = x - xc
    root = ca.sqrt(r**2 - u**2)
    h2 = hc - root
    dh2 = u / root
    residual = h2 - (x_aim - x) * t2 + sigma * (dh2 + t2)
    f = ca.Function("junction", [x, p], [residual])
    return ca.rootfinder("junction_newton", "newton", f, {"abstol": 1e-9, "max_iter": 50})


def build_geometry(iloads: ILoads) -> Geometry:
    """Derive the circle, the junction and the segment breakpoints from the i-loads.

    Raises
    ------
    InfeasibleILoads
        ``flare_altitudes_out_of_order`` (need h_flare > h_cloop > junction height >
        h_final_flare, h_gear > h_final_flare) or ``no_junction`` (the circle never meets an
        exponential onto the shallow glide slope with continuous height and slope).
    """
    il = iloads
    if not il.h_flare_ft > il.h_cloop_ft:
        raise InfeasibleILoads(
            "flare_altitudes_out_of_order",
            f"pre-flare altitude h_flare_ft={il.h_flare_ft:g} must be above h_cloop_ft={il.h_cloop_ft:g}",
        )
    if not il.h_gear_ft > il.h_final_flare_ft:
        raise InfeasibleILoads(
            "flare_altitudes_out_of_order",
            f"gear deploy h_gear_ft={il.h_gear_ft:g} must be above h_final_flare_ft={il.h_final_flare_ft:g}",
        )
    g1 = math.radians(-il.gamma_steep_deg)
    g2 = math.radians(-il.gamma_shallow_deg)
    t1, t2 = math.tan(g1), math.tan(g2)
    r = il.r_flare_ft
    sigma = il.sigma_ft
    x_tangent = il.x_zero_ft - il.h_cloop_ft / t1
    x_center = x_tangent + r * math.sin(g1)
    h_center = il.h_cloop_ft + r * math.cos(g1)
    # junction must lie where the circle is steeper than the shallow slope: x_tangent < x < x_s
    x_s = x_center - r * math.sin(g2)

    def f_numpy(x: np.ndarray) -> np.ndarray:
        u = x - x_center
        root = np.sqrt(r**2 - u**2)
        return h_center - root - (il.x_aim_ft - x) * t2 + sigma * (u / root + t2)

    xs = np.linspace(x_tangent, x_s, _JUNCTION_SCAN_POINTS)
    fs = f_numpy(xs)
    down = np.nonzero((fs[:-1] > 0.0) & (fs[1:] <= 0.0))[0]
    if down.size == 0:
        fmin = float(fs.min())
        raise InfeasibleILoads(
            "no_junction",
            f"the flare circle (r_flare_ft={r:g}) stays {fmin:.1f} ft too high above the shallow glide "
            f"slope plus decay offset (sigma_ft={sigma:g}) to join it with continuous height and slope; "
            "raise r_flare_ft or lower sigma_ft/h_cloop_ft",
        )
    i = int(down[0])
    # secant estimate inside the bracket, then casadi Newton (AD derivatives) polishes it
    x0 = xs[i] - fs[i] * (xs[i + 1] - xs[i]) / (fs[i + 1] - fs[i])
    p = [x_center, h_center, r, sigma, t2, il.x_aim_ft]
    try:
        x_exp = float(_junction_newton()(x0, p))
    except RuntimeError:
        x_exp = float(x0)
    if not (xs[i] - 1.0 <= x_exp <= xs[i + 1] + 1.0):  # Newton jumped to the other root
        x_exp = float(x0)
    u = x_exp - x_center
    root = math.sqrt(r**2 - u**2)
    h_exp = h_center - root
    slope_exp = u / root
    h_decay = -sigma * (slope_exp + t2)
    if not h_exp > il.h_final_flare_ft:
        raise InfeasibleILoads(
            "flare_altitudes_out_of_order",
            f"circle-exponential junction at h={h_exp:.1f} ft is below the final flare "
            f"h_final_flare_ft={il.h_final_flare_ft:g}",
        )
    geo = Geometry(
        tan_steep=t1,
        tan_shallow=t2,
        x_zero_ft=il.x_zero_ft,
        x_start_ft=il.x_zero_ft - H_START_FT / t1,
        h_start_ft=H_START_FT,
        x_flare_ft=il.x_zero_ft - il.h_flare_ft / t1,
        h_flare_ft=il.h_flare_ft,
        x_tangent_ft=x_tangent,
        h_cloop_ft=il.h_cloop_ft,
        x_center_ft=x_center,
        h_center_ft=h_center,
        r_flare_ft=r,
        x_exp_ft=x_exp,
        h_exp_ft=h_exp,
        h_decay_ft=h_decay,
        sigma_ft=sigma,
        x_aim_ft=il.x_aim_ft,
        x_gear_ft=math.nan,
        h_gear_ft=il.h_gear_ft,
        x_final_flare_ft=math.nan,
        h_final_flare_ft=il.h_final_flare_ft,
        junction_slope_deg=math.degrees(math.atan(slope_exp)),
    )
    return dataclasses.replace(
        geo,
        x_gear_ft=geo.x_at_height_ft(il.h_gear_ft),
        x_final_flare_ft=geo.x_at_height_ft(il.h_final_flare_ft),
    )
