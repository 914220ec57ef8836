"""Shuttle A/L-style guidance and flight control for the twin (runs at the 25 Hz DAP rate).

Outer loop (after the Space Shuttle approach-and-landing autoland guidance, SSV
``AutolandGuidance`` ALGNCZ, its normal-acceleration command), all in g:

* steep glide (h > h_flare):   dnz = 0.024 HDOTER + 0.0048 sat(HERR, 300) + int 0.00012 sat(HERR, 50)
* flare, exponential, shallow glide (h_final_flare < h <= h_flare): the same gains plus the
  curvature feed-forward dnz_ff = V_air V_g cos^2(gamma_ref) h''(x_ahead) / g, evaluated
  ``FF_LEAD_S`` ahead to cover the lag of the load-factor loop,
* final flare (h <= h_final_flare): track hdot_ref = hdot_final - h / tau (ALIP's law) with
  dnz = K_FF (hdot_ref - hdot) + d(hdot_ref)/dt / g,

with HERR = h_ref(x) - h of the main gear (ALIP's reference point) and HDOTER = hdot_ref - hdot,
hdot_ref = V_g tan(gamma_ref(x)).  The sink-rate feedback uses the CG's hdot, not the gear's: the
main gear sits 12 ft behind/below the CG, so its hdot answers a pitch-up first by going down
(non-minimum phase), which destabilises a fast path loop.  The command is limited to ``DNZ_LIMIT_G``.

Inner loop (the DAP): total load factor n_c = cos(gamma)/cos(phi) + dnz becomes a pitch-rate
command q_c = K_N (n_c - n_z) + g dnz / V (steady pull-up rate), and the elevon a PI on the rate
error, which also finds the trim.  Loop gains scale with 1/qbar (surface effectiveness and lift
slope both grow with qbar); ``Q0_PSF`` is the design point.

Speed: the speedbrake holds the reference speed (qbar_ref) on the steep glide around ALIP's
equilibrium setting (PI, after SSV ALGSBC 65 deg + K (EAS - 300)); below h_flare it follows
ALIP's schedule, joined from the last closed-loop setting by a ramp at ALIP's rate, plus the
same PI on the KEAS error against ALIP's KEAS *at the same height* (a headwind shortens the
ground track, so by x the reference would be compared with the wrong point of the energy
plan); below ``SB_HOLD_FT`` the correction is held (the touchdown KEAS then carries the gusts of
the last seconds, which the panels cannot follow).
Gear: commanded down at h_gear.  Lateral: wings level on the centre line,
phi_c = -0.07 deg/ft (y + 5 s ydot) (SSV ALGPHIC shape), aileron PD on roll, rudder yaw damper
with sideslip feedback.  Touchdown attitude hold: in the final flare, once the main gear's time
to contact h / (-hdot) is ``T_HOLD_S``, the pitch loop holds the attitude it has (latched)
instead of the load-factor command.  After main-gear contact: pitch-attitude hold at the
touchdown attitude.  Below h_final_flare the pitch-rate command is limited so that the attitude
stays below ``THETA_MAX_DEG`` (tail-scrape protection: the body flap touches at ~15 deg).

:meth:`Tracker.update` takes one :class:`~twin.state.SensedState` per cycle and runs, in
order: the phase logic (:class:`~twin.phases.Phase`), the outer loop (:meth:`Tracker._path_dnz`),
the inner loops, pitch and lateral (:meth:`Tracker._dap`), then the speedbrake and gear.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from twin.constants import G_FPS2
from twin.guidance.reference import SampledReference
from twin.phases import Phase

if TYPE_CHECKING:
    from twin.state import SensedState

__all__ = [
    "Tracker",
    "K_HDOT",
    "K_H",
    "K_HI",
    "H_ERR_SAT_FT",
    "H_ERR_INT_SAT_FT",
    "DNZ_LIMIT_G",
    "FF_LEAD_S",
    "K_FF",
    "Q0_PSF",
    "K_N",
    "K_Q",
    "K_QI",
    "NZ_LEAD_FT",
    "K_SB",
    "K_SBI",
    "SB_MAX_DEG",
    "SB_HOLD_FT",
    "K_Y",
    "T_Y",
    "PHI_MAX_DEG",
    "K_PHI",
    "K_P",
    "K_R",
    "K_BETA",
    "K_THETA",
    "T_HOLD_S",
    "THETA_MAX_DEG",
]


# Members as module globals (``Phase.X`` is a slow class-attribute lookup in 3.11), compared by
# identity: ``phase is _FLARE`` is several times cheaper than ``==`` on an IntEnum, which the
# 3.11 interpreter does not specialise (``self.phase`` only ever holds these members).
_STEEP, _FLARE, _FINAL_FLARE, _ROLLOUT = Phase

# Outer loop (SSV ALGNCZ PMODE 2 values; g per ft/s, g per ft, g per ft s).
K_HDOT = 0.024
K_H = 0.0048
K_HI = 0.00012
H_ERR_SAT_FT = 300.0
H_ERR_INT_SAT_FT = 50.0
DNZ_LIMIT_G = 1.0
FF_LEAD_S = 0.6
# Final flare: hdot tracking, g per ft/s.
K_FF = 0.016
# Inner loop at the design dynamic pressure.
Q0_PSF = 150.0
K_N = 0.10  # rad/s per g: 0.35 limit-cycles on the elevon rate limit in full MIL-spec turbulence (docs/twin.md)
K_Q = 2.0  # deg elevon per deg/s pitch-rate error
K_QI = 1.3  # deg elevon per deg pitch-rate error integral
#: The load factor the DAP feeds back is blended to a point this far ahead of the CG:
#: n_z + l q'/g (accelerometer n_z plus gyro-derived pitch acceleration).  l ~ 40 ft is the
#: elevon's centre of percussion (cancels its direct-lift non-minimum phase); the extra lead
#: damps gust responses.
NZ_LEAD_FT = 70.0
# Speedbrake on the steep glide.
K_SB = 2.0  # deg per kt
K_SBI = 0.2  # deg per kt s
SB_MAX_DEG = 87.2
#: Below this main-gear height the speedbrake's KEAS correction on the flare is held (ft).
SB_HOLD_FT = 20.0
# Lateral.
K_Y = 0.07  # deg bank per ft
T_Y = 5.0  # s
PHI_MAX_DEG = 20.0
K_PHI = 1.0  # deg aileron per deg
K_P = 0.4  # deg aileron per deg/s
K_R = 1.0  # deg rudder per deg/s
K_BETA = 1.0  # deg rudder per deg
# Rollout and tail-scrape protection.
K_THETA = 0.8  # rad/s per rad
#: Touchdown attitude hold: in the final flare, once the main gear's time to contact h / (-hdot)
#: falls to this (s), the pitch loop holds the attitude it has (latched) instead of chasing the
#: load-factor command.  In the last second a pitch-up answers first the wrong way twice over
#: (the elevon's down-lift, and the main gear 12 ft aft of the CG swinging down), so a gust's
#: sink there is only made worse by the load-factor loop (docs/dispersions.md, "Touchdown
#: attitude hold").  0 = off.
T_HOLD_S = 0.75
THETA_MAX_DEG = 13.0  # pitch limit below h_final_flare (body flap touches at ~15 deg)

_R2D = 180.0 / math.pi
_D2R = math.pi / 180.0


class Tracker:
    """Guidance + DAP state for one flight. Call :meth:`update` every control cycle.

    The gains are module globals read at call time (tests patch them).  The steps are written
    out flat, without small helpers: they run 25 times a second.
    """

    def __init__(self, reference: Any, dt_s: float, elevon_trim_deg: float) -> None:
        il = reference.iloads
        self.ref = SampledReference(reference)
        self.dt = dt_s
        self.x_flare = float(reference.geometry.x_flare_ft)
        self.h_final_flare = float(il.h_final_flare_ft)
        self.h_gear = float(il.h_gear_ft)
        self.hdot_final = float(il.hdot_final_fps)
        self.tau_ff = float(reference.tau_final_flare_s)
        self.phase = _STEEP
        self.path_int_g = 0.0
        self.elev_int_deg = float(elevon_trim_deg)
        self.sb_int_deg = 0.0
        self.sb_offset_deg = 0.0
        self.sb_last_deg = 0.0
        # KEAS correction of the speedbrake on the flare (held below SB_HOLD_FT)
        self.sb_keas_deg = 0.0
        self.sb_int_flare_deg = 0.0
        self.sb_rate_dps = float(reference.speedbrake.rate_dps)
        self.theta_hold_rad = 0.0
        self.attitude_hold = False  # latched touchdown attitude hold (final flare)
        self.gear_cmd = 0.0
        # last outputs (logged)
        self.h_ref = 0.0
        self.hdot_ref = 0.0
        self.keas_ref = 0.0
        self.sb_ref = 0.0
        self.nz_cmd = 1.0

    def touchdown(self, theta_rad: float) -> None:
        """Switch to rollout (pitch-attitude hold at the touchdown attitude)."""
        self.phase = _ROLLOUT
        self.theta_hold_rad = theta_rad

    def update(self, s: SensedState) -> tuple[float, float, float, float, float]:
        """One control cycle.

        Parameters
        ----------
        s : SensedState
            The cycle's state: main-gear ``x_ft`` and ``h_ft``, ``hdot_fps`` (CG), speeds,
            attitude, body rates, and the sensed ``q_sensed_rad_s`` and ``nz_sensed_g`` that
            the DAP feeds back.

        Returns
        -------
        (elevon_cmd_deg, speedbrake_cmd_deg, gear_cmd_norm, aileron_cmd_deg, rudder_cmd_deg)
        """
        ref = self.ref
        x_ft = s.x_ft
        phase = self.phase
        h_ft = 0.0 if phase is _ROLLOUT else s.h_ft  # on the runway: guidance height 0
        # inline grid lookup (this runs 25 times a second: no helper calls)
        u = (x_ft - ref.x0) * ref.inv_dx
        if u <= 0.0:
            i, f = 0, 0.0
        else:
            i = int(u)
            if i >= ref.n - 1:
                i, f = ref.n - 2, 1.0
            else:
                f = u - i
        a = ref.keas[i]
        self.keas_ref = a + f * (ref.keas[i + 1] - a)
        a = ref.sb[i]
        self.sb_ref = sb_ref = a + f * (ref.sb[i + 1] - a)
        if phase is _STEEP and x_ft >= self.x_flare:
            phase = self.phase = _FLARE
            # join ALIP's schedule from where the q-bar loop left the panels (ramp at its rate)
            self.sb_offset_deg = self.sb_last_deg - sb_ref
        if phase is _FLARE and h_ft <= self.h_final_flare:
            phase = self.phase = _FINAL_FLARE
        if (
            phase is _FINAL_FLARE
            and not self.attitude_hold
            and T_HOLD_S > 0.0
            and h_ft <= -T_HOLD_S * s.hdot_fps
        ):
            self.attitude_hold = True
            self.theta_hold_rad = s.theta_rad

        dnz = self._path_dnz(phase, i, f, x_ft, h_ft, s.hdot_fps, s.vg_fps, s.vt_fps)
        qbar = s.qbar_psf
        qs = Q0_PSF / (qbar if qbar > 40.0 else 40.0)
        elevon, aileron, rudder = self._dap(phase, dnz, qs, s)

        # speedbrake: PI on KEAS on the steep glide, then ALIP's schedule + PI on KEAS by height;
        # gear at h_gear
        dt = self.dt
        if phase is _STEEP:
            verr = s.keas - self.keas_ref
            sb = sb_ref + K_SB * verr + self.sb_int_deg
            if 0.0 < sb < SB_MAX_DEG or (sb <= 0.0 and verr > 0) or (sb >= SB_MAX_DEG and verr < 0):
                self.sb_int_deg += K_SBI * verr * dt
        else:
            off = self.sb_offset_deg
            step = self.sb_rate_dps * dt
            self.sb_offset_deg = off - step if off > step else off + step if off < -step else 0.0
            sb = sb_ref + self.sb_offset_deg
            if h_ft > SB_HOLD_FT:
                verr = s.keas - ref.keas_at_height(h_ft)
                self.sb_keas_deg = K_SB * verr + self.sb_int_flare_deg
                sb_pi = sb + self.sb_keas_deg
                if (
                    0.0 < sb_pi < SB_MAX_DEG
                    or (sb_pi <= 0.0 and verr > 0)
                    or (sb_pi >= SB_MAX_DEG and verr < 0)
                ):
                    self.sb_int_flare_deg += K_SBI * verr * dt
            sb += self.sb_keas_deg
        sb = SB_MAX_DEG if sb > SB_MAX_DEG else 0.0 if sb < 0.0 else sb
        self.sb_last_deg = sb
        if h_ft <= self.h_gear:
            self.gear_cmd = 1.0
        return elevon, sb, self.gear_cmd, aileron, rudder

    def _path_dnz(
        self,
        phase: Phase,
        i: int,
        f: float,
        x_ft: float,
        h_ft: float,
        hdot_fps: float,
        vg_fps: float,
        vt_fps: float,
    ) -> float:
        """Outer loop: incremental load-factor command, g (sets ``h_ref`` and ``hdot_ref``)."""
        ref = self.ref
        if phase is _STEEP or phase is _FLARE:
            a = ref.h[i]
            h_ref = a + f * (ref.h[i + 1] - a)
            a = ref.slope[i]
            slope = a + f * (ref.slope[i + 1] - a)
            hdot_ref = vg_fps * slope
            herr = h_ref - h_ft
            hdoterr = hdot_ref - hdot_fps
            e = (
                H_ERR_SAT_FT
                if herr > H_ERR_SAT_FT
                else -H_ERR_SAT_FT
                if herr < -H_ERR_SAT_FT
                else herr
            )
            lim = H_ERR_INT_SAT_FT
            ei = lim if herr > lim else -lim if herr < -lim else herr
            self.path_int_g += K_HI * ei * self.dt
            dnz = K_HDOT * hdoterr + K_H * e + self.path_int_g
            if phase is _FLARE:
                j, g = ref.index(x_ft + vg_fps * FF_LEAD_S)
                curv = ref.lerp(ref.curv, j, g)
                cos2 = 1.0 / (1.0 + slope * slope)
                dnz += vt_fps * vg_fps * cos2 * curv / G_FPS2
        elif phase is _FINAL_FLARE:
            h_ref = max(h_ft, 0.0)
            hdot_ref = self.hdot_final - h_ref / self.tau_ff
            dnz = K_FF * (hdot_ref - hdot_fps) - hdot_fps / (self.tau_ff * G_FPS2)
            dnz += self.path_int_g
        else:
            h_ref = 0.0
            hdot_ref = 0.0
            dnz = 0.0
        self.h_ref = h_ref
        self.hdot_ref = hdot_ref
        if dnz > DNZ_LIMIT_G:
            dnz = DNZ_LIMIT_G
        elif dnz < -DNZ_LIMIT_G:
            dnz = -DNZ_LIMIT_G
        return dnz

    def _dap(
        self, phase: Phase, dnz: float, qs: float, s: SensedState
    ) -> tuple[float, float, float]:
        """Inner loops: (elevon_cmd_deg, aileron_cmd_deg, rudder_cmd_deg); sets ``nz_cmd``.

        Pitch: load factor -> pitch-rate command -> elevon PI.  Lateral: wings level on the
        centre line (bank command from y and ydot, aileron PD, rudder yaw damper + sideslip).
        """
        theta_rad = s.theta_rad
        if phase is not _ROLLOUT and not self.attitude_hold:
            cos_phi = math.cos(s.phi_rad)
            if cos_phi < 0.5:
                cos_phi = 0.5
            vt_fps = s.vt_fps
            n_c = math.cos(s.gamma_rad) / cos_phi + dnz
            self.nz_cmd = n_c
            q_c = K_N * qs * (n_c - s.nz_sensed_g) + G_FPS2 * dnz / (
                vt_fps if vt_fps > 100.0 else 100.0
            )
        else:
            self.nz_cmd = s.nz_sensed_g
            q_c = K_THETA * (self.theta_hold_rad - theta_rad)
        if phase is _FINAL_FLARE or phase is _ROLLOUT:
            q_lim = K_THETA * (THETA_MAX_DEG * _D2R - theta_rad)
            if q_c > q_lim:
                q_c = q_lim
        q_err_deg = (s.q_sensed_rad_s - q_c) * _R2D
        dt = self.dt
        ei = self.elev_int_deg + K_QI * qs * q_err_deg * dt
        ei = 20.0 if ei > 20.0 else -35.0 if ei < -35.0 else ei
        self.elev_int_deg = ei
        elevon = ei + K_Q * qs * q_err_deg

        phi_c = -K_Y * (s.y_ft + T_Y * s.ydot_fps)
        if phase is _ROLLOUT:
            phi_c = 0.0
        elif phi_c > PHI_MAX_DEG:
            phi_c = PHI_MAX_DEG
        elif phi_c < -PHI_MAX_DEG:
            phi_c = -PHI_MAX_DEG
        aileron = qs * (K_PHI * (phi_c - s.phi_rad * _R2D) - K_P * s.p_rad_s * _R2D)
        rudder = qs * (K_R * s.r_rad_s * _R2D - K_BETA * s.beta_rad * _R2D)
        return elevon, aileron, rudder
