"""Set-up of one twin flight: a fresh, silent JSBSim instance, perturbations and a trimmed start.

:class:`FlightSetup` builds the FDM (model, aero scales, weight, turbulence) and trims it;
:class:`Bindings` holds the JSBSim property nodes the loop reads and writes, looked up once
per flight.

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
from twin.constants import (
    FDM_DT_S,
    KT_PER_FPS,
    RHO0_SLUG_FT3,
    ModelGeometry,
    model_geometry,
)
from twin.disturbances import TURBULENCE_LEVELS, Disturbances, jsbsim_seed
from twin.flex import FlexMode
from twin.runway import Runway
from twin.slosh import Slosh
from twin.vehicle import Vehicle

__all__ = ["jsbsim_module", "Bindings", "FlightSetup"]

_FPS_PER_KT = 1.0 / KT_PER_FPS
#: Weight moved to the CG-trim point mass for a CG shift, lb (large enough that the trim mass
#: stays within ~5 ft of the CG for a 12 in shift, so the inertia barely changes).
CG_TRIM_LB = 40_000.0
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


class Bindings:
    """The JSBSim property nodes the flight loop reads and writes (one FDM, looked up once).

    Read a node with ``b.theta_rad.get_double_value()``, write one with
    ``b.elevon_cmd_deg.set_double_value(x)``: the lookup by name happens once here, not 25
    or 100 times a second (``fdm["name"]`` costs a few us, a node read ~0.2 us).  Nodes,
    not bound methods, are stored: in CPython 3.11 calling a bound method held in a slot
    (``b.get_x()``) defeats the method-call specialisation and is slower.

    Raises
    ------
    KeyError
        A property the loop needs is missing from the model.
    """

    __slots__ = (
        "h_agl_ft",
        "lat_rad",
        "lon_rad",
        "hdot_fps",
        "v_north_fps",
        "v_east_fps",
        "vt_fps",
        "keas",
        "qbar_psf",
        "gamma_rad",
        "theta_rad",
        "phi_rad",
        "alpha_deg",
        "beta_rad",
        "p_rad_s",
        "q_rad_s",
        "r_rad_s",
        "nz_g",
        "qdot_rad_s2",
        "fwz_aero_lbf",
        "fbx_aero_lbf",
        "fbx_gear_lbf",
        "fbz_gear_lbf",
        "dcl_elevon",
        "inv_mass_per_slug",
        "elevon_cmd_deg",
        "elevon_pos_deg",
        "speedbrake_cmd_deg",
        "speedbrake_pos_deg",
        "gear_cmd_norm",
        "gear_pos_norm",
        "aileron_cmd_deg",
        "rudder_cmd_deg",
        "slosh_force_lbf",
        "external_moment_lbft",
        "contact_names",
        "contact_wow",
        "i_nose",
        "i_mains",
        "i_struct",
    )

    def __init__(self, fdm: Any, geo: ModelGeometry) -> None:
        pm = fdm.get_property_manager()

        def node(name: str) -> Any:
            n = pm.get_node(name)
            if n is None:
                raise KeyError(f"no JSBSim property {name}")
            return n

        self.h_agl_ft = node("position/h-agl-ft")
        self.lat_rad = node("position/lat-geod-rad")
        self.lon_rad = node("position/long-gc-rad")
        self.hdot_fps = node("velocities/h-dot-fps")
        self.v_north_fps = node("velocities/v-north-fps")
        self.v_east_fps = node("velocities/v-east-fps")
        self.vt_fps = node("velocities/vt-fps")
        self.keas = node("velocities/ve-kts")
        self.qbar_psf = node("aero/qbar-psf")
        self.gamma_rad = node("flight-path/gamma-rad")
        self.theta_rad = node("attitude/theta-rad")
        self.phi_rad = node("attitude/phi-rad")
        self.alpha_deg = node("aero/alpha-deg")
        self.beta_rad = node("aero/beta-rad")
        self.p_rad_s = node("velocities/p-rad_sec")
        self.q_rad_s = node("velocities/q-rad_sec")
        self.r_rad_s = node("velocities/r-rad_sec")
        self.nz_g = node("accelerations/Nz")
        self.qdot_rad_s2 = node("accelerations/qdot-rad_sec2")
        self.fwz_aero_lbf = node("forces/fwz-aero-lbs")
        self.fbx_aero_lbf = node("forces/fbx-aero-lbs")
        self.fbx_gear_lbf = node("forces/fbx-gear-lbs")
        self.fbz_gear_lbf = node("forces/fbz-gear-lbs")
        self.dcl_elevon = node("aero/data/dCL_elevon")
        #: 1 / mass, 1/slug (no fuel burn: constant over the flight).
        self.inv_mass_per_slug = 1.0 / node("inertia/mass-slugs").get_double_value()
        self.elevon_cmd_deg = node("fcs/elevon-cmd-deg")
        self.elevon_pos_deg = node("fcs/elevon-pos-deg")
        self.speedbrake_cmd_deg = node("fcs/speedbrake-cmd-deg")
        self.speedbrake_pos_deg = node("fcs/speedbrake-pos-deg")
        self.gear_cmd_norm = node("gear/gear-cmd-norm")
        self.gear_pos_norm = node("gear/gear-pos-norm")
        self.aileron_cmd_deg = node("fcs/aileron-cmd-deg")
        self.rudder_cmd_deg = node("fcs/rudder-cmd-deg")
        self.slosh_force_lbf = node("external_reactions/slosh/magnitude")
        self.external_moment_lbft = node("external_reactions/flexslosh/magnitude-lbsft")
        names, types = geo.contact_names, geo.contact_types
        #: Contact names in model order, and each one's weight-on-wheels node (> 0.5 = on).
        self.contact_names = names
        self.contact_wow = [
            node(f"gear/unit[{i}]/WOW" if types[i] == "BOGEY" else f"contact/unit[{i}]/WOW")
            for i in range(len(names))
        ]
        self.i_nose = names.index("NOSE_GEAR")
        self.i_mains = [names.index("LEFT_MAIN_GEAR"), names.index("RIGHT_MAIN_GEAR")]
        self.i_struct = [i for i, t in enumerate(types) if t == "STRUCTURE"]


class FlightSetup:
    """FDM creation, perturbations and trim (the base of the flight loop)."""

    def __init__(
        self,
        reference: Any,
        vehicle: Vehicle,
        dist: Disturbances,
        log: bool,
        runway: Runway | None = None,
    ) -> None:
        self.reference = reference
        self.vehicle = vehicle
        self.dist = dist
        self.log = log
        self.runway = Runway() if runway is None else runway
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
        fdm["aero/scale/elevon"] = v.elevon
        fdm["aero/scale/speedbrake"] = v.speedbrake
        fdm["aero/scale/ground_effect"] = v.ground_effect
        self.weight_lb = self.geo.weight_lb if v.weight_lb is None else float(v.weight_lb)
        fdm["inertia/pointmass-weight-lbs[1]"] = self.weight_lb - self.geo.weight_lb
        if v.cg_dx_in != 0.0 or v.cg_dz_in != 0.0:
            self._shift_cg(fdm, v.cg_dx_in, v.cg_dz_in)
        d = self.dist
        fdm["simulation/randomseed"] = jsbsim_seed(d.seed)
        if d.delta_t_r != 0.0:
            fdm["atmosphere/delta-T"] = d.delta_t_r
        sev = TURBULENCE_LEVELS[d.turbulence]
        if sev:
            fdm["atmosphere/turb-type"] = 3
            fdm["atmosphere/turbulence/milspec/severity"] = sev
            fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = d.w20_kt * _FPS_PER_KT
        return fdm

    def _shift_cg(self, fdm: Any, dx_in: float, dz_in: float) -> None:
        """Move the CG by (dx, dz) in at the same weight: CG_TRIM_LB moves from the ballast
        (point mass 1) to the CG-trim point mass (2), displaced by (dx, dz) W / CG_TRIM_LB."""
        x0 = fdm["inertia/pointmass-location-X-inches[1]"]
        z0 = fdm["inertia/pointmass-location-Z-inches[1]"]
        fdm["inertia/pointmass-weight-lbs[1]"] = fdm["inertia/pointmass-weight-lbs[1]"] - CG_TRIM_LB
        lever = self.weight_lb / CG_TRIM_LB
        fdm["inertia/pointmass-weight-lbs[2]"] = CG_TRIM_LB
        fdm["inertia/pointmass-location-X-inches[2]"] = x0 + dx_in * lever
        fdm["inertia/pointmass-location-Z-inches[2]"] = z0 + dz_in * lever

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
