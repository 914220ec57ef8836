"""Outer loop: the path, as an incremental normal-acceleration command (g).

After the Space Shuttle approach-and-landing autoland guidance (SSV ``AutolandGuidance``
ALGNCZ, its normal-acceleration command):

* steep glide (h > h_flare):   dnz = 0.024 HDOTER + 0.0048 sat(HERR, 300) + int 0.00012 sat(HERR, 50)
* flare, exponential, shallow glide (h_final_flare < h <= h_flare): the same gains plus the
  curvature feed-forward dnz_ff = V_air V_g cos^2(gamma_ref) h''(x_ahead) / g, evaluated
  ``FF_LEAD_S`` ahead to cover the lag of the load-factor loop,
* final flare (h <= h_final_flare): track hdot_ref = hdot_final - h / tau (ALIP's law) with
  dnz = K_FF (hdot_ref - hdot) + d(hdot_ref)/dt / g,

with HERR = h_ref(x) - h of the main gear (ALIP's reference point) and HDOTER = hdot_ref - hdot,
hdot_ref = V_g tan(gamma_ref(x)).  The sink-rate feedback uses the CG's hdot, not the gear's: the
main gear sits 12 ft behind/below the CG, so its hdot answers a pitch-up first by going down
(non-minimum phase), which destabilises a fast path loop.  The command is limited to
``DNZ_LIMIT_G``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from twin.constants import G_FPS2
from twin.phases import Phase

if TYPE_CHECKING:
    from twin.guidance.reference import SampledReference

__all__ = [
    "OuterLoop",
    "K_HDOT",
    "K_H",
    "K_HI",
    "H_ERR_SAT_FT",
    "H_ERR_INT_SAT_FT",
    "DNZ_LIMIT_G",
    "FF_LEAD_S",
    "K_FF",
]

# Members as module globals, compared by identity (see twin.guidance.sequencer: 25 Hz).
_STEEP, _FLARE, _FINAL_FLARE, _ROLLOUT = Phase

# SSV ALGNCZ PMODE 2 values: g per ft/s, g per ft, g per ft s.
K_HDOT = 0.024
K_H = 0.0048
K_HI = 0.00012
H_ERR_SAT_FT = 300.0
H_ERR_INT_SAT_FT = 50.0
DNZ_LIMIT_G = 1.0
FF_LEAD_S = 0.6
# Final flare: hdot tracking, g per ft/s.
K_FF = 0.016


class OuterLoop:
    """Path tracking of one flight: the incremental load-factor command, g.

    Parameters
    ----------
    ref : SampledReference
        The reference on its x grid.
    dt_s : float
        Control cycle, s.
    hdot_final_fps : float
        ALIP's final-flare sink rate at touchdown, ft/s (up +).
    tau_final_flare_s : float
        ALIP's final-flare time constant, s.

    Attributes
    ----------
    path_int_g : float
        Integral of the height error, g (carried from the glides into the final flare).
    h_ref, hdot_ref : float
        Last cycle's reference height (ft) and sink rate (ft/s, up +), logged.
    """

    def __init__(
        self,
        ref: SampledReference,
        dt_s: float,
        hdot_final_fps: float,
        tau_final_flare_s: float,
    ) -> None:
        self.ref = ref
        self.dt = dt_s
        self.hdot_final = hdot_final_fps
        self.tau_ff = tau_final_flare_s
        self.path_int_g = 0.0
        self.h_ref = 0.0
        self.hdot_ref = 0.0

    def dnz(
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
        """The cycle's load-factor increment, g, within +-``DNZ_LIMIT_G``.

        Parameters
        ----------
        phase : Phase
            This cycle's phase (rollout: 0).
        i, f : int, float
            ``x_ft``'s grid index and fraction (:meth:`SampledReference.index`).
        x_ft, h_ft : float
            Main-gear runway x and guidance height, ft.
        hdot_fps : float
            CG sink rate, ft/s (up +).
        vg_fps, vt_fps : float
            Horizontal ground speed and true airspeed, ft/s.

        Returns
        -------
        float
            dnz, g.  Sets :attr:`h_ref` and :attr:`hdot_ref`.
        """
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
                # curvature FF_LEAD_S ahead: ref.index + ref.lerp written out (25 Hz)
                u = (x_ft + vg_fps * FF_LEAD_S - ref.x0) * ref.inv_dx
                if u <= 0.0:
                    j, g = 0, 0.0
                else:
                    j = int(u)
                    if j >= ref.n - 1:
                        j, g = ref.n - 2, 1.0
                    else:
                        g = u - j
                a = ref.curv[j]
                curv = a + g * (ref.curv[j + 1] - a)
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
