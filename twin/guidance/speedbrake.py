"""Speedbrake controller: the speed (KEAS) against ALIP's energy plan.

* Steep glide: the speedbrake holds the reference speed (qbar_ref) around ALIP's equilibrium
  setting, a PI on the KEAS error (after SSV ALGSBC 65 deg + K (EAS - 300)).
* From the flare on it follows ALIP's schedule, joined from the last closed-loop setting by a
  ramp at ALIP's rate (:meth:`SpeedbrakeController.join`), plus the same PI on the KEAS error
  against ALIP's KEAS *at the same height* (a headwind shortens the ground track, so by x the
  reference would be compared with the wrong point of the energy plan); below ``SB_HOLD_FT``
  the correction is held (the touchdown KEAS then carries the gusts of the last seconds, which
  the panels cannot follow).

Both integrators stop while the command is on a stop and the error pushes it further.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from twin.phases import Phase

if TYPE_CHECKING:
    from twin.guidance.reference import SampledReference

__all__ = ["SpeedbrakeController", "K_SB", "K_SBI", "SB_MAX_DEG", "SB_HOLD_FT"]

_STEEP = Phase.STEEP  # compared by identity (see twin.guidance.sequencer: 25 Hz)

K_SB = 2.0  # deg per kt
K_SBI = 0.2  # deg per kt s
SB_MAX_DEG = 87.2
#: Below this main-gear height the speedbrake's KEAS correction on the flare is held (ft).
SB_HOLD_FT = 20.0


class SpeedbrakeController:
    """The speedbrake of one flight.

    Parameters
    ----------
    ref : SampledReference
        The reference (its KEAS by height, :meth:`SampledReference.keas_at_height`).
    dt_s : float
        Control cycle, s.
    rate_dps : float
        ALIP's speedbrake rate, deg/s (the join ramp's).

    Attributes
    ----------
    glide_int_deg : float
        Steep-glide PI integral, deg.
    offset_deg : float
        What is left of the join ramp: command minus ALIP's schedule (before the KEAS
        correction), deg.
    keas_trim_deg : float
        The KEAS correction on the flare, deg (held below ``SB_HOLD_FT``).
    flare_int_deg : float
        Its PI integral, deg.
    last_deg : float
        Last cycle's command, deg (0 .. ``SB_MAX_DEG``).
    """

    def __init__(self, ref: SampledReference, dt_s: float, rate_dps: float) -> None:
        self.ref = ref
        self.dt = dt_s
        self.rate_dps = rate_dps
        self.glide_int_deg = 0.0
        self.offset_deg = 0.0
        self.keas_trim_deg = 0.0
        self.flare_int_deg = 0.0
        self.last_deg = 0.0

    def join(self, sb_ref_deg: float) -> None:
        """Leave the steep glide: ramp from the last command to ALIP's ``sb_ref_deg`` (deg)."""
        self.offset_deg = self.last_deg - sb_ref_deg

    def command(
        self, phase: Phase, sb_ref_deg: float, keas_ref: float, h_ft: float, keas: float
    ) -> float:
        """The cycle's speedbrake command, deg (0 .. ``SB_MAX_DEG``).

        Parameters
        ----------
        phase : Phase
            This cycle's phase (steep glide: the qbar PI; later: schedule + KEAS by height).
        sb_ref_deg : float
            ALIP's speedbrake at this x, deg.
        keas_ref : float
            ALIP's KEAS at this x, kt (the steep glide's reference).
        h_ft : float
            Guidance height of the main gear, ft.
        keas : float
            Equivalent airspeed, kt.
        """
        dt = self.dt
        if phase is _STEEP:
            verr = keas - keas_ref
            sb = sb_ref_deg + K_SB * verr + self.glide_int_deg
            if 0.0 < sb < SB_MAX_DEG or (sb <= 0.0 and verr > 0) or (sb >= SB_MAX_DEG and verr < 0):
                self.glide_int_deg += K_SBI * verr * dt
        else:
            off = self.offset_deg
            step = self.rate_dps * dt
            self.offset_deg = off - step if off > step else off + step if off < -step else 0.0
            sb = sb_ref_deg + self.offset_deg
            if h_ft > SB_HOLD_FT:
                # ALIP's KEAS at this height: ref.keas_at_height written out (25 Hz)
                ref = self.ref
                tab = ref.keas_at_h
                if h_ft <= 0.0:
                    keas_h = tab[0]
                elif h_ft >= ref.h_keas_top:
                    keas_h = tab[-1]
                else:
                    j = int(h_ft)
                    a = tab[j]
                    keas_h = a + (h_ft - j) * (tab[j + 1] - a)
                verr = keas - keas_h
                self.keas_trim_deg = K_SB * verr + self.flare_int_deg
                sb_pi = sb + self.keas_trim_deg
                if (
                    0.0 < sb_pi < SB_MAX_DEG
                    or (sb_pi <= 0.0 and verr > 0)
                    or (sb_pi >= SB_MAX_DEG and verr < 0)
                ):
                    self.flare_int_deg += K_SBI * verr * dt
            sb += self.keas_trim_deg
        sb = SB_MAX_DEG if sb > SB_MAX_DEG else 0.0 if sb < 0.0 else sb
        self.last_deg = sb
        return sb
