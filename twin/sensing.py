"""The twin's sensors: the JSBSim state into the sensed-state record, flex and slosh stepped.

:class:`Sensors` reads the JSBSim state into a :class:`~twin.state.SensedState` (true values, the height,
x and sink rate referred to the main gear, ALIP's reference point), then steps the structural
modes (flex, slosh) and forms the two signals they corrupt: the gyro pitch rate and the blended
load factor, each through a bending notch filter.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from twin.constants import G_FPS2, ModelGeometry
from twin.flex import FlexMode, NotchFilter
from twin.guidance import inner_loop
from twin.slosh import Slosh
from twin.state import SensedState

if TYPE_CHECKING:
    from twin.setup import Bindings

__all__ = ["Sensors"]

#: WGS-84 radii of curvature at the equator, ft: meridional M (runway x from latitude) and
#: prime-vertical N (cross-track y from longitude).
M_FT = 6335439.327 / 0.3048
N_FT = 6378137.0 / 0.3048

_sin = math.sin
_cos = math.cos
_hypot = math.hypot


class Sensors:
    """Reads the FDM into a :class:`SensedState` and steps flex and slosh (one flight).

    Parameters
    ----------
    b : Bindings
        Property-node accessors of the flight's FDM (read at construction: the start latitude
        and longitude, the load factor that initialises the notch filter).
    geo : ModelGeometry
        Main-gear offset, wing area and chord of the model.
    x_cg0_ft : float
        Runway x of the CG at the start, ft.
    flex, slosh : FlexMode, Slosh or None
        Structural modes (None = off); both start settled by the trim.
    notch_hz : float
        Centre frequency of the bending notch filters, Hz.
    lift_scale : float
        The vehicle's lift scale (the elevon lift increment that loads the bending mode).
    dt_s : float
        Control cycle, s.
    """

    def __init__(
        self,
        b: Bindings,
        geo: ModelGeometry,
        x_cg0_ft: float,
        flex: FlexMode | None,
        slosh: Slosh | None,
        notch_hz: float,
        lift_scale: float,
        dt_s: float,
    ) -> None:
        self.b = b
        self.ax, self.bz = geo.main_gear_offset_ft()
        self.s_ref, self.c_ref = geo.wing_area_ft2, geo.chord_ft
        self.x_cg0 = x_cg0_ft
        self.flex = flex
        self.slosh = slosh
        self.lift_scale = lift_scale
        self.dt = dt_s
        self.nz_lead_ft = inner_loop.NZ_LEAD_FT
        self.notch_q = NotchFilter(notch_hz, dt_s)
        self.notch_nz = NotchFilter(notch_hz, dt_s)
        self.notch_q.reset(0.0)
        self.notch_nz.reset(b.nz_g.get_double_value())
        self.lat0 = b.lat_rad.get_double_value()
        self.lon0 = b.lon_rad.get_double_value()

    def read(self, s: SensedState, t_s: float, h_cg_ft: float) -> None:
        """Fill ``s`` with the true state now (main-gear point from the CG and the attitude).

        ``h_cg_ft`` is the CG height the loop has just read from ``b.h_agl_ft`` (passed in:
        h-agl-ft is the one expensive property, a terrain query of ~0.25 us).
        """
        b = self.b
        ax, bz = self.ax, self.bz
        s.t_s = t_s
        s.h_cg_ft = h_cg = h_cg_ft
        s.theta_rad = theta = b.theta_rad.get_double_value()
        st, ct = _sin(theta), _cos(theta)
        s.q_rad_s = q = b.q_rad_s.get_double_value()
        s.h_ft = h_cg - bz * ct - ax * st
        s.x_ft = self.x_cg0 + (b.lat_rad.get_double_value() - self.lat0) * M_FT - ax * ct + bz * st
        s.y_ft = (b.lon_rad.get_double_value() - self.lon0) * N_FT
        s.hdot_fps = hdot = b.hdot_fps.get_double_value()
        s.hdot_gear_fps = hdot + (bz * st - ax * ct) * q
        vn = b.v_north_fps.get_double_value()
        s.ydot_fps = ve = b.v_east_fps.get_double_value()
        s.vg_fps = _hypot(vn, ve)
        s.vt_fps = b.vt_fps.get_double_value()
        s.keas = b.keas.get_double_value()
        s.qbar_psf = b.qbar_psf.get_double_value()
        s.nz_g = b.nz_g.get_double_value()
        s.phi_rad = b.phi_rad.get_double_value()
        s.alpha_deg = b.alpha_deg.get_double_value()
        s.gamma_rad = b.gamma_rad.get_double_value()
        s.beta_rad = b.beta_rad.get_double_value()
        s.p_rad_s = b.p_rad_s.get_double_value()
        s.r_rad_s = b.r_rad_s.get_double_value()

    def step_modes(self, s: SensedState, f_gear_lbf: float) -> None:
        """Advance flex and slosh one cycle, apply their loads, set the sensed q and n_z in ``s``.

        ``f_gear_lbf`` is the body-z gear force the loop has just read from ``b.fbz_gear_lbf``
        (passed in, not read again).

        Flex and slosh reactions go to the FDM as external force and moment for the next FDM
        steps; the bending adds to the gyro rate and to the accelerometer, and the notch
        filters take it out again (with their phase lag).
        """
        b = self.b
        q_meas = s.q_rad_s
        nz = s.nz_g
        # load factor blended inner_loop.NZ_LEAD_FT ahead of the CG: removes the elevon's
        # direct-lift non-minimum phase; flex adds the accelerometer error
        nz_meas = nz + self.nz_lead_ft * b.qdot_rad_s2.get_double_value() / G_FPS2
        m_ext = 0.0
        flex = self.flex
        if flex is not None:
            qbar = s.qbar_psf
            q_err, nz_err, m_flex = flex.advance(
                b.fwz_aero_lbf.get_double_value(),
                qbar * self.s_ref * self.lift_scale * b.dcl_elevon.get_double_value(),
                -f_gear_lbf,
                self.dt,
                qbar,
                self.s_ref,
                self.c_ref,
            )
            q_meas = self.notch_q.step(q_meas + q_err)
            nz_meas = self.notch_nz.step(nz_meas + nz_err)
            m_ext += m_flex
        slosh = self.slosh
        if slosh is not None:
            fx = (
                b.fbx_aero_lbf.get_double_value() + b.fbx_gear_lbf.get_double_value()
            ) * b.inv_mass_per_slug
            f_slosh, m_slosh = slosh.step(fx, nz, self.dt)
            b.slosh_force_lbf.set_double_value(f_slosh)
            m_ext += m_slosh
        b.external_moment_lbft.set_double_value(m_ext)
        s.q_sensed_rad_s = q_meas
        s.nz_sensed_g = nz_meas
