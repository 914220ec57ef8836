"""Trimmed drag polar of the vehicle, tabulated for casadi.

From the model's aero tables (:mod:`alip.vehicle`), for every Mach number, speedbrake angle,
gear position and height above ground, the elevon is set for zero pitching moment about the CG
(moment transfer from the aerodynamic reference point included), and the resulting trimmed lift
and drag are tabulated against angle of attack and inverted to drag as a function of lift:
``CD_trim(CL, M, δsb, gear, h/b)``. The body flap stays at 0°. casadi linear interpolants over
that grid give ALIP its drag and maximum-lift models with AD derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from alip.vehicle import VehicleData, load_vehicle

__all__ = ["TrimmedPolar", "trimmed_polar", "ALPHA_MAX_DEG", "SPEEDBRAKE_MAX_DEG"]

#: Highest angle of attack ALIP lets the reference use (tail-scrape margin at touchdown), deg.
ALPHA_MAX_DEG = 16.0
#: Speedbrake authority, deg (ADDB table end).
SPEEDBRAKE_MAX_DEG = 87.2
ELEVON_LIMITS_DEG = (-35.0, 20.0)

CL_GRID = np.round(np.arange(-0.2, 1.3001, 0.025), 6)
MACH_GRID = np.array([0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.7, 0.8])
SPEEDBRAKE_GRID = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 87.2])
GEAR_GRID = np.array([0.0, 1.0])
HB_GRID = np.array([0.025, 0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0, 1.5])
_ALPHA_GRID = np.arange(-5.0, 25.0001, 0.25)


@dataclass(frozen=True, eq=False)
class TrimmedPolar:
    """Trimmed aerodynamics on the grid (CL, M, δsb, gear, h/b) and casadi interpolants.

    Attributes
    ----------
    cd : numpy.ndarray
        Trimmed drag coefficient, shape (len(CL_GRID), len(MACH_GRID), len(SPEEDBRAKE_GRID), 2, len(HB_GRID)).
    alpha_deg, elevon_deg : numpy.ndarray
        Angle of attack and trim elevon on the same grid, deg.
    cl_max : numpy.ndarray
        Trimmed CL at :data:`ALPHA_MAX_DEG`, shape (M, δsb, gear, h/b).
    """

    cd: np.ndarray = field(repr=False)
    alpha_deg: np.ndarray = field(repr=False)
    elevon_deg: np.ndarray = field(repr=False)
    cl_max: np.ndarray = field(repr=False)

    def casadi_cd(self) -> ca.Function:
        """casadi Function ``CD(CL, M, δsb, gear, h/b)`` (linear interpolation, AD-able)."""
        return _interpolant("cd_trim", (CL_GRID, *_CONDITION_GRIDS), self.cd)

    def casadi_alpha(self) -> ca.Function:
        """casadi Function ``α_deg(CL, M, δsb, gear, h/b)``."""
        return _interpolant("alpha_trim", (CL_GRID, *_CONDITION_GRIDS), self.alpha_deg)

    def casadi_cl_max(self) -> ca.Function:
        """casadi Function ``CL_max(M, δsb, gear, h/b)``."""
        return _interpolant("cl_max", _CONDITION_GRIDS, self.cl_max)


_CONDITION_GRIDS = (MACH_GRID, SPEEDBRAKE_GRID, GEAR_GRID, HB_GRID)


def _interpolant(name: str, grids: tuple[np.ndarray, ...], values: np.ndarray) -> ca.Function:
    """casadi linear interpolant over ``grids`` (values in Fortran order, as casadi expects)."""
    return ca.interpolant(
        name, "linear", [g.tolist() for g in grids], values.ravel(order="F").tolist()
    )


def _trim_at_mach(v: VehicleData, mach: float):
    """Trimmed (CL, CD, δe) at one Mach number over (δsb, gear, h/b, α), shape (nsb, 2, nhb, nα)."""
    t = v.tables
    sb = SPEEDBRAKE_GRID[:, None, None, None]
    gear = GEAR_GRID[None, :, None, None]
    hb = HB_GRID[None, None, :, None]
    a = _ALPHA_GRID[None, None, None, :]
    shape = (SPEEDBRAKE_GRID.size, GEAR_GRID.size, HB_GRID.size, _ALPHA_GRID.size)
    m = np.full(shape, mach)
    a, sb, gear, hb = (np.broadcast_to(arr, shape) for arr in (a, sb, gear, hb))
    cl0 = (
        t["CL_basic"](a, m)
        + t["dCL_speedbrake"](sb, m)
        + gear * t["dCL_gear"](a)
        + t["dCL_ground"](hb, a)
    )
    cd0 = (
        t["CD_basic"](a, m)
        + t["dCD_speedbrake"](sb, m)
        + gear * t["dCD_gear"](a)
        + t["dCD_ground"](hb, a)
    )
    cm0 = t["Cm_basic"](a, m) + t["dCm_speedbrake"](sb, m) + t["dCm_ground"](hb, a)
    arm = (v.x_cg_in - v.x_aero_ref_in) / 12.0 / v.chord_ft  # + when the CG is aft of the AERORP
    rad = np.radians(a)
    de_grid = t["dCm_elevon"].rows
    cm_e = t["dCm_elevon"](de_grid, np.full_like(de_grid, mach))  # decreasing in δe
    order = np.argsort(-cm_e)
    de = np.zeros(shape)
    for _ in range(3):  # fixed point: the elevon's own lift changes the CG moment transfer
        cl = cl0 + t["dCL_elevon"](de, m)
        cd = cd0 + t["dCD_elevon"](de, m)
        need = -(cm0 + arm * (cl * np.cos(rad) + cd * np.sin(rad)))
        de = np.clip(np.interp(-need, -cm_e[order], de_grid[order]), *ELEVON_LIMITS_DEG)
    return cl0 + t["dCL_elevon"](de, m), cd0 + t["dCD_elevon"](de, m), de


_POLAR_CACHE: dict[tuple, tuple[object, TrimmedPolar]] = {}


def trimmed_polar(vehicle: VehicleData | None = None) -> TrimmedPolar:
    """The trimmed polar of ``vehicle`` (default: the shipped model), cached per aero data set.

    The polar does not depend on weight, so :meth:`VehicleData.with_weight` copies share it.
    """
    v = load_vehicle() if vehicle is None else vehicle
    key = (id(v.tables), v.x_cg_in, v.x_aero_ref_in, v.chord_ft)
    hit = _POLAR_CACHE.get(key)
    if hit is None or hit[0] is not v.tables:
        hit = (v.tables, build_polar(v))
        _POLAR_CACHE[key] = hit
    return hit[1]


def build_polar(v: VehicleData) -> TrimmedPolar:
    """Tabulate the trimmed polar of ``v`` on the module grids."""
    shape = (CL_GRID.size, MACH_GRID.size, SPEEDBRAKE_GRID.size, GEAR_GRID.size, HB_GRID.size)
    cd = np.empty(shape)
    alpha = np.empty(shape)
    elevon = np.empty(shape)
    cl_max = np.empty(shape[1:])
    usable = _ALPHA_GRID <= 20.0  # CL rises monotonically with α there
    for i, mach in enumerate(MACH_GRID):
        cl, cdv, de = _trim_at_mach(v, mach)
        cl_max[i] = _interp_last(np.full(cl.shape[:-1], ALPHA_MAX_DEG), _ALPHA_GRID, cl)
        for j, k, m in np.ndindex(cl.shape[:-1]):
            cl_u = np.maximum.accumulate(cl[j, k, m, usable])  # guard against tiny table wiggles
            cd[:, i, j, k, m] = np.interp(CL_GRID, cl_u, cdv[j, k, m, usable])
            alpha[:, i, j, k, m] = np.interp(CL_GRID, cl_u, _ALPHA_GRID[usable])
            elevon[:, i, j, k, m] = np.interp(CL_GRID, cl_u, de[j, k, m, usable])
    return TrimmedPolar(cd=cd, alpha_deg=alpha, elevon_deg=elevon, cl_max=cl_max)


def _interp_last(x: np.ndarray, xp: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """np.interp along the last axis of ``fp`` at the same ``x`` for every leading index."""
    j = int(np.clip(np.searchsorted(xp, x.flat[0]) - 1, 0, xp.size - 2))
    w = (x - xp[j]) / (xp[j + 1] - xp[j])
    return fp[..., j] * (1 - w) + fp[..., j + 1] * w
