"""Shuttle A/L-style guidance and flight control for the twin (runs at the 25 Hz DAP rate).

:class:`Tracker` (``tracker.py``) is the one object the flight loop talks to; it takes one
:class:`~twin.state.SensedState` per cycle and returns the elevon, speedbrake, gear, aileron
and rudder commands, from one piece per concept, each with its own state and gains:

* ``reference.py``: :class:`SampledReference`, ALIP's reference on a 2 ft x grid;
* ``sequencer.py``: :class:`~twin.guidance.sequencer.PhaseSequencer`, the phase transitions
  and the touchdown attitude-hold latch;
* ``outer_loop.py``: :class:`~twin.guidance.outer_loop.OuterLoop`, path -> load-factor
  increment (SSV ALGNCZ);
* ``inner_loop.py``: :class:`~twin.guidance.inner_loop.PitchLoop`, load factor -> pitch rate
  -> elevon, attitude hold, tail-scrape limit;
* ``lateral.py``: :func:`~twin.guidance.lateral.lateral_commands`, wings level on the centre
  line;
* ``speedbrake.py``: :class:`~twin.guidance.speedbrake.SpeedbrakeController`, KEAS against
  ALIP's energy plan;
* ``gear.py``: :class:`~twin.guidance.gear.GearLogic`, gear down at h_gear.

The gains and limits are module globals of the module that uses them, read at call time: set
them there (``twin.guidance.inner_loop.K_N = 0.35``, or ``monkeypatch.setattr(inner_loop,
"K_N", ...)``).
"""

from __future__ import annotations

from twin.guidance.reference import SampledReference
from twin.guidance.tracker import Tracker
from twin.phases import PHASES, Phase

__all__ = ["PHASES", "Phase", "SampledReference", "Tracker"]
