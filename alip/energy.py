"""Energy solution: point-mass longitudinal dynamics along the reference path (casadi).

Flat earth, still air, the vehicle exactly on the geometric path::

    dV/dt = -D/m - g sin γ,   L = m (V γ̇ + g cos γ),   γ̇ = V cos³γ · h''(x)
    C_L = L / (q̄ S)  ->  C_D = C_D,trim(C_L, M, δsb, gear, h/b)  (alip.polar),  D = q̄ S C_D

Two-point boundary value problem (start: steep glide at ``qbar_ref``; end: touchdown at
``v_land``), solved with casadi:

* steep glide: the speedbrake holds q̄ = qbar_ref, so V is known and the speedbrake setting
  follows from the drag equation at every height; casadi Newton solves it (AD Jacobians);
* from h_flare the speedbrake ramps at the actuator rate to a constant ``final_deg`` and the
  landing gear extends from h_gear over the deploy time; V is integrated in x (RK4) over the
  pre-flare line, the circle and the exponential, then in h through the final flare, whose
  sink-rate law ``ḣ = hdot_final - h/τ`` joins the shallow glide with continuous ḣ
  (τ = h_final_flare / (hdot_final - ḣ_entry)) and touches down at exactly hdot_final;
* casadi's Newton rootfinder finds ``final_deg`` with touchdown EAS = v_land.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from alip.atmosphere import (
    KT_PER_FPS,
    RHO0_SLUG_FT3,
    density_ratio,
)
from alip.energy_model import NODE_COLUMNS, PARAMETERS, STEEP_NODES, compiled, steep_solver
from alip.errors import InfeasibleILoads
from alip.geometry import Geometry
from alip.iloads import ILoads
from alip.polar import SPEEDBRAKE_MAX_DEG, TrimmedPolar
from alip.vehicle import VehicleData

__all__ = ["EnergySolution", "solve_energy", "NZ_LIMIT_G"]

#: Largest normal load factor a reference may demand: the orbiter's 2.5 g structural design limit.
NZ_LIMIT_G = 2.5


@dataclass(frozen=True)
class EnergySolution:
    """Point-mass energy solution along the path.

    Node arrays (shape (n,), from x_flare to touchdown, increasing x): ``x_ft``, ``h_ft``,
    ``v_tas_fps``, ``v_keas``, ``time_s`` (from x_flare), ``gear`` (0-1), ``speedbrake_deg``,
    ``cl``, ``cl_max``, ``alpha_deg``, ``nz_g``, ``hdot_fps``. The steep glide is described by
    ``steep_h_ft`` / ``steep_speedbrake_deg`` (holding qbar_ref), decreasing h.
    """

    final_deg: float
    steep_deg: float
    tau_final_flare_s: float
    hdot_entry_fps: float
    iterations: int
    residual_kt: float
    steep_h_ft: np.ndarray = field(repr=False)
    steep_speedbrake_deg: np.ndarray = field(repr=False)
    nodes: dict[str, np.ndarray] = field(repr=False, default_factory=dict)


def solve_energy(
    il: ILoads, geo: Geometry, vehicle: VehicleData, polar: TrimmedPolar
) -> EnergySolution:
    """Solve the speedbrake schedule so that the touchdown speed is ``il.v_land_keas``.

    Three steps: the speedbrake that holds q̄ on the steep glide (:func:`_steep_speedbrake`),
    the constant final setting below h_flare that reaches v_land (:func:`_final_speedbrake`),
    and the path checks on the integrated nodes (:func:`_check_path`).

    Raises
    ------
    InfeasibleILoads
        ``speedbrake_authority`` (no setting in [0, 87.2] deg holds qbar on the steep glide or
        reaches v_land), ``lift_coefficient`` (the path needs more lift than the vehicle has at
        the angle-of-attack limit), ``load_factor`` (the path needs more than
        :data:`NZ_LIMIT_G`) or ``energy_solution`` (Newton did not converge).
    """
    key = id(polar)
    heights, steep_sb = _steep_speedbrake(il, geo, vehicle, polar)
    p = _energy_parameters(il, geo, vehicle, float(steep_sb[-1]))
    traj, newton, res_fn = compiled(key, polar)
    sb2, residual, iterations = _final_speedbrake(il, newton, res_fn, p, float(steep_sb[-1]))
    table, out = traj(sb2, p)
    table = np.asarray(table)
    out = np.asarray(out).ravel()
    nodes = {name: table[:, i].copy() for i, name in enumerate(NODE_COLUMNS)}
    nodes["gear"] = np.clip(nodes["gear"], 0.0, 1.0)
    nodes["v_keas"] = nodes["v_tas_fps"] * np.sqrt(density_ratio(nodes["h_ft"])) * KT_PER_FPS
    _check_path(il, nodes)
    return EnergySolution(
        final_deg=sb2,
        steep_deg=float(steep_sb[-1]),
        tau_final_flare_s=float(out[3]),
        hdot_entry_fps=float(out[4]),
        iterations=iterations,
        residual_kt=residual,
        steep_h_ft=heights,
        steep_speedbrake_deg=steep_sb,
        nodes=nodes,
    )


def _steep_speedbrake(
    il: ILoads, geo: Geometry, vehicle: VehicleData, polar: TrimmedPolar
) -> tuple[np.ndarray, np.ndarray]:
    """Heights (ft) and the speedbrake (deg) that holds ``qbar_ref_psf`` on the steep glide.

    Raises ``energy_solution`` (no convergence) or ``speedbrake_authority``.
    """
    steep = steep_solver(id(polar), polar)
    heights = np.linspace(geo.h_start_ft, geo.h_flare_ft, STEEP_NODES)
    pv = np.array(
        [
            [
                h,
                il.qbar_ref_psf,
                geo.tan_steep,
                vehicle.mass_slug,
                vehicle.wing_area_ft2,
                vehicle.span_ft,
                vehicle.mac_height_above_gear_ft,
            ]
            for h in heights
        ]
    ).T
    steep_sb = np.asarray(steep.map(STEEP_NODES)(np.full(STEEP_NODES, 40.0), pv)).ravel()
    if not np.all(np.isfinite(steep_sb)):
        raise InfeasibleILoads(
            "energy_solution", "steep-glide speedbrake equation did not converge"
        )
    worst = steep_sb[np.argmax(np.abs(steep_sb - SPEEDBRAKE_MAX_DEG / 2))]
    if not (np.all(steep_sb >= 0.0) and np.all(steep_sb <= SPEEDBRAKE_MAX_DEG)):
        raise InfeasibleILoads(
            "speedbrake_authority",
            f"holding qbar_ref_psf={il.qbar_ref_psf:g} on the {il.gamma_steep_deg:g} deg steep glide needs "
            f"{worst:.1f} deg of speedbrake; authority is [0, {SPEEDBRAKE_MAX_DEG}] deg",
        )
    return heights, steep_sb


def _energy_parameters(
    il: ILoads, geo: Geometry, vehicle: VehicleData, sb0_deg: float
) -> np.ndarray:
    """The parameter vector (order :data:`~alip.energy_model.PARAMETERS`) of the below-h_flare trajectory integration."""
    v_eas_fps = math.sqrt(2 * il.qbar_ref_psf / RHO0_SLUG_FT3)
    v0 = v_eas_fps / math.sqrt(density_ratio(geo.h_flare_ft))
    values = dict(
        x_flare=geo.x_flare_ft,
        x_tangent=geo.x_tangent_ft,
        x_exp=geo.x_exp_ft,
        x_ff=geo.x_final_flare_ft,
        x_zero=geo.x_zero_ft,
        tan1=geo.tan_steep,
        x_center=geo.x_center_ft,
        h_center=geo.h_center_ft,
        r=geo.r_flare_ft,
        tan2=geo.tan_shallow,
        x_aim=geo.x_aim_ft,
        h_decay=geo.h_decay_ft,
        sigma=geo.sigma_ft,
        h_gear=geo.h_gear_ft,
        v0=v0,
        sb0=sb0_deg,
        hdot_final=il.hdot_final_fps,
        h_ff=geo.h_final_flare_ft,
        mass=vehicle.mass_slug,
        area=vehicle.wing_area_ft2,
        span=vehicle.span_ft,
        mac=vehicle.mac_height_above_gear_ft,
        sb_rate=vehicle.speedbrake_rate_dps,
        gear_time=vehicle.gear_deploy_time_s,
    )
    return np.array([values[n] for n in PARAMETERS])


def _final_speedbrake(
    il: ILoads, newton: Any, res_fn: Any, p: np.ndarray, sb0_deg: float
) -> tuple[float, float, int]:
    """Constant speedbrake below h_flare (deg) that touches down at ``v_land_keas``.

    Returns the setting, the Newton residual (kt) and the Newton iteration count.
    Raises ``energy_solution`` (no convergence) or ``speedbrake_authority``.
    """
    pt = np.append(p, il.v_land_keas)
    sb2 = float(newton(sb0_deg, pt))
    stats = newton.stats()
    residual = float(res_fn(sb2, pt))
    if not (math.isfinite(sb2) and abs(residual) < 1e-3):
        raise InfeasibleILoads(
            "energy_solution",
            f"no constant speedbrake setting reaches v_land_keas={il.v_land_keas:g} (Newton residual {residual:.3g} kt)",
        )
    if not 0.0 <= sb2 <= SPEEDBRAKE_MAX_DEG:
        more = (
            "more drag than full speedbrake gives"
            if sb2 > SPEEDBRAKE_MAX_DEG
            else "less drag than a closed speedbrake"
        )
        raise InfeasibleILoads(
            "speedbrake_authority",
            f"touching down at v_land_keas={il.v_land_keas:g} needs {sb2:.1f} deg of speedbrake from h_flare "
            f"({more}); authority is [0, {SPEEDBRAKE_MAX_DEG}] deg",
        )
    iterations = int(stats.get("iter_count", -1)) if isinstance(stats, dict) else -1
    return sb2, residual, iterations


def _check_path(il: ILoads, nodes: dict[str, np.ndarray]) -> None:
    """Raise ``lift_coefficient`` or ``load_factor`` where the path asks too much."""
    over = nodes["cl"] - nodes["cl_max"]
    if np.any(over > 0):
        i = int(np.argmax(over))
        raise InfeasibleILoads(
            "lift_coefficient",
            f"the path needs C_L={nodes['cl'][i]:.3f} at x={nodes['x_ft'][i]:.0f} ft, h={nodes['h_ft'][i]:.0f} ft, "
            f"above the vehicle's C_L,max={nodes['cl_max'][i]:.3f} at the angle-of-attack limit",
        )
    if np.max(nodes["nz_g"]) > NZ_LIMIT_G:
        i = int(np.argmax(nodes["nz_g"]))
        raise InfeasibleILoads(
            "load_factor",
            f"the path needs nz={nodes['nz_g'][i]:.2f} g at x={nodes['x_ft'][i]:.0f} ft, h={nodes['h_ft'][i]:.0f} ft "
            f"(circle-exponential junction with r_flare_ft={il.r_flare_ft:g}, sigma_ft={il.sigma_ft:g}), "
            f"above the vehicle's {NZ_LIMIT_G} g limit",
        )
