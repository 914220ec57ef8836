"""``alip.solve``: i-loads -> consistent reference trajectory."""

from __future__ import annotations

import math
import time

import numpy as np

from alip.atmosphere import KT_PER_FPS, density_ratio, keas_from_qbar
from alip.energy import solve_energy
from alip.errors import ILoadsError, InfeasibleILoads
from alip.geometry import build_geometry
from alip.iloads import ILoads
from alip.polar import trimmed_polar
from alip.reference import (
    PredictedTouchdown,
    Reference,
    SolveStats,
    SpeedbrakeSchedule,
    ground_speed_kt,
)
from alip.vehicle import VehicleData, load_vehicle

__all__ = ["solve"]


def solve(iloads: ILoads, vehicle: VehicleData | None = None) -> Reference:
    """Build the geometry and solve the energy TPBVP for ``iloads``.

    Parameters
    ----------
    iloads : ILoads
        The 13 i-loads (validated on construction).
    vehicle : VehicleData, optional
        Mass, geometry and aero tables; default: the shipped model ``aircraft/hv``.

    Returns
    -------
    Reference

    Raises
    ------
    InfeasibleILoads
        The i-loads admit no consistent trajectory; ``.condition`` names the violated condition.
    """
    if not isinstance(iloads, ILoads):
        raise ILoadsError(f"alip.solve needs an ILoads, got {type(iloads).__name__}")
    start = time.perf_counter()
    vehicle = load_vehicle() if vehicle is None else vehicle
    polar = trimmed_polar(vehicle)
    geo = build_geometry(iloads)
    try:
        energy = solve_energy(iloads, geo, vehicle, polar)
    except InfeasibleILoads:
        raise
    except (RuntimeError, ValueError, ArithmeticError) as exc:  # casadi numerical failure
        raise InfeasibleILoads("energy_solution", f"the energy solve failed: {exc}") from None
    n = energy.nodes
    gamma = np.degrees(np.arcsin(np.clip(n["hdot_fps"] / n["v_tas_fps"], -1, 1)))
    slope = np.tan(np.radians(gamma))
    curvature = np.gradient(slope, n["x_ft"])
    v_eas = keas_from_qbar(iloads.qbar_ref_psf) / KT_PER_FPS
    x_steep = np.linspace(geo.x_start_ft, geo.x_flare_ft, 41)
    h_steep = geo.altitude_ft(x_steep)
    ds = np.hypot(np.diff(x_steep), np.diff(h_steep))
    v_steep = v_eas / np.sqrt(density_ratio(h_steep))
    t_steep = np.concatenate([[0.0], np.cumsum(ds / (0.5 * (v_steep[1:] + v_steep[:-1])))])
    # the steep glide (constant EAS) is timed here; the energy nodes are timed from x_flare
    profile = {
        **n,
        "time_s": n["time_s"] + t_steep[-1],
        "gamma_deg": gamma,
        "curvature_per_ft": curvature,
        "x_full_ft": np.concatenate([x_steep[:-1], n["x_ft"]]),
        "t_full_s": np.concatenate([t_steep[:-1], n["time_s"] + t_steep[-1]]),
    }
    v_td = float(n["v_tas_fps"][-1])
    touchdown = PredictedTouchdown(
        x_ft=float(n["x_ft"][-1]),
        v_keas=float(n["v_keas"][-1]),
        v_ground_kt=ground_speed_kt(v_td, math.radians(gamma[-1])),
        hdot_fps=float(n["hdot_fps"][-1]),
        time_s=float(profile["t_full_s"][-1]),
        alpha_deg=float(n["alpha_deg"][-1]),
    )
    on_circle = (n["x_ft"] >= geo.x_tangent_ft) & (n["x_ft"] <= geo.x_exp_ft)
    schedule = SpeedbrakeSchedule(
        steep_deg=energy.steep_deg,
        final_deg=energy.final_deg,
        rate_dps=vehicle.speedbrake_rate_dps,
        steep_h_ft=tuple(float(h) for h in energy.steep_h_ft),
        steep_setting_deg=tuple(float(s) for s in energy.steep_speedbrake_deg),
    )
    return Reference(
        iloads=iloads,
        geometry=geo,
        touchdown=touchdown,
        speedbrake=schedule,
        stats=SolveStats(
            newton_iterations=energy.iterations,
            residual_kt=energy.residual_kt,
            wall_s=time.perf_counter() - start,
            nodes=int(n["x_ft"].size),
        ),
        tau_final_flare_s=energy.tau_final_flare_s,
        nz_max_g=float(np.max(n["nz_g"])),
        nz_pullup_g=float(np.max(n["nz_g"][on_circle]) - 1.0) if np.any(on_circle) else 0.0,
        profile=profile,
    )
