"""The tracker: one guidance and control cycle of the twin, from the pieces that do the work.

:meth:`Tracker.update` takes one :class:`~twin.state.SensedState` per cycle and runs, in order:

1. the reference lookup at the main gear's x (:class:`~twin.guidance.reference.SampledReference`);
2. the phase logic (:class:`~twin.guidance.sequencer.PhaseSequencer`; leaving the steep glide
   joins the speedbrake to ALIP's schedule);
3. the outer loop, path -> load-factor increment (:class:`~twin.guidance.outer_loop.OuterLoop`,
   a subclass may give its own class in :attr:`Tracker.outer_loop_class`);
4. the inner loops: pitch, load factor -> elevon (:class:`~twin.guidance.inner_loop.PitchLoop`),
   and lateral (:func:`~twin.guidance.lateral.lateral_commands`), both at the gain scale
   ``Q0_PSF`` / qbar;
5. the speedbrake (:class:`~twin.guidance.speedbrake.SpeedbrakeController`) and the gear
   (:class:`~twin.guidance.gear.GearLogic`).

On the runway (after :meth:`Tracker.touchdown`) the guidance height is 0, the pitch loop holds the
touchdown attitude, then flies the pitch-rate command of
:class:`~twin.guidance.derotation.Derotation`, and the speedbrake is commanded open
(``SB_ROLLOUT_DEG``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from twin.guidance import derotation
from twin.guidance.derotation import SB_ROLLOUT_DEG, Derotation
from twin.guidance.gear import GearLogic
from twin.guidance.inner_loop import PitchLoop
from twin.guidance.lateral import lateral_commands
from twin.guidance.outer_loop import OuterLoop
from twin.guidance.reference import SampledReference
from twin.guidance.sequencer import PhaseSequencer
from twin.guidance.speedbrake import SpeedbrakeController
from twin.phases import Phase

if TYPE_CHECKING:
    from twin.state import SensedState

__all__ = ["Tracker", "Q0_PSF"]

# Members as module globals, compared by identity (see twin.guidance.sequencer: 25 Hz).
_STEEP, _FLARE, _FINAL_FLARE, _ROLLOUT = Phase

_D2R = math.pi / 180.0

#: Design dynamic pressure of the DAP gains, psf: both axes' gains scale by Q0_PSF / qbar
#: (surface effectiveness and lift slope both grow with qbar), qbar floored at 40 psf.
Q0_PSF = 150.0


class Tracker:
    """Guidance + DAP state for one flight. Call :meth:`update` every control cycle.

    Parameters
    ----------
    reference : alip.Reference
        The reference to fly (its i-loads, flare geometry, final-flare law, speedbrake rate).
    dt_s : float
        Control cycle, s.
    elevon_trim_deg : float
        Trimmed elevon at the start, deg.
    weight_lb : float, optional
        Landing weight, lb (the derotation speed; None: nominal).

    Attributes
    ----------
    ref : SampledReference
        The reference on its x grid.
    phase : Phase
        This flight's phase (after the last cycle, or ``ROLLOUT`` from :meth:`touchdown` on).
    sequencer : PhaseSequencer
    outer : OuterLoop
    pitch : PitchLoop
    speedbrake : SpeedbrakeController
    gear : GearLogic
    derotation : Derotation
        The pieces, each with its own state (the lateral loop has none).
    keas_ref, sb_ref : float
        Last cycle's reference KEAS (kt) and speedbrake schedule (deg) at x, logged.
    """

    #: The outer loop's class (a subclass may add to its command, e.g. the load-factor step of
    #: ``benchmarks/bench_tracker.py``).
    outer_loop_class: type[OuterLoop] = OuterLoop

    def __init__(
        self,
        reference: Any,
        dt_s: float,
        elevon_trim_deg: float,
        weight_lb: float | None = None,
    ) -> None:
        il = reference.iloads
        self.ref = ref = SampledReference(reference)
        self.dt = dt_s
        self.phase = _STEEP
        self.sequencer = PhaseSequencer(
            float(reference.geometry.x_flare_ft), float(il.h_final_flare_ft)
        )
        self.outer = self.outer_loop_class(
            ref, dt_s, float(il.hdot_final_fps), float(reference.tau_final_flare_s)
        )
        self.pitch = PitchLoop(dt_s, float(elevon_trim_deg))
        self.speedbrake = SpeedbrakeController(ref, dt_s, float(reference.speedbrake.rate_dps))
        self.gear = GearLogic(float(il.h_gear_ft))
        self.derotation = Derotation(dt_s, weight_lb)
        # last outputs (logged)
        self.keas_ref = 0.0
        self.sb_ref = 0.0

    # ------------------------------------------------------------------ logged outputs
    @property
    def h_ref(self) -> float:
        """Last cycle's reference height of the main gear, ft."""
        return self.outer.h_ref

    @property
    def hdot_ref(self) -> float:
        """Last cycle's reference sink rate, ft/s (up +)."""
        return self.outer.hdot_ref

    @property
    def nz_cmd(self) -> float:
        """Last cycle's total load-factor command, g."""
        return self.pitch.nz_cmd

    @property
    def gear_cmd(self) -> float:
        """The gear command, 0 (up) or 1 (down)."""
        return self.gear.cmd

    # ------------------------------------------------------------------ 25 Hz
    def touchdown(self, theta_rad: float) -> None:
        """Switch to rollout: hold the touchdown attitude ``theta_rad`` (rad), less
        :data:`~twin.guidance.derotation.WOW_HOLD_OFFSET_DEG`, until derotation."""
        self.phase = self.sequencer.touchdown(theta_rad - derotation.WOW_HOLD_OFFSET_DEG * _D2R)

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
        self.keas_ref = keas_ref = a + f * (ref.keas[i + 1] - a)
        a = ref.sb[i]
        self.sb_ref = sb_ref = a + f * (ref.sb[i + 1] - a)
        new = self.sequencer.advance(phase, x_ft, h_ft, s)
        if new is not phase:
            if phase is _STEEP:
                # join ALIP's schedule from where the q-bar loop left the panels
                self.speedbrake.join(sb_ref)
            self.phase = phase = new

        dnz = self.outer.dnz(phase, i, f, x_ft, h_ft, s.hdot_fps, s.vg_fps, s.vt_fps)
        qbar = s.qbar_psf
        qs = Q0_PSF / (qbar if qbar > 40.0 else 40.0)  # the DAP's gain scale, both axes
        seq = self.sequencer
        theta_hold = seq.theta_hold_rad
        ff = 0.0
        q_c = math.nan
        if phase is _ROLLOUT:  # the touchdown attitude, then the derotation's rate command
            rot = self.derotation
            theta_hold = rot.attitude(s.t_s, s.keas, theta_hold)
            ff = rot.elevon_feedforward(s.theta_rad)
            q_c = rot.rate_command(s.t_s, s.theta_rad)
        elevon = self.pitch.elevon(phase, seq.attitude_hold, theta_hold, dnz, qs, s, ff, q_c)
        aileron, rudder = lateral_commands(phase, qs, s)
        if phase is _ROLLOUT:  # weight on wheels: speedbrake open
            sb = SB_ROLLOUT_DEG
        else:
            self.speedbrake.observe(s.vt_fps, s.vg_fps, s.hdot_fps)
            sb = self.speedbrake.command(phase, sb_ref, keas_ref, h_ft, s.keas)
        gear = self.gear.command(h_ft, self.speedbrake.keas_deficit_kt)
        return elevon, sb, gear, aileron, rudder
