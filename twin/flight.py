"""One twin flight: JSBSim 6-DOF of the hv model flying an ALIP reference to touchdown.

The FDM steps at 100 Hz (``FDM_DT_S``); the flight software (guidance, DAP, flex, slosh and the
limit checks) runs every ``CONTROL_EVERY`` steps (25 Hz, the Shuttle DAP rate).  Contact, height and NaN
checks run every FDM step on cached property nodes (JSBSim itself checks neither).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from twin import guidance
from twin.constants import (
    CONTROL_EVERY,
    FDM_DT_S,
    G_FPS2,
    KT_PER_FPS,
)
from twin.disturbances import Disturbances
from twin.flex import FlexMode, NotchFilter
from twin.guidance import Tracker
from twin.setup import FlightSetup, jsbsim_module
from twin.slosh import Slosh
from twin.touchdown import LOG_COLUMNS, FlightLog, Touchdown
from twin.vehicle import Vehicle

__all__ = ["fly", "ROLLOUT_S", "sink_limit_fps"]

_jsbsim = jsbsim_module  # kept for callers of the old private name

#: Seconds simulated after the first main-gear contact (bounce, tail strike, derotation checks).
ROLLOUT_S = 2.0
#: Meridional radius of curvature of WGS-84 at the equator, ft (runway x from latitude).
_M_FT = 6335439.327 / 0.3048
_N_FT = 6378137.0 / 0.3048
_FPS_PER_KT = 1.0 / KT_PER_FPS
_R2D = 180.0 / math.pi


def sink_limit_fps(weight_lb: float) -> float:
    """Structural main-gear sink-rate limit: 9.6 ft/s up to 211 klb, ~6 ft/s at 240 klb."""
    if weight_lb <= 211_000.0:
        return 9.6
    return max(6.0, 9.6 - 3.6 * (weight_lb - 211_000.0) / 29_000.0)


def fly(
    reference: Any,
    vehicle: Vehicle | None = None,
    disturbances: Disturbances | None = None,
    log: bool = False,
) -> Touchdown:
    """Fly ``reference`` (an :class:`alip.Reference`) with the JSBSim twin down to touchdown.

    Parameters
    ----------
    reference : alip.Reference
        Reference trajectory (runway frame, main-gear x and h).
    vehicle : Vehicle, optional
        Model, aero scales and weight (default nominal ``Vehicle()``).
    disturbances : Disturbances, optional
        Flex, slosh, wind, turbulence and seed (default: flex and slosh on, still air).
    log : bool
        Attach the 25 Hz :class:`FlightLog` to the result.

    Returns
    -------
    Touchdown
        Never raises for valid inputs: failures are statuses (``error`` carries the exception).
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    disturbances = Disturbances() if disturbances is None else disturbances
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"vehicle must be a twin.Vehicle, got {type(vehicle).__name__}")
    if not isinstance(disturbances, Disturbances):
        raise TypeError(
            f"disturbances must be a twin.Disturbances, got {type(disturbances).__name__}"
        )
    t_wall = time.perf_counter()
    try:
        td = _Flight(reference, vehicle, disturbances, log).run()
    except Exception as exc:  # noqa: BLE001 - a flight never raises: failures are statuses
        td = Touchdown("error", f"{type(exc).__name__}: {exc}")
    return _with_wall(td, time.perf_counter() - t_wall)


def _with_wall(td: Touchdown, wall_s: float) -> Touchdown:
    from dataclasses import replace

    return replace(td, wall_s=wall_s)


class _Flight(FlightSetup):
    """Main loop of one flight (one fresh FGFDMExec)."""

    def run(self) -> Touchdown:  # noqa: C901 - one flat loop is the fast loop
        ref = self.reference
        dist = self.dist
        fdm = self._init_fdm()
        flex = FlexMode(dist.flex_params) if dist.flex else None
        slosh = Slosh(dist.slosh_params) if dist.slosh else None
        _, de0 = self._trim(fdm, flex, slosh)
        # steady wind (set after the initial conditions: run_ic resets it); runway heading north
        fdm["atmosphere/wind-north-fps"] = -dist.headwind_kt * _FPS_PER_KT
        fdm["atmosphere/wind-east-fps"] = dist.crosswind_kt * _FPS_PER_KT
        tracker = Tracker(ref, FDM_DT_S * CONTROL_EVERY, de0)
        pm = fdm.get_property_manager()

        def node(name: str) -> Any:
            n = pm.get_node(name)
            if n is None:
                raise KeyError(f"no JSBSim property {name}")
            return n

        n_h = node("position/h-agl-ft")
        n_lat = node("position/lat-geod-rad")
        n_lon = node("position/long-gc-rad")
        n_hdot = node("velocities/h-dot-fps")
        n_vn = node("velocities/v-north-fps")
        n_ve = node("velocities/v-east-fps")
        n_vt = node("velocities/vt-fps")
        n_keas = node("velocities/ve-kts")
        n_qbar = node("aero/qbar-psf")
        n_gamma = node("flight-path/gamma-rad")
        n_theta = node("attitude/theta-rad")
        n_phi = node("attitude/phi-rad")
        n_alpha = node("aero/alpha-deg")
        n_beta = node("aero/beta-rad")
        n_p = node("velocities/p-rad_sec")
        n_q = node("velocities/q-rad_sec")
        n_r = node("velocities/r-rad_sec")
        n_nz = node("accelerations/Nz")
        n_qdot = node("accelerations/qdot-rad_sec2")
        n_fwz = node("forces/fwz-aero-lbs")
        n_fbx_a = node("forces/fbx-aero-lbs")
        n_fbx_g = node("forces/fbx-gear-lbs")
        n_fbz_g = node("forces/fbz-gear-lbs")
        n_dcle = node("aero/data/dCL_elevon")
        inv_mass = 1.0 / node("inertia/mass-slugs").get_double_value()  # no fuel burn: constant
        n_elev_cmd = node("fcs/elevon-cmd-deg")
        n_elev = node("fcs/elevon-pos-deg")
        n_sb_cmd = node("fcs/speedbrake-cmd-deg")
        n_sb = node("fcs/speedbrake-pos-deg")
        n_gear_cmd = node("gear/gear-cmd-norm")
        n_gear = node("gear/gear-pos-norm")
        n_ail = node("fcs/aileron-cmd-deg")
        n_rud = node("fcs/rudder-cmd-deg")
        n_slosh_f = node("external_reactions/slosh/magnitude")
        n_ext_m = node("external_reactions/flexslosh/magnitude-lbsft")
        names = self.geo.contact_names
        types = self.geo.contact_types
        wow_nodes = [
            node(f"gear/unit[{i}]/WOW" if types[i] == "BOGEY" else f"contact/unit[{i}]/WOW")
            for i in range(len(names))
        ]
        i_nose = names.index("NOSE_GEAR")
        i_mains = [names.index("LEFT_MAIN_GEAR"), names.index("RIGHT_MAIN_GEAR")]
        i_struct = [i for i, t in enumerate(types) if t == "STRUCTURE"]

        ax, bz = self.geo.main_gear_offset_ft()
        notch_q = NotchFilter(self.dist.flex_params.freq_hz, FDM_DT_S * CONTROL_EVERY)
        notch_nz = NotchFilter(self.dist.flex_params.freq_hz, FDM_DT_S * CONTROL_EVERY)
        notch_q.reset(0.0)
        notch_nz.reset(n_nz.get_double_value())
        l_acc = guidance.NZ_LEAD_FT
        s_ref, c_ref = self.geo.wing_area_ft2, self.geo.chord_ft
        lift_scale = self.vehicle.lift
        lat0 = n_lat.get_double_value()
        lon0 = n_lon.get_double_value()
        x_cg0 = self.x_cg0
        dt_c = FDM_DT_S * CONTROL_EVERY
        t_max = 1.5 * float(ref.touchdown.time_s) + 30.0
        x_runway_end = float(ref.touchdown.x_ft) + 12_000.0
        v_min_keas = 120.0
        sink_limit = sink_limit_fps(self.weight_lb)
        rows: list[tuple[float, ...]] | None = [] if self.log else None

        nz_max = -math.inf
        td: dict[str, Any] | None = None
        t_td = 0.0
        bounced = False
        air_steps = 0
        step = 0
        status, reason = "", ""
        t = 0.0
        run = fdm.run
        k_cycle = 0
        gear_written = 0.0
        while True:
            if k_cycle == 0:
                k_cycle = CONTROL_EVERY
                t = step * FDM_DT_S
                h_cg = n_h.get_double_value()
                theta = n_theta.get_double_value()
                if not (h_cg == h_cg and theta == theta):
                    status, reason = "diverged", f"NaN state at t={t:.2f} s"
                    break
                st, ct = math.sin(theta), math.cos(theta)
                q = n_q.get_double_value()
                h_g = h_cg - bz * ct - ax * st
                x_g = x_cg0 + (n_lat.get_double_value() - lat0) * _M_FT - ax * ct + bz * st
                y = (n_lon.get_double_value() - lon0) * _N_FT
                hdot = n_hdot.get_double_value()
                hdot_g = hdot + (bz * st - ax * ct) * q
                vn = n_vn.get_double_value()
                ve = n_ve.get_double_value()
                vg = math.hypot(vn, ve)
                vt = n_vt.get_double_value()
                keas = n_keas.get_double_value()
                qbar = n_qbar.get_double_value()
                nz = n_nz.get_double_value()
                phi = n_phi.get_double_value()
                alpha_deg = n_alpha.get_double_value()
                if nz > nz_max:
                    nz_max = nz
                # ------------------------------------------------ limit checks
                if abs(phi) > 1.05:
                    status, reason = (
                        "diverged",
                        f"bank {phi * _R2D:.0f} deg beyond 60 deg at t={t:.1f} s",
                    )
                elif not -0.8 < theta < 0.61:
                    status, reason = (
                        "diverged",
                        f"pitch {theta * _R2D:.0f} deg out of [-45, 35] at t={t:.1f} s",
                    )
                elif nz > 3.5 or nz < -1.0:
                    status, reason = (
                        "diverged",
                        f"load factor {nz:.2f} g out of [-1, 3.5] at t={t:.1f} s",
                    )
                elif td is None and tracker.phase == 2 and alpha_deg > 28.0:
                    status, reason = (
                        "no_touchdown",
                        f"stalled {h_g:.0f} ft above the runway in the final flare "
                        f"(alpha {alpha_deg:.1f} deg, {keas:.0f} KEAS): energy exhausted",
                    )
                elif td is None and (alpha_deg > 28.0 or alpha_deg < -12.0):
                    status, reason = (
                        "diverged",
                        f"angle of attack {alpha_deg:.1f} deg out of [-12, 28] at t={t:.1f} s",
                    )
                elif qbar > 700.0:
                    status, reason = (
                        "diverged",
                        f"dynamic pressure {qbar:.0f} psf above 700 at t={t:.1f} s",
                    )
                elif td is None and keas < v_min_keas:
                    status, reason = (
                        "no_touchdown",
                        f"airborne at {keas:.0f} KEAS (< {v_min_keas:.0f}): energy exhausted at x={x_g:.0f} ft",
                    )
                elif td is None and x_g > x_runway_end:
                    status, reason = (
                        "no_touchdown",
                        f"still airborne {h_g:.0f} ft high past x={x_runway_end:.0f} ft (floated off the runway)",
                    )
                elif td is None and h_g > ref.h_start_ft + 2000.0:
                    status, reason = "no_touchdown", f"climbed to {h_g:.0f} ft"
                elif t > t_max:
                    status, reason = "timeout", f"no touchdown after {t_max:.0f} s"
                if status:
                    break
                if td is not None and t >= t_td + ROLLOUT_S:
                    break
                # ------------------------------------------------ flex, slosh, sensors
                q_meas = q
                # blended load factor NZ_LEAD_FT ahead of the CG (see twin.guidance): removes
                # the elevon's direct-lift non-minimum phase; flex adds the accelerometer error
                nz_meas = nz + l_acc * n_qdot.get_double_value() / G_FPS2
                m_ext = 0.0
                if flex is not None:
                    q_mod = flex.modal_force(
                        n_fwz.get_double_value(),
                        qbar * s_ref * lift_scale * n_dcle.get_double_value(),
                        -n_fbz_g.get_double_value(),
                    )
                    flex.step(q_mod, dt_c)
                    q_meas = notch_q(q_meas + flex.pitch_rate_error_rad_s())
                    nz_meas = notch_nz(nz_meas + flex.nz_error_g())
                    m_ext += flex.moment_lbft(qbar, s_ref, c_ref)
                if slosh is not None:
                    fx = (n_fbx_a.get_double_value() + n_fbx_g.get_double_value()) * inv_mass
                    slosh.step(fx, nz, dt_c)
                    n_slosh_f.set_double_value(slosh.force_x_lbf())
                    m_ext += slosh.moment_lbft()
                n_ext_m.set_double_value(m_ext)
                # ------------------------------------------------ guidance and DAP
                elev, sb, gear, ail, rud = tracker.update(
                    x_g,
                    h_g if td is None else 0.0,
                    hdot,
                    vg,
                    vt,
                    keas,
                    qbar,
                    n_gamma.get_double_value(),
                    theta,
                    phi,
                    q_meas,
                    n_p.get_double_value(),
                    n_r.get_double_value(),
                    n_beta.get_double_value(),
                    nz_meas,
                    y,
                    ve,
                )
                n_elev_cmd.set_double_value(elev)
                n_sb_cmd.set_double_value(sb)
                if gear != gear_written:
                    n_gear_cmd.set_double_value(gear)
                    gear_written = gear
                n_ail.set_double_value(ail)
                n_rud.set_double_value(rud)
                if rows is not None:
                    rows.append(
                        (
                            t,
                            x_g,
                            h_g,
                            tracker.h_ref,
                            hdot_g,
                            tracker.hdot_ref,
                            keas,
                            tracker.keas_ref,
                            qbar,
                            alpha_deg,
                            theta * _R2D,
                            nz,
                            tracker.nz_cmd,
                            nz_meas,
                            q_meas * _R2D,
                            n_elev.get_double_value(),
                            n_sb.get_double_value(),
                            tracker.sb_ref,
                            n_gear.get_double_value(),
                            phi * _R2D,
                            y,
                            flex.eta if flex is not None else 0.0,
                            slosh.xi if slosh is not None else 0.0,
                            float(tracker.phase),
                        )
                    )
            run()
            step += 1
            k_cycle -= 1
            # ---------------------------------------------------- every FDM step: contacts, NaN
            # fast path: airborne, no contact force, height positive (NaN and underground fall
            # through to the checks below)
            f_gear = n_fbz_g.get_double_value()
            h_now = n_h.get_double_value()
            if td is None and f_gear == 0.0 and h_now > 0.0:  # NaN fails h_now > 0
                continue
            if h_now != h_now or f_gear != f_gear:
                status, reason = "diverged", f"NaN state at t={step * FDM_DT_S:.2f} s"
                break
            if h_now <= 0.0:
                status, reason = "crashed", f"CG below the runway at t={step * FDM_DT_S:.2f} s"
                break
            if f_gear != 0.0:
                hit = [names[i] for i in i_struct if wow_nodes[i].get_double_value() > 0.5]
                if hit:
                    theta_d = n_theta.get_double_value() * _R2D
                    what = (
                        "tail strike"
                        if any(n in ("BODY_FLAP_TE", "TAIL_CONE") for n in hit)
                        else "structure contact"
                    )
                    if n_gear.get_double_value() < 0.99 and td is None:
                        what = "gear-up landing"
                    status, reason = (
                        "crashed",
                        f"{what}: {', '.join(hit)} touched at pitch {theta_d:.1f} deg, t={step * FDM_DT_S:.2f} s",
                    )
                    break
                mains = [wow_nodes[i].get_double_value() > 0.5 for i in i_mains]
                if td is None:
                    if wow_nodes[i_nose].get_double_value() > 0.5 and not any(mains):
                        status, reason = "crashed", "nose gear touched down first"
                        break
                    if any(mains):
                        td = self._touchdown_state(fdm, lat0, ax, bz)
                        t_td = step * FDM_DT_S
                        tracker.touchdown(n_theta.get_double_value())
                        if td["sink_rate_fps"] > sink_limit:
                            status = "crashed"
                            reason = f"sink rate {td['sink_rate_fps']:.1f} ft/s above the structural limit {sink_limit:.1f} ft/s"
                            break
                        air_steps = 0
                elif any(mains):
                    air_steps = 0
                else:
                    air_steps += 1
            elif td is not None:
                air_steps += 1
            if td is not None:
                nz_now = n_nz.get_double_value()
                if nz_now > nz_max:
                    nz_max = nz_now
                if air_steps * FDM_DT_S > 0.2:
                    bounced = True
        flight_log = None
        if rows is not None:
            cols = list(zip(*rows, strict=True)) if rows else [[] for _ in LOG_COLUMNS]
            flight_log = FlightLog(
                {n: np.asarray(c, dtype=float) for n, c in zip(LOG_COLUMNS, cols, strict=True)}
            )
        if not status and td is None:
            status, reason = "timeout", "loop ended without touchdown"
        if not status:
            status = "ok"
            reason = "bounced" if bounced else ""
            if bounced:
                reason = "landed, main gear bounced"
        if td is None:
            return Touchdown(status, reason, nz_max_g=nz_max, time_s=t, log=flight_log)
        return Touchdown(
            status,
            reason,
            sink_rate_fps=td["sink_rate_fps"],
            horizontal_velocity_kt=td["horizontal_velocity_kt"],
            downrange_ft=td["downrange_ft"],
            keas=td["keas"],
            pitch_deg=td["pitch_deg"],
            alpha_deg=td["alpha_deg"],
            nz_max_g=nz_max,
            bounced=bounced,
            time_s=t_td,
            log=flight_log,
        )

    def _touchdown_state(self, fdm: Any, lat0: float, ax: float, bz: float) -> dict[str, float]:
        theta = fdm["attitude/theta-rad"]
        st, ct = math.sin(theta), math.cos(theta)
        q = fdm["velocities/q-rad_sec"]
        hdot_g = fdm["velocities/h-dot-fps"] + (bz * st - ax * ct) * q
        x_g = self.x_cg0 + (fdm["position/lat-geod-rad"] - lat0) * _M_FT - ax * ct + bz * st
        vg = math.hypot(fdm["velocities/v-north-fps"], fdm["velocities/v-east-fps"])
        return {
            "sink_rate_fps": -hdot_g,
            "horizontal_velocity_kt": vg * KT_PER_FPS,
            "downrange_ft": x_g,
            "keas": fdm["velocities/ve-kts"],
            "pitch_deg": theta * _R2D,
            "alpha_deg": fdm["aero/alpha-deg"],
        }
