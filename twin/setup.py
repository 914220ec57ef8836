"""Set-up of one twin flight: a fresh, silent JSBSim instance, perturbations and a trimmed start.

The vehicle starts on the steep glide at the reference's start point (main gear at h_start) at
qbar_ref, with angle of attack and elevon trimmed (lift = W cos(gamma), Cm = 0 about the CG).  The
FCS is disabled while trimming and surface positions are written directly, so the actuators,
which have never run, start at their trim command on the first enabled ``run_ic`` (no rate-limit
transient).  Flex and slosh start at their equilibria under the trimmed loads.
"""

from __future__ import annotations

import math
import os
from typing import Any

import aircraft
from twin.constants import FDM_DT_S, KT_PER_FPS, RHO0_SLUG_FT3, model_geometry
from twin.disturbances import TURBULENCE_LEVELS, TURBULENCE_WIND_20FT_KT, Disturbances
from twin.flex import FlexMode
from twin.slosh import Slosh
from twin.vehicle import Vehicle

__all__ = ["jsbsim_module", "FlightSetup"]

_FPS_PER_KT = 1.0 / KT_PER_FPS
_silenced: set[int] = set()


def jsbsim_module() -> Any:
    """Import JSBSim silently (banner and messages off, per process and thread)."""
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    import threading

    import jsbsim

    tid = threading.get_ident()
    if tid not in _silenced:

        class _Quiet(jsbsim.FGLogger):
            def set_level(self, level: Any) -> None:
                pass

            def file_location(self, filename: str, line: int) -> None:
                pass

            def message(self, message: str) -> None:
                pass

            def format(self, fmt: Any) -> None:
                pass

            def flush(self) -> None:
                pass

        jsbsim.set_logger(_Quiet())
        _silenced.add(tid)
    return jsbsim


class FlightSetup:
    """FDM creation, perturbations and trim (the base of the flight loop)."""

    def __init__(self, reference: Any, vehicle: Vehicle, dist: Disturbances, log: bool) -> None:
        self.reference = reference
        self.vehicle = vehicle
        self.dist = dist
        self.log = log
        self.geo = model_geometry(vehicle.model)

    def _init_fdm(self) -> Any:
        jsbsim = jsbsim_module()
        fdm = jsbsim.FGFDMExec(str(aircraft.root()))
        fdm.set_debug_level(0)
        if not fdm.load_model(self.vehicle.model):
            raise RuntimeError(f"JSBSim could not load model {self.vehicle.model!r}")
        fdm.set_dt(FDM_DT_S)
        v = self.vehicle
        fdm["aero/scale/drag"] = v.drag
        fdm["aero/scale/lift"] = v.lift
        fdm["aero/scale/pitch_moment"] = v.pitch_moment
        self.weight_lb = self.geo.weight_lb if v.weight_lb is None else float(v.weight_lb)
        fdm["inertia/pointmass-weight-lbs[1]"] = self.weight_lb - self.geo.weight_lb
        d = self.dist
        fdm["simulation/randomseed"] = d.seed
        sev = TURBULENCE_LEVELS[d.turbulence]
        if sev:
            fdm["atmosphere/turb-type"] = 3
            fdm["atmosphere/turbulence/milspec/severity"] = sev
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = (
                TURBULENCE_WIND_20FT_KT[d.turbulence] * _FPS_PER_KT
            )
        return fdm

    def _trim(self, fdm: Any, flex: FlexMode | None, slosh: Slosh | None) -> tuple[float, float]:
        """Initial state on the steep glide at qbar_ref, alpha and elevon trimmed (Cm = 0)."""
        ref = self.reference
        gamma_deg = float(ref.flight_path_deg(ref.x_start_ft)[0])
        qbar = float(ref.qbar_ref_psf)
        ve_kt = math.sqrt(2.0 * qbar / RHO0_SLUG_FT3) * KT_PER_FPS
        sb0 = float(ref.speedbrake_deg(ref.x_start_ft)[0])
        s, c = self.geo.wing_area_ft2, self.geo.chord_ft
        ax, bz = self.geo.main_gear_offset_ft()
        lift_req = self.weight_lb * math.cos(math.radians(gamma_deg))
        alpha, de = 6.0, 3.0
        # The FCS stays off while trimming (surface positions written directly): actuators that
        # never ran start at their command on the first enabled run_ic (no rate-limit transient).
        fdm["simulation/models/FGFCS/enabled"] = 0
        for _ in range(6):
            theta = math.radians(gamma_deg + alpha)
            fdm["ic/h-agl-ft"] = ref.h_start_ft + bz * math.cos(theta) + ax * math.sin(theta)
            fdm["ic/terrain-elevation-ft"] = 0.0
            fdm["ic/lat-geod-deg"] = 0.0
            fdm["ic/long-gc-deg"] = 0.0
            fdm["ic/psi-true-deg"] = 0.0
            fdm["ic/ve-kts"] = ve_kt
            fdm["ic/gamma-deg"] = gamma_deg
            fdm["ic/alpha-deg"] = alpha
            fdm["ic/beta-deg"] = 0.0
            fdm["ic/q-rad_sec"] = 0.0
            fdm["fcs/elevon-pos-deg"] = de
            fdm["fcs/speedbrake-pos-deg"] = sb0
            fdm["fcs/bodyflap-pos-deg"] = 0.0
            fdm["gear/gear-pos-norm"] = 0.0
            fdm.run_ic()
            self._settle_modes(fdm, flex, slosh)
            lift = fdm["forces/fwz-aero-lbs"]
            m_cg = fdm["moments/m-aero-lbsft"] + fdm["moments/m-external-lbsft"]
            qbar_now = fdm["aero/qbar-psf"]
            alpha += (lift_req - lift) / (qbar_now * s * 0.046 * self.vehicle.lift)
            de += m_cg / (qbar_now * s * c * 0.009 * self.vehicle.pitch_moment)
            alpha = min(max(alpha, -4.0), 20.0)
            de = min(max(de, -30.0), 18.0)
        fdm["fcs/elevon-cmd-deg"] = de
        fdm["fcs/speedbrake-cmd-deg"] = sb0
        fdm["fcs/bodyflap-cmd-deg"] = 0.0
        fdm["gear/gear-cmd-norm"] = 0.0
        fdm["simulation/models/FGFCS/enabled"] = 1
        theta = math.radians(gamma_deg + alpha)
        fdm["ic/h-agl-ft"] = ref.h_start_ft + bz * math.cos(theta) + ax * math.sin(theta)
        fdm["ic/alpha-deg"] = alpha
        fdm["ic/gamma-deg"] = gamma_deg
        fdm.run_ic()
        self._settle_modes(fdm, flex, slosh)
        theta = math.radians(gamma_deg + alpha)
        self.x_cg0 = ref.x_start_ft + ax * math.cos(theta) - bz * math.sin(theta)
        return alpha, de

    def _settle_modes(self, fdm: Any, flex: FlexMode | None, slosh: Slosh | None) -> None:
        mass = fdm["inertia/mass-slugs"]
        m_ext = 0.0
        if slosh is not None:
            fx = (fdm["forces/fbx-aero-lbs"] + fdm["forces/fbx-gear-lbs"]) / mass
            slosh.settle(fx, fdm["accelerations/Nz"])
            fdm["external_reactions/slosh/magnitude"] = 0.0
            m_ext += slosh.moment_lbft()
        if flex is not None:
            qs = fdm["aero/qbar-psf"] * self.geo.wing_area_ft2 * self.vehicle.lift
            q_mod = flex.modal_force(
                fdm["forces/fwz-aero-lbs"],
                qs * fdm["aero/data/dCL_elevon"],
                -fdm["forces/fbz-gear-lbs"],
            )
            flex.settle(q_mod)
            m_ext += flex.moment_lbft(
                fdm["aero/qbar-psf"], self.geo.wing_area_ft2, self.geo.chord_ft
            )
        fdm["external_reactions/flexslosh/magnitude-lbsft"] = m_ext

    # ------------------------------------------------------------------ main loop
