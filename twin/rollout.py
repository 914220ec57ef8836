"""Braking rollout: a point-mass model from nose-gear contact to the stop (no JSBSim).

The twin flies the landing in JSBSim up to nose-gear contact (derotation,
:mod:`twin.guidance.derotation`); flying the rest of the rollout there would triple the cost of a
flight, so from the state at nose-gear contact the ground run is this model (docs/twin.md,
"Derotation and rollout"):

    m dV/dt = -(D(u) + D_chute(u, t) + mu_roll N(u) + F_brake(V)),   dx/dt = V,

* V ground speed, u = V + w airspeed along the runway (w the headwind at nose-gear contact,
  held), m = W / g;
* D = q S C_D and L = q S C_L with q = rho u |u| / 2 (signed) and the three-point aero
  coefficients of the vehicle model at nose-gear contact (speedbrake open, gear down, ground
  effect, the flight's aero scales: ``Vehicle(drag=...)`` moves them);
* N = max(W - L, 0) the load on the wheels;
* F_brake = min(m a_brake, mu_brake N) once V <= the brake-on ground speed, else 0: the brakes
  alone would decelerate the vehicle at ``a_brake`` ("moderate braking"), limited by the
  friction available; aero drag and rolling resistance add to them;
* D_chute = q (C_D S)_chute f(t) the drag chute (the orbiter's 40 ft chute, flown from 1992 on):
  deployed at nose-gear contact (or once the ground speed falls to the 230 kt deploy limit, if
  faster), reefed (f = ``chute_reefed_fraction``) from ``chute_reefed_s`` after the command,
  fully open (f = 1) from ``chute_full_s``, jettisoned at ``chute_jettison_kt`` ground speed.

The brake energy is the integral of F_brake V dt = the integral of F_brake dx.  Where the force
law depends on V only (before the deploy, and from the chute's full opening on) the integration
is exact in form: with V as the independent variable (dx/dV = -m V / F, dt/dV = -m / F,
dE/dV = -m V F_brake / F), split where the force law has a kink (brake-on speed, the friction
limit, wheels unloaded, airspeed through zero, the chute's jettison speed), each piece by
fixed-step RK4 on a smooth integrand (``RolloutParams.steps`` per piece; a linear integrand, as
with drag and rolling friction zeroed, is integrated exactly).  The chute's opening (the
``chute_full_s`` seconds after the deploy command, where the drag depends on time) is
integrated in time by fixed-step RK4 (``RolloutParams.opening_steps`` per stage), the brake-on
speed located inside its step by linear interpolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from twin.checks import check_range
from twin.constants import G_FPS2, KT_PER_FPS

__all__ = ["BrakingRollout", "RolloutParams", "RolloutStart", "braking_rollout"]

_FPS_PER_KT = 1.0 / KT_PER_FPS
#: RK4 sub-steps of the chute-opening step in which the brakes come on.
_BRAKE_SUBSTEPS = 64


@dataclass(frozen=True)
class RolloutParams:
    """Constants of the braking rollout (defaults: orbiter practice, docs/twin.md).

    Attributes
    ----------
    brake_on_kt : float
        Ground speed at which braking begins, kt (orbiter practice about 140 kt, Shuttle Crew
        Operations Manual sec. 2.14 [unconfirmed]).
    brake_decel_fps2 : float
        Deceleration the brakes alone give, ft/s^2 ("moderate braking", 8 ft/s^2, same source
        [unconfirmed]).
    mu_roll : float
        Rolling-resistance coefficient of the tyres (0.02: the hv model's gear, JSBSim
        Shuttle.xml and FlightGear SpaceShuttle values).
    mu_brake : float
        Tyre-runway friction available to the brakes (0.4: a dry-concrete anti-skid value,
        project's choice; the hv model's static friction is 0.5).
    chute : bool
        Deploy the drag chute (default True; False: a landing without it).
    chute_cds_ft2 : float
        Drag area C_D S of the open chute, ft^2: 40 ft nominal diameter (design-plane.blogspot.com
        2009/08 [unverified]), S_0 = pi 40^2 / 4 = 1,256.6 ft^2, times C_D0 = 0.5, the low end of
        the ribbon parachutes' 0.50-0.55 (Knacke, Parachute Recovery Systems Design Manual,
        NWC TP 6575, 1991, conical ribbon); the FlightGear SpaceShuttle model uses less
        (600 ft^2 at C_D 0.25-0.3).
    chute_reefed_fraction : float
        Drag of the reefed chute as a share of the open one (0.4, project's choice: no public
        reefing ratio was found).
    chute_reefed_s, chute_full_s : float
        Time from the deploy command to the reefed and to the full opening, s (2.5 and 6.3:
        Space Shuttle Ultra ``ParameterValues.h``).
    chute_deploy_max_kt : float
        Highest ground speed at which the chute may be deployed, kt (230: the chute breaks
        above it; Space Shuttle Ultra ``ParameterValues.h``, FGMEMBERS/SpaceShuttle
        ``Nasal/limits.nas``).
    chute_jettison_kt : float
        Ground speed at which the chute is jettisoned, kt (60: same sources).
    steps : int
        RK4 steps per piece of the integration in speed.
    opening_steps : int
        RK4 time steps per stage of the chute's opening.
    """

    brake_on_kt: float = 140.0
    brake_decel_fps2: float = 8.0
    mu_roll: float = 0.02
    mu_brake: float = 0.4
    chute: bool = True
    chute_cds_ft2: float = 0.5 * math.pi * 40.0**2 / 4.0
    chute_reefed_fraction: float = 0.4
    chute_reefed_s: float = 2.5
    chute_full_s: float = 6.3
    chute_deploy_max_kt: float = 230.0
    chute_jettison_kt: float = 60.0
    steps: int = 200
    opening_steps: int = 200

    def __post_init__(self) -> None:
        check_range("brake_on_kt", self.brake_on_kt, 0.0, 300.0)
        check_range("brake_decel_fps2", self.brake_decel_fps2, 0.0, 32.0)
        check_range("mu_roll", self.mu_roll, 0.0, 0.5)
        check_range("mu_brake", self.mu_brake, 0.0, 1.5)
        check_range("chute_cds_ft2", self.chute_cds_ft2, 0.0, 5000.0)
        check_range("chute_reefed_fraction", self.chute_reefed_fraction, 0.0, 1.0)
        check_range("chute_reefed_s", self.chute_reefed_s, 0.0, 30.0)
        check_range("chute_full_s", self.chute_full_s, self.chute_reefed_s, 60.0)
        check_range("chute_deploy_max_kt", self.chute_deploy_max_kt, 0.0, 400.0)
        check_range("chute_jettison_kt", self.chute_jettison_kt, 0.0, self.chute_deploy_max_kt)
        if not isinstance(self.chute, bool):
            raise ValueError(f"chute must be a bool, got {self.chute!r}")
        for name in ("steps", "opening_steps"):
            n = getattr(self, name)
            if not isinstance(n, int) or n < 1:
                raise ValueError(f"{name} must be an int >= 1, got {n!r}")


@dataclass(frozen=True)
class RolloutStart:
    """The state the model starts from (nose-gear contact).

    Attributes
    ----------
    v_ground_fps : float
        Ground speed, ft/s (>= 0).
    x_ft : float
        Main-gear runway x, ft.
    weight_lb : float
        Weight, lb (> 0).
    headwind_fps : float
        Airspeed minus ground speed along the runway, ft/s (tailwind < 0), held.
    rho_slug_ft3 : float
        Air density, slug/ft^3.
    cd, cl : float
        Drag and lift coefficients of the three-point attitude (on ``s_ref_ft2``).
    s_ref_ft2 : float
        Reference (wing) area, ft^2.
    """

    v_ground_fps: float
    x_ft: float
    weight_lb: float
    headwind_fps: float
    rho_slug_ft3: float
    cd: float
    cl: float
    s_ref_ft2: float

    def __post_init__(self) -> None:
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v)):
                raise ValueError(f"RolloutStart.{name} must be a finite number, got {v!r}")
        if self.v_ground_fps < 0.0 or self.weight_lb <= 0.0 or self.rho_slug_ft3 < 0.0:
            raise ValueError(
                "RolloutStart needs v_ground_fps >= 0, weight_lb > 0 and rho_slug_ft3 >= 0, got "
                f"{self.v_ground_fps}, {self.weight_lb}, {self.rho_slug_ft3}"
            )


@dataclass(frozen=True)
class BrakingRollout:
    """Result of :func:`braking_rollout` (from the start state to the stop).

    Attributes
    ----------
    distance_ft : float
        Ground run to the stop, ft.
    stop_x_ft : float
        Main-gear x at the stop, ft.
    brake_energy_ftlb : float
        Energy absorbed by the brakes (all wheels), ft*lb.
    time_s : float
        Time to the stop, s.
    brake_on_x_ft : float
        Main-gear x where braking begins, ft (the start x if already below the brake-on speed;
        NaN if the brakes never come on, ``brake_on_kt`` 0).
    chute_deploy_kt : float
        Ground speed at the chute's deploy command, kt (NaN: no chute, or the start already at
        or below its jettison speed).
    """

    distance_ft: float
    stop_x_ft: float
    brake_energy_ftlb: float
    time_s: float
    brake_on_x_ft: float
    chute_deploy_kt: float = math.nan


class _Forces:
    """The force law of one rollout (lbf, of the ground speed V in ft/s).

    ``chute`` is the share of the open chute's drag area flying (0 none, 1 fully open); the
    callers set it to 0 below the jettison speed (a piece's side of it, as for the brakes).
    """

    def __init__(self, start: RolloutStart, p: RolloutParams) -> None:
        self.w = start.weight_lb
        self.m = start.weight_lb / G_FPS2
        self.wind = start.headwind_fps
        half_rho_s = 0.5 * start.rho_slug_ft3 * start.s_ref_ft2
        self.kd = half_rho_s * start.cd
        self.kl = half_rho_s * start.cl
        self.kc = 0.5 * start.rho_slug_ft3 * p.chute_cds_ft2 if p.chute else 0.0
        self.mu_r = p.mu_roll
        self.mu_b = p.mu_brake
        self.f_brake_max = self.m * p.brake_decel_fps2
        self.v_brake = p.brake_on_kt * _FPS_PER_KT
        self.v_jettison = p.chute_jettison_kt * _FPS_PER_KT

    def load(self, v: float) -> float:
        u = v + self.wind
        n = self.w - self.kl * u * u
        return n if n > 0.0 else 0.0

    def brake(self, v: float, on: bool) -> float:
        """Brake force at V with the brakes ``on`` (a piece's side of the brake-on speed: the
        force jumps there, so a piece's end points take its own side's value)."""
        if not on:
            return 0.0
        f = self.mu_b * self.load(v)
        return f if f < self.f_brake_max else self.f_brake_max

    def total(self, v: float, on: bool, chute: float = 0.0) -> float:
        u = v + self.wind
        kd = self.kd + chute * self.kc
        return kd * u * abs(u) + self.mu_r * self.load(v) + self.brake(v, on)

    def kinks(self, v0: float, chute: float = 0.0) -> list[float]:
        """Ground speeds in (0, v0) where the force law changes form, descending."""
        pts = [self.v_brake, -self.wind]
        if chute > 0.0 and self.kc > 0.0:
            pts.append(self.v_jettison)
        if self.kl > 0.0:
            pts.append(math.sqrt(self.w / self.kl) - self.wind)  # wheels unloaded
            if self.mu_b > 0.0 and self.w > self.f_brake_max / self.mu_b:
                # friction limit: mu_b (W - kl u^2) = m a_brake
                pts.append(math.sqrt((self.w - self.f_brake_max / self.mu_b) / self.kl) - self.wind)
        return sorted({v for v in pts if 0.0 < v < v0}, reverse=True)


class _Run:
    """The running totals of one rollout: distance, time, brake energy, brake-on x."""

    def __init__(self, f: _Forces, p: RolloutParams, x0: float, v0: float) -> None:
        self.f, self.p, self.x0 = f, p, x0
        self.x = self.t = self.e = 0.0
        self.x_brake = x0 if v0 <= f.v_brake else math.nan

    def by_speed(self, v_hi: float, v_lo: float, chute: float) -> None:
        """From ground speed ``v_hi`` down to ``v_lo`` with a force law of V only."""
        f, m = self.f, self.f.m
        edges = [v_hi, *(v for v in f.kinks(v_hi, chute) if v > v_lo), v_lo]
        for hi, lo in zip(edges[:-1], edges[1:], strict=True):
            mid = 0.5 * (hi + lo)
            on = mid <= f.v_brake  # the brakes are on over this whole piece, or off
            share = chute if mid > f.v_jettison else 0.0  # and the chute pulls, or not
            if min(f.total(lo, on, share), f.total(mid, on, share), f.total(hi, on, share)) <= 0.0:
                raise ValueError(
                    f"no retarding force at ground speed {lo:.1f}-{hi:.1f} ft/s: the vehicle "
                    "would not stop (no rolling friction, brakes or drag)"
                )
            h = (hi - lo) / self.p.steps
            c = h / 6.0 * m
            x = t = e = 0.0
            for k in range(self.p.steps):
                va = hi - k * h
                vm = va - 0.5 * h
                vb = va - h
                da, dm, db = f.total(va, on, share), f.total(vm, on, share), f.total(vb, on, share)
                # Simpson = RK4 for a right-hand side that depends on V only
                x += c * (va / da + 4.0 * vm / dm + vb / db)
                t += c * (1.0 / da + 4.0 / dm + 1.0 / db)
                if on:
                    ba, bm, bb = f.brake(va, on), f.brake(vm, on), f.brake(vb, on)
                    e += c * (va * ba / da + 4.0 * vm * bm / dm + vb * bb / db)
            self.x += x
            self.t += t
            self.e += e
            if lo == f.v_brake:
                self.x_brake = self.x0 + self.x

    def by_time(self, v: float, duration_s: float, chute: float) -> float:
        """``duration_s`` seconds from ground speed ``v`` with the chute share ``chute``, or
        until the chute's jettison speed; returns the ground speed at the end."""
        f, n = self.f, self.p.opening_steps
        h = duration_s / n

        def rates(vv: float) -> tuple[float, float]:
            on = vv <= f.v_brake
            return -f.total(vv, on, chute) / f.m, f.brake(vv, on) * vv

        def step(vv: float, hh: float) -> tuple[float, float, float]:
            a1, p1 = rates(vv)
            a2, p2 = rates(vv + 0.5 * hh * a1)
            a3, p3 = rates(vv + 0.5 * hh * a2)
            a4, p4 = rates(vv + hh * a3)
            dv = hh / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            dx = hh * vv + hh * hh / 6.0 * (a1 + a2 + a3)  # RK4 of dx/dt = V
            return dv, dx, hh / 6.0 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)

        for _ in range(n):
            if v <= f.v_jettison:
                break
            dv, dx, de = step(v, h)
            if v + dv <= f.v_brake < v:
                # the brakes come on inside this step: take it in sub-steps, so the force's
                # jump falls inside one small one, and locate the brake-on x there
                dv = dx = de = 0.0
                for _ in range(_BRAKE_SUBSTEPS):
                    sv, sx, se = step(v + dv, h / _BRAKE_SUBSTEPS)
                    if v + dv + sv <= f.v_brake < v + dv:
                        frac = (v + dv - f.v_brake) / -sv
                        self.x_brake = self.x0 + self.x + dx + sx * frac
                    dv, dx, de = dv + sv, dx + sx, de + se
            self.x += dx
            self.t += h
            self.e += de
            v += dv
        return v


def braking_rollout(start: RolloutStart, params: RolloutParams | None = None) -> BrakingRollout:
    """Integrate the braking rollout from ``start`` to the stop (see the module docstring).

    Parameters
    ----------
    start : RolloutStart
        State at the start (nose-gear contact).
    params : RolloutParams, optional
        Braking, chute and friction constants (default ``RolloutParams()``).

    Returns
    -------
    BrakingRollout

    Raises
    ------
    ValueError
        The retarding force is not positive somewhere below the start speed (the vehicle would
        not stop: e.g. no rolling friction, no brakes).

    Examples
    --------
    Drag, rolling friction and the chute zeroed, brakes on from the start: V^2 / (2 a) and
    m V^2 / 2.

    >>> s = RolloutStart(200.0, 0.0, 32.174049, 0.0, 0.0, 0.0, 0.0, 2690.0)
    >>> p = RolloutParams(brake_on_kt=200.0, mu_roll=0.0, mu_brake=1.0, chute=False)
    >>> r = braking_rollout(s, p)
    >>> round(r.distance_ft, 6), round(r.brake_energy_ftlb, 6)
    (2500.0, 20000.0)
    """
    p = RolloutParams() if params is None else params
    f = _Forces(start, p)
    v = start.v_ground_fps
    run = _Run(f, p, start.x_ft, v)
    deploy_kt = math.nan
    full = 0.0
    if f.kc > 0.0:
        v_deploy = min(v, p.chute_deploy_max_kt * _FPS_PER_KT)
        if v_deploy > f.v_jettison:
            if v > v_deploy:
                run.by_speed(v, v_deploy, 0.0)
                v = v_deploy
            deploy_kt = v * KT_PER_FPS
            v = run.by_time(v, p.chute_reefed_s, 0.0)
            v = run.by_time(v, p.chute_full_s - p.chute_reefed_s, p.chute_reefed_fraction)
            full = 1.0
    run.by_speed(v, 0.0, full)
    return BrakingRollout(
        distance_ft=run.x,
        stop_x_ft=start.x_ft + run.x,
        brake_energy_ftlb=run.e,
        time_s=run.t,
        brake_on_x_ft=run.x_brake,
        chute_deploy_kt=deploy_kt,
    )
