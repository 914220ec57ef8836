"""Independent check of an ALIP solution (Dymos' habit): re-integrate with scipy.

The point-mass dynamics are integrated again along the solved path with
:func:`scipy.integrate.solve_ivp` (adaptive RK45, tight tolerances), using numpy samplers of the
geometry, scipy interpolation of the trimmed polar and the solved speedbrake schedule, and
compared with ALIP's casadi/RK4 prediction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import RegularGridInterpolator

from alip.atmosphere import G_FPS2, KT_PER_FPS, RHO0_SLUG_FT3, density_ratio, speed_of_sound_fps
from alip.polar import CL_GRID, GEAR_GRID, HB_GRID, MACH_GRID, SPEEDBRAKE_GRID, trimmed_polar
from alip.reference import Reference
from alip.vehicle import VehicleData, load_vehicle

__all__ = ["Reintegration", "reintegrate"]


@dataclass(frozen=True)
class Reintegration:
    """Touchdown from the independent re-integration, and its difference to ALIP's prediction."""

    v_keas: float
    x_ft: float
    time_s: float
    dv_kt: float
    dx_ft: float


def reintegrate(ref: Reference, vehicle: VehicleData | None = None) -> Reintegration:
    """Re-integrate ``ref`` from h_flare to touchdown with solve_ivp."""
    v = load_vehicle() if vehicle is None else vehicle
    polar = trimmed_polar(v)
    grids = (CL_GRID, MACH_GRID, SPEEDBRAKE_GRID, GEAR_GRID, HB_GRID)
    cd_interp = RegularGridInterpolator(grids, polar.cd, bounds_error=False, fill_value=None)
    g = ref.geometry
    il = ref.iloads
    sb = ref.speedbrake
    m, s = v.mass_slug, v.wing_area_ft2

    def speedbrake(t: float) -> float:
        delta = sb.final_deg - sb.steep_deg
        return sb.steep_deg + math.copysign(min(abs(delta), sb.rate_dps * t), delta)

    def drag(h: float, vel: float, cl: float, t: float, gear: float) -> float:
        mach = min(max(vel / speed_of_sound_fps(h), MACH_GRID[0]), MACH_GRID[-1])
        hb = min(max((h + v.mac_height_above_gear_ft) / v.span_ft, HB_GRID[0]), HB_GRID[-1])
        point = [cl, mach, speedbrake(t), min(gear, 1.0), hb]
        q = 0.5 * RHO0_SLUG_FT3 * density_ratio(h) * vel**2
        return q * s * float(cd_interp([point])[0]), q

    def gear_rate(h: float, gear: float) -> float:
        return (1.0 / v.gear_deploy_time_s) if (h < il.h_gear_ft and gear < 1.0) else 0.0

    def path_rhs(x: float, y: np.ndarray) -> list[float]:
        vel, t, gear = y
        xa = np.array([x])
        h = float(g.altitude_ft(xa)[0])
        hp = float(g.slope(xa)[0])
        hpp = float(g.curvature_per_ft(xa)[0])
        cosg = 1.0 / math.sqrt(1.0 + hp * hp)
        sing = hp * cosg
        q = 0.5 * RHO0_SLUG_FT3 * density_ratio(h) * vel**2
        cl = m * (vel * vel * cosg**3 * hpp + G_FPS2 * cosg) / (q * s)
        d, _ = drag(h, vel, cl, t, gear)
        vdot = -d / m - G_FPS2 * sing
        dtdx = 1.0 / (vel * cosg)
        return [vdot * dtdx, dtdx, gear_rate(h, gear) * dtdx]

    v0 = math.sqrt(2 * il.qbar_ref_psf / RHO0_SLUG_FT3) / math.sqrt(density_ratio(g.h_flare_ft))
    opts = dict(method="RK45", rtol=1e-9, atol=1e-9, max_step=50.0)
    a = solve_ivp(path_rhs, (g.x_flare_ft, g.x_final_flare_ft), [v0, 0.0, 0.0], **opts)
    vel_ff, t_ff, gear_ff = a.y[:, -1]

    def flare_rhs(h: float, y: np.ndarray) -> list[float]:
        vel, t, gear, x = y
        hdot = float(ref.final_flare_hdot_fps(h))
        hddot = -hdot / ref.tau_final_flare_s
        sing = hdot / vel
        cosg = math.sqrt(1.0 - sing * sing)
        vdot = -G_FPS2 * sing
        for _ in range(4):
            gdot = (hddot - sing * vdot) / (vel * cosg)
            q = 0.5 * RHO0_SLUG_FT3 * density_ratio(h) * vel**2
            cl = m * (vel * gdot + G_FPS2 * cosg) / (q * s)
            d, _ = drag(h, vel, cl, t, gear)
            vdot = -d / m - G_FPS2 * sing
        return [vdot / hdot, 1.0 / hdot, gear_rate(h, gear) / hdot, vel * cosg / hdot]

    opts["max_step"] = 1.0
    b = solve_ivp(
        flare_rhs, (g.h_final_flare_ft, 0.0), [vel_ff, t_ff, gear_ff, g.x_final_flare_ft], **opts
    )
    vel_td, t_td, _, x_td = b.y[:, -1]
    v_keas = vel_td * KT_PER_FPS
    t_from_start = t_td + (ref.time_s(np.array([g.x_flare_ft]))[0])
    return Reintegration(
        v_keas=float(v_keas),
        x_ft=float(x_td),
        time_s=float(t_from_start),
        dv_kt=float(v_keas - ref.touchdown.v_keas),
        dx_ft=float(x_td - ref.touchdown.x_ft),
    )
