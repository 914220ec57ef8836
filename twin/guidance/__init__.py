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

The gains and limits are module globals of the module that uses them, read at call time. They
can also be read and set here: ``twin.guidance.K_N = 0.35`` or ``monkeypatch.setattr(guidance,
"K_N", ...)`` sets the owning module's global (each name is a property of this package's
module class, so there is one value, not a stale copy).
"""

from __future__ import annotations

import sys as _sys
import types as _types

from twin.guidance import inner_loop, lateral, outer_loop, sequencer, speedbrake, tracker
from twin.guidance.reference import SampledReference
from twin.guidance.tracker import Tracker
from twin.phases import PHASES, Phase

__all__ = ["Phase", "PHASES", "SampledReference", "Tracker"]

#: The module that owns each tunable name (the upper-case names of its ``__all__``).
_OWNER: dict[str, _types.ModuleType] = {
    name: module
    for module in (sequencer, outer_loop, inner_loop, lateral, speedbrake, tracker)
    for name in module.__all__
    if name.isupper()
}
__all__ += sorted(_OWNER)


def _forwarded(name: str, owner: _types.ModuleType) -> property:
    """A property reading and setting ``owner.<name>``."""

    def get(_self: _types.ModuleType) -> object:
        return getattr(owner, name)

    def set_(_self: _types.ModuleType, value: object) -> None:
        setattr(owner, name, value)

    return property(get, set_, doc=f"``{owner.__name__}.{name}``")


def _dir(self: _types.ModuleType) -> list[str]:
    return sorted(set(self.__dict__) | set(_OWNER))


_sys.modules[__name__].__class__ = type(
    "GuidancePackage",
    (_types.ModuleType,),
    {"__dir__": _dir, **{n: _forwarded(n, m) for n, m in _OWNER.items()}},
)
