"""Phase sequencer: when the guidance passes from one :class:`~twin.phases.Phase` to the next.

* steep glide -> flare once the main gear passes ALIP's flare point, x >= x_flare;
* flare -> final flare once the main-gear height is h_final_flare or lower;
* final flare: the touchdown attitude hold latches once the main gear's time to contact
  h / (-hdot) falls to ``T_HOLD_S`` (the pitch loop then holds the attitude it has);
* rollout at main-gear contact (:meth:`PhaseSequencer.touchdown`, called by the flight loop).

Phases only ever move forward, and one cycle can pass steep -> flare -> final flare.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from twin.phases import Phase

if TYPE_CHECKING:
    from twin.state import SensedState

__all__ = ["PhaseSequencer", "T_HOLD_S"]

# Members as module globals, compared by identity (``Phase.X`` is a slow class-attribute lookup
# in 3.11, and ``is`` is several times cheaper than ``==`` on an IntEnum).
_STEEP, _FLARE, _FINAL_FLARE, _ROLLOUT = Phase

#: Touchdown attitude hold: in the final flare, once the main gear's time to contact h / (-hdot)
#: falls to this (s), the pitch loop holds the attitude it has (latched) instead of chasing the
#: load-factor command.  In the last second a pitch-up answers first the wrong way twice over
#: (the elevon's down-lift, and the main gear 12 ft aft of the CG swinging down), so a gust's
#: sink there is only made worse by the load-factor loop (docs/dispersions.md, "Touchdown
#: attitude hold").  0 = off.
T_HOLD_S = 0.75


class PhaseSequencer:
    """The phase transitions and the touchdown attitude-hold latch of one flight.

    The phase itself is the caller's (:attr:`Tracker.phase <twin.guidance.Tracker.phase>`):
    :meth:`advance` takes it and returns the next one.

    Parameters
    ----------
    x_flare_ft : float
        ALIP's flare point, main-gear runway x, ft.
    h_final_flare_ft : float
        Main-gear height of the final flare, ft.

    Attributes
    ----------
    attitude_hold : bool
        The touchdown attitude hold has latched (final flare; stays on).
    theta_hold_rad : float
        The pitch attitude to hold, rad: the one at the latch, then the touchdown attitude.
    """

    def __init__(self, x_flare_ft: float, h_final_flare_ft: float) -> None:
        self.x_flare = x_flare_ft
        self.h_final_flare = h_final_flare_ft
        self.attitude_hold = False
        self.theta_hold_rad = 0.0

    def advance(self, phase: Phase, x_ft: float, h_ft: float, s: SensedState) -> Phase:
        """The phase of this cycle, from last cycle's ``phase``; latches the attitude hold.

        Parameters
        ----------
        phase : Phase
            The phase so far.
        x_ft, h_ft : float
            Main-gear runway x and guidance height (0 on the runway), ft.
        s : SensedState
            The cycle's state: ``hdot_fps`` (CG sink rate, ft/s, up +) for the time to
            contact and ``theta_rad`` (pitch, rad) for the attitude to hold.

        Returns
        -------
        Phase
            ``phase`` or a later one.
        """
        if phase is _STEEP and x_ft >= self.x_flare:
            phase = _FLARE
        if phase is _FLARE and h_ft <= self.h_final_flare:
            phase = _FINAL_FLARE
        if (
            phase is _FINAL_FLARE
            and not self.attitude_hold
            and T_HOLD_S > 0.0
            and h_ft <= -T_HOLD_S * s.hdot_fps
        ):
            self.attitude_hold = True
            self.theta_hold_rad = s.theta_rad
        return phase

    def touchdown(self, theta_rad: float) -> Phase:
        """Main-gear contact at pitch ``theta_rad`` (rad): hold it; returns ``Phase.ROLLOUT``."""
        self.theta_hold_rad = theta_rad
        return _ROLLOUT
