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
from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from alip.atmosphere import (
    G_FPS2,
    KT_PER_FPS,
    RHO0_SLUG_FT3,
    density_ratio,
    speed_of_sound_fps,
)
from alip.errors import InfeasibleILoads
from alip.geometry import Geometry
from alip.iloads import ILoads
from alip.polar import HB_GRID, MACH_GRID, SPEEDBRAKE_MAX_DEG, TrimmedPolar
from alip.vehicle import VehicleData

__all__ = ["EnergySolution", "solve_energy", "STEPS", "NZ_LIMIT_G"]

#: Largest normal load factor a reference may demand: the orbiter's 2.5 g structural design limit.
NZ_LIMIT_G = 2.5

#: RK4 steps per segment: pre-flare line, circle, exponential (in x) and final flare (in h).
STEPS = (4, 30, 30, 30)
#: Heights of the steep-glide speedbrake nodes between h_start and h_flare.
_STEEP_NODES = 12

_P = (
    "x_flare x_tangent x_exp x_ff x_zero tan1 x_center h_center r tan2 x_aim h_decay sigma h_gear "
    "v0 sb0 hdot_final h_ff mass area span mac sb_rate gear_time"
).split()
_IDX = {n: i for i, n in enumerate(_P)}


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


def _segment_profile(kind: str, x, p):
    """h, h', h'' on a segment of known kind (casadi or numpy)."""
    P = lambda n: p[_IDX[n]]  # noqa: E731
    if kind == "line":
        return (P("x_zero") - x) * P("tan1"), -P("tan1"), 0.0 * x
    if kind == "circle":
        u = x - P("x_center")
        root = ca.sqrt(P("r") ** 2 - u**2)
        return P("h_center") - root, u / root, P("r") ** 2 / root**3
    e = ca.exp((P("x_exp") - x) / P("sigma"))
    return (
        (P("x_aim") - x) * P("tan2") + P("h_decay") * e,
        -P("tan2") - P("h_decay") / P("sigma") * e,
        P("h_decay") / P("sigma") ** 2 * e,
    )


def _speedbrake(t, sb2, p):
    """Rate-limited ramp from the steep-glide setting sb0 to sb2, t from x_flare (s)."""
    delta = p[_IDX["sb0"]] - sb2
    ramp = p[_IDX["sb_rate"]] * t
    return sb2 + delta - ca.fmin(ca.fmax(delta, -ramp), ramp)


def _aero(cd_fn, alpha_fn, clmax_fn, h, v, cl, sb, gear, p):
    mach = ca.fmin(ca.fmax(v / speed_of_sound_fps(h), MACH_GRID[0]), MACH_GRID[-1])
    hb = ca.fmin(ca.fmax((h + p[_IDX["mac"]]) / p[_IDX["span"]], HB_GRID[0]), HB_GRID[-1])
    return (
        cd_fn(ca.vertcat(cl, mach, sb, gear, hb)),
        alpha_fn(ca.vertcat(cl, mach, sb, gear, hb)),
        clmax_fn(ca.vertcat(mach, sb, gear, hb)),
    )


@lru_cache(maxsize=8)
def _compiled(polar_id: int, polar: TrimmedPolar):
    """Build the casadi functions once per polar: residual, trajectory, Newton rootfinder."""
    del polar_id
    cd_fn, alpha_fn, clmax_fn = polar.casadi_cd(), polar.casadi_alpha(), polar.casadi_cl_max()
    sb2 = ca.SX.sym("sb2")
    p = ca.SX.sym("p", len(_P))
    P = lambda n: p[_IDX[n]]  # noqa: E731
    mass, area = P("mass"), P("area")

    def x_rhs(kind, x, s):
        v, t, gear = s[0], s[1], ca.fmin(s[2], 1.0)
        h, hp, hpp = _segment_profile(kind, x, p)
        cosg = 1.0 / ca.sqrt(1.0 + hp**2)
        sing = hp * cosg
        q = 0.5 * RHO0_SLUG_FT3 * density_ratio(h) * v**2
        lift = mass * (v * v * cosg**3 * hpp + G_FPS2 * cosg)
        cl = lift / (q * area)
        sb = _speedbrake(t, sb2, p)
        cd, alpha, clmax = _aero(cd_fn, alpha_fn, clmax_fn, h, v, cl, sb, gear, p)
        vdot = -q * area * cd / mass - G_FPS2 * sing
        dtdx = 1.0 / (v * cosg)
        gear_rate = ca.if_else(h < P("h_gear"), 1.0 / P("gear_time"), 0.0) * ca.if_else(
            gear < 1.0, 1.0, 0.0
        )
        deriv = ca.vertcat(vdot * dtdx, dtdx, gear_rate * dtdx)
        extra = ca.vertcat(h, cl, clmax, alpha, sb, lift / (mass * G_FPS2), v * sing)
        return deriv, extra

    def rk4(f, a, b, n, s0, kind):
        step = (b - a) / n
        s = s0
        rows = []
        for k in range(n + 1):
            xk = a + k * step
            d, extra = f(kind, xk, s)
            rows.append(ca.vertcat(xk, s, extra))
            if k == n:
                break
            k1 = d
            k2, _ = f(kind, xk + step / 2, s + step / 2 * k1)
            k3, _ = f(kind, xk + step / 2, s + step / 2 * k2)
            k4, _ = f(kind, xk + step, s + step * k3)
            s = s + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return s, rows

    s = ca.vertcat(P("v0"), 0.0, 0.0)
    rows = []
    bounds = [
        ("line", P("x_flare"), P("x_tangent")),
        ("circle", P("x_tangent"), P("x_exp")),
        ("exp", P("x_exp"), P("x_ff")),
    ]
    for (kind, a, b), n in zip(bounds, STEPS[:3], strict=True):
        s, seg_rows = rk4(x_rhs, a, b, n, s, kind)
        rows.extend(seg_rows if not rows else seg_rows[1:])

    # final flare, integrated in h from h_ff to 0: state (V, t, gear, x)
    _, hp_e, _ = _segment_profile("exp", P("x_ff"), p)
    v_e = s[0]
    hdot_entry = v_e * hp_e / ca.sqrt(1.0 + hp_e**2)
    tau = P("h_ff") / (P("hdot_final") - hdot_entry)

    def h_rhs(_kind, h, st):
        v, t, gear = st[0], st[1], ca.fmin(st[2], 1.0)
        hdot = P("hdot_final") - h / tau
        hddot = -hdot / tau
        sing = hdot / v
        cosg = ca.sqrt(1.0 - sing**2)
        q = 0.5 * RHO0_SLUG_FT3 * density_ratio(h) * v**2
        sb = _speedbrake(t, sb2, p)
        vdot = -G_FPS2 * sing
        for _ in range(2):  # γ̇ depends on V̇: two fixed-point passes
            gdot = (hddot - sing * vdot) / (v * cosg)
            lift = mass * (v * gdot + G_FPS2 * cosg)
            cl = lift / (q * area)
            cd, alpha, clmax = _aero(cd_fn, alpha_fn, clmax_fn, h, v, cl, sb, gear, p)
            vdot = -q * area * cd / mass - G_FPS2 * sing
        gear_rate = ca.if_else(gear < 1.0, 1.0 / P("gear_time"), 0.0)
        deriv = ca.vertcat(vdot / hdot, 1.0 / hdot, gear_rate / hdot, v * cosg / hdot)
        extra = ca.vertcat(h, cl, clmax, alpha, sb, lift / (mass * G_FPS2), hdot)
        return deriv, extra

    sf = ca.vertcat(s, P("x_ff"))
    sf, flare_rows = rk4(h_rhs, P("h_ff"), 0.0 * P("h_ff"), STEPS[3], sf, "flare")
    # flare rows hold (h, V, t, gear, x, extra); reorder to (x, V, t, gear, extra)
    flare_rows = [ca.vertcat(r[4], r[1], r[2], r[3], r[5:]) for r in flare_rows[1:]]
    table = ca.horzcat(*(rows + flare_rows)).T
    v_td = sf[0]
    residual = v_td * KT_PER_FPS  # sea-level runway: EAS = TAS at h = 0
    out = ca.vertcat(residual, sf[1], sf[3], tau, hdot_entry)
    traj = ca.Function("alip_traj", [sb2, p], [table, out])
    target = ca.SX.sym("target")
    res_fn = ca.Function("alip_res", [sb2, ca.vertcat(p, target)], [residual - target])
    newton = ca.rootfinder(
        "alip_newton", "newton", res_fn, {"abstol": 1e-7, "max_iter": 30, "error_on_fail": False}
    )
    return traj, newton, res_fn


_NODE_COLUMNS = (
    "x_ft",
    "v_tas_fps",
    "time_s",
    "gear",
    "h_ft",
    "cl",
    "cl_max",
    "alpha_deg",
    "speedbrake_deg",
    "nz_g",
    "hdot_fps",
)


@lru_cache(maxsize=8)
def _steep_solver(polar_id: int, polar: TrimmedPolar):
    """Newton solver for the speedbrake that holds q̄ on the steep glide at one height."""
    del polar_id
    cd_fn = polar.casadi_cd()
    sb = ca.SX.sym("sb")
    p = ca.SX.sym("p", 7)  # h, qbar, tan1, mass, area, span, mac
    h, qbar, tan1, mass, area, span, mac = (p[i] for i in range(7))
    gamma = -ca.atan(tan1)
    v_eas = ca.sqrt(2.0 * qbar / RHO0_SLUG_FT3)
    sig = density_ratio(h)
    v = v_eas / ca.sqrt(sig)
    # constant EAS: dV/dt = dV/dh * hdot, dV/dh = -V/(2σ) dσ/dh
    dsig = ca.jacobian(sig, h)
    vdot = -v / (2.0 * sig) * dsig * v * ca.sin(gamma)
    weight = mass * G_FPS2
    cl = weight * ca.cos(gamma) / (qbar * area)
    cd_req = (-mass * vdot - weight * ca.sin(gamma)) / (qbar * area)
    mach = ca.fmin(ca.fmax(v / speed_of_sound_fps(h), MACH_GRID[0]), MACH_GRID[-1])
    hb = ca.fmin(ca.fmax((h + mac) / span, HB_GRID[0]), HB_GRID[-1])
    res = cd_fn(ca.vertcat(cl, mach, sb, 0.0, hb)) - cd_req
    f = ca.Function("steep_res", [sb, p], [res])
    return ca.rootfinder(
        "steep_newton", "newton", f, {"abstol": 1e-9, "max_iter": 30, "error_on_fail": False}
    )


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
    traj, newton, res_fn = _compiled(key, polar)
    sb2, residual, iterations = _final_speedbrake(il, newton, res_fn, p, float(steep_sb[-1]))
    table, out = traj(sb2, p)
    table = np.asarray(table)
    out = np.asarray(out).ravel()
    nodes = {name: table[:, i].copy() for i, name in enumerate(_NODE_COLUMNS)}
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
    steep = _steep_solver(id(polar), polar)
    heights = np.linspace(geo.h_start_ft, geo.h_flare_ft, _STEEP_NODES)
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
    steep_sb = np.asarray(steep.map(_STEEP_NODES)(np.full(_STEEP_NODES, 40.0), pv)).ravel()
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
    """The parameter vector (order :data:`_P`) of the below-h_flare trajectory integration."""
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
    return np.array([values[n] for n in _P])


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
