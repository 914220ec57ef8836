"""Casadi model of the point-mass dynamics along the reference path (used by :mod:`alip.energy`).

Flat earth, still air, the vehicle exactly on the geometric path::

    dV/dt = -D/m - g sin γ,   L = m (V γ̇ + g cos γ),   γ̇ = V cos³γ · h''(x)
    C_L = L / (q̄ S)  ->  C_D = C_D,trim(C_L, M, δsb, gear, h/b)  (alip.polar),  D = q̄ S C_D

The functions are built once per trimmed polar and cached: :func:`compiled` gives the
below-h_flare trajectory (RK4 in x over the pre-flare line, circle and exponential, then in h
through the final flare), the touchdown-speed residual and its Newton rootfinder;
:func:`steep_solver` gives the Newton solver for the steep-glide speedbrake. Parameter vectors
follow :data:`PARAMETERS`; trajectory tables follow :data:`NODE_COLUMNS`.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca

from alip.atmosphere import (
    G_FPS2,
    KT_PER_FPS,
    RHO0_SLUG_FT3,
    density_ratio,
    speed_of_sound_fps,
)
from alip.polar import HB_GRID, MACH_GRID, TrimmedPolar

__all__ = ["NODE_COLUMNS", "PARAMETERS", "STEPS", "STEEP_NODES", "compiled", "steep_solver"]

#: RK4 steps per segment: pre-flare line, circle, exponential (in x) and final flare (in h).
STEPS = (4, 30, 30, 30)
#: Heights of the steep-glide speedbrake nodes between h_start and h_flare.
STEEP_NODES = 12

PARAMETERS = (
    "x_flare x_tangent x_exp x_ff x_zero tan1 x_center h_center r tan2 x_aim h_decay sigma h_gear "
    "v0 sb0 hdot_final h_ff mass area span mac sb_rate gear_time"
).split()
_IDX = {n: i for i, n in enumerate(PARAMETERS)}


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
def compiled(polar_id: int, polar: TrimmedPolar):
    """Build the casadi functions once per polar: residual, trajectory, Newton rootfinder."""
    del polar_id
    cd_fn, alpha_fn, clmax_fn = polar.casadi_cd(), polar.casadi_alpha(), polar.casadi_cl_max()
    sb2 = ca.SX.sym("sb2")
    p = ca.SX.sym("p", len(PARAMETERS))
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


NODE_COLUMNS = (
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
def steep_solver(polar_id: int, polar: TrimmedPolar):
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
