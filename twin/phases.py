"""Flight phases of the twin's guidance (the flight log's ``phase`` column holds the value)."""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Phase", "PHASES"]


class Phase(IntEnum):
    """Guidance phase (the flight log's ``phase`` column holds its value)."""

    STEEP = 0  #: steep glide, h_ref(x) tracking, speedbrake holds qbar_ref
    FLARE = 1  #: pull-up circle, exponential and shallow glide (x past x_flare)
    FINAL_FLARE = 2  #: below h_final_flare: hdot = hdot_final - h / tau
    ROLLOUT = 3  #: main gear down: pitch-attitude hold


#: Phase names by value.
PHASES = tuple(p.name.lower() for p in Phase)
