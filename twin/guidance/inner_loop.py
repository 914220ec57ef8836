"""Inner loop (the DAP's pitch axis): load-factor command -> pitch-rate command -> elevon.

The total load factor n_c = cos(gamma)/cos(phi) + dnz becomes a pitch-rate command
q_c = K_N (n_c - n_z) + g dnz / V (steady pull-up rate), and the elevon a PI on the rate error,
which also finds the trim.  The gains scale with Q0 / qbar (the ``qs`` the tracker passes in,
:data:`twin.guidance.tracker.Q0_PSF`: surface effectiveness and lift slope both grow with qbar).

Attitude hold instead of the load-factor command: from the touchdown attitude hold's latch in
the final flare (:mod:`twin.guidance.sequencer`) and after main-gear contact, q_c =
K_THETA (theta_hold - theta).  In the final flare and the rollout the pitch-rate command is
limited so that the attitude stays below ``THETA_MAX_DEG`` (tail-scrape protection: the body
flap touches at ~15 deg).  During the derotation the pitch-rate command is the derotation's own
(:meth:`twin.guidance.derotation.Derotation.rate_command`), not the attitude hold's.

While derotating (a rate command given) the rate PI uses ``K_Q_RUNWAY`` and ``K_QI_RUNWAY``: with
the mains on the ground the vehicle pivots about them (no heave, no short-period mode), and the
derotation needs the elevon to move about 25 deg trailing edge up in 6 s against the growing
main-gear reaction, which the airborne integral gain lets the rate fall behind.  The hold
before it keeps the airborne gains: right after contact the lift still carries the weight.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from twin.constants import G_FPS2
from twin.phases import Phase

if TYPE_CHECKING:
    from twin.state import SensedState

__all__ = [
    "PitchLoop",
    "K_N",
    "K_Q",
    "K_QI",
    "K_Q_RUNWAY",
    "K_QI_RUNWAY",
    "NZ_LEAD_FT",
    "K_THETA",
    "THETA_MAX_DEG",
]

# Members as module globals, compared by identity (see twin.guidance.sequencer: 25 Hz).
_STEEP, _FLARE, _FINAL_FLARE, _ROLLOUT = Phase

K_N = 0.10  # rad/s per g: 0.35 limit-cycles on the elevon rate limit in full MIL-spec turbulence (docs/twin.md)
K_Q = 2.0  # deg elevon per deg/s pitch-rate error
K_QI = 1.3  # deg elevon per deg pitch-rate error integral
#: Rate PI gains while derotating, same units as K_Q / K_QI.  Measured on the 200 default days
#: (nominal i-loads, moderate turbulence, seed 0; docs/twin.md): K_QI 3 against 6 (with K_Q 3)
#: left 139 against 150 days over 2 deg/s, 11 against 13 bounces; K_QI 6 on the whole runway
#: (the hold too) bounced a heavy day (index 39, 228 klb) 13 ft; K_QI 10-15 did not lower the
#: worst days (their elevon saturates at -35 deg near nose contact) and K_Q 4 bounced one.
K_Q_RUNWAY = 2.0
K_QI_RUNWAY = 3.0
#: The load factor the DAP feeds back is blended to a point this far ahead of the CG:
#: n_z + l q'/g (accelerometer n_z plus gyro-derived pitch acceleration).  l ~ 40 ft is the
#: elevon's centre of percussion (cancels its direct-lift non-minimum phase); the extra lead
#: damps gust responses.  (Read by :mod:`twin.sensing`, which forms that load factor.)
NZ_LEAD_FT = 70.0
# Attitude hold (touchdown hold, rollout) and tail-scrape protection.
K_THETA = 0.8  # rad/s per rad
THETA_MAX_DEG = 13.0  # pitch limit below h_final_flare (body flap touches at ~15 deg)

_R2D = 180.0 / math.pi
_D2R = math.pi / 180.0


class PitchLoop:
    """The pitch axis of one flight: elevon PI on the pitch-rate error.

    Parameters
    ----------
    dt_s : float
        Control cycle, s.
    elevon_trim_deg : float
        Trimmed elevon at the start, deg (the PI integrator's initial value).

    Attributes
    ----------
    elev_int_deg : float
        The integrator, deg elevon (limited to -35 .. 20 deg).
    nz_cmd : float
        Last cycle's total load-factor command, g (the sensed n_z while holding attitude),
        logged.
    """

    def __init__(self, dt_s: float, elevon_trim_deg: float) -> None:
        self.dt = dt_s
        self.elev_int_deg = elevon_trim_deg
        self.nz_cmd = 1.0

    def elevon(
        self,
        phase: Phase,
        attitude_hold: bool,
        theta_hold_rad: float,
        dnz: float,
        qs: float,
        s: SensedState,
        elevon_ff_deg: float = 0.0,
        q_cmd_rad_s: float = math.nan,
    ) -> float:
        """The cycle's elevon command, deg (trailing edge down +).

        Parameters
        ----------
        phase : Phase
            This cycle's phase.
        attitude_hold : bool
            The touchdown attitude hold has latched (the rollout holds attitude anyway).
        theta_hold_rad : float
            The attitude to hold, rad.
        dnz : float
            Outer-loop load-factor increment, g.
        qs : float
            The DAP's gain scale Q0 / qbar this cycle.
        s : SensedState
            ``theta_rad``, ``phi_rad``, ``gamma_rad`` (rad), ``vt_fps`` (ft/s) and the fed-back
            ``q_sensed_rad_s`` (rad/s) and ``nz_sensed_g`` (g).
        elevon_ff_deg : float
            Elevon feed-forward added to the PI's output, deg (the derotation's, on the runway).
        q_cmd_rad_s : float
            Pitch-rate command that replaces the attitude hold's, rad/s (the derotation's;
            NaN: none).

        Returns
        -------
        float
            Elevon command, deg.  Sets :attr:`nz_cmd`.
        """
        theta_rad = s.theta_rad
        if phase is not _ROLLOUT and not attitude_hold:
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
            if q_cmd_rad_s == q_cmd_rad_s:  # the derotation's rate command (not NaN)
                q_c = q_cmd_rad_s
            else:
                q_c = K_THETA * (theta_hold_rad - theta_rad)
        if phase is _FINAL_FLARE or phase is _ROLLOUT:
            q_lim = K_THETA * (THETA_MAX_DEG * _D2R - theta_rad)
            if q_c > q_lim:
                q_c = q_lim
        q_err_deg = (s.q_sensed_rad_s - q_c) * _R2D
        if q_cmd_rad_s == q_cmd_rad_s:  # derotating
            k_q, k_qi = K_Q_RUNWAY, K_QI_RUNWAY
        else:
            k_q, k_qi = K_Q, K_QI
        ei = self.elev_int_deg + k_qi * qs * q_err_deg * self.dt
        ei = 20.0 if ei > 20.0 else -35.0 if ei < -35.0 else ei
        self.elev_int_deg = ei
        return ei + k_q * qs * q_err_deg + elevon_ff_deg
