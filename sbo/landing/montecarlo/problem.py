"""One Monte Carlo flight as a black-box problem: draw index -> dispersed twin landing.

The i-loads are planned once (ALIP with nominal knowledge, as on the real day); each evaluation
flies the shared reference through draw ``index`` of the dispersion set. The input vector is the
index followed by the drawn values, so a stored flight carries its draw; the flight itself is
rebuilt from ``(seed, index)`` alone (:meth:`twin.Dispersions.draw`), so it is bit-identical
wherever and whenever it runs.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.landing.montecarlo.summary import OUTPUTS
from sbo.problems.protocol import Outcome
from twin.dispersion_sources import DEFAULT_SOURCES, HARD_LIMITS
from twin.dispersions import Dispersions, flight_inputs
from twin.flight import fly
from twin.runway import RUNWAY_STATUSES, Runway
from twin.touchdown import STATUSES as TWIN_STATUSES
from twin.vehicle import Vehicle

__all__ = ["DispersedLanding", "DRAW_NAMES"]

#: Largest draw index (the box of ``index``; fixed, so a resumed run may add flights).
MAX_INDEX = 2**31 - 1
#: Names of the drawn values, in input-vector order after ``index``.
DRAW_NAMES: tuple[str, ...] = tuple(DEFAULT_SOURCES)


class DispersedLanding:
    """:class:`sbo.problems.Problem` of one dispersed flight of a fixed reference.

    Parameters
    ----------
    reference : alip.Reference
        The planned trajectory (ALIP solved once for the i-loads).
    vehicle : twin.Vehicle
        The vehicle before dispersions (e.g. ``--aero`` scales); a draw multiplies its aero
        scales and replaces its weight and CG.
    dispersions : twin.Dispersions
        The dispersion set.
    seed : int
        Seed of the draws (a draw is ``dispersions.draw(seed, index)``).
    n : int
        Number of flights of the run (the box of ``index`` is [0, :data:`MAX_INDEX`]).
    runway : twin.Runway
        Runway the touchdown is classified on.
    """

    problem_id = "twin-montecarlo"
    output_names = OUTPUTS
    failure_statuses = tuple(
        s
        for s in (*TWIN_STATUSES, *RUNWAY_STATUSES)
        if s not in ("ok", "diverged", "timeout", "error")
    )

    def __init__(
        self,
        reference: Any,
        vehicle: Vehicle,
        dispersions: Dispersions,
        seed: int,
        n: int,
        runway: Runway,
    ) -> None:
        self.reference = reference
        self.vehicle = vehicle
        self.dispersions = dispersions
        self.seed = int(seed)
        self.n = int(n)
        self.runway = runway
        self.input_names = ("index", *DRAW_NAMES)
        self.bounds = np.array(
            [[0.0, float(MAX_INDEX)], *(list(HARD_LIMITS[k]) for k in DRAW_NAMES)]
        )

    def vector(self, index: int) -> tuple[float, ...]:
        """Input vector of flight ``index``: the index and its drawn values."""
        draw = self.dispersions.draw(self.seed, index)
        return (float(index), *(float(draw.values[k]) for k in DRAW_NAMES))

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Fly draw ``int(x[0])``; never raises."""
        t0 = time.perf_counter()
        draw = self.dispersions.draw(self.seed, int(round(float(x[0]))))
        vehicle, disturbances = flight_inputs(
            draw, self.vehicle, float(self.reference.touchdown.time_s)
        )
        td = fly(self.reference, vehicle=vehicle, disturbances=disturbances, runway=self.runway)
        y = tuple(float(getattr(td, name)) for name in OUTPUTS)
        wall = time.perf_counter() - t0
        if not np.all(np.isfinite(y)):
            if td.status == "ok":
                return Outcome.failure("diverged", f"non-finite touchdown outputs {y}", wall)
            return Outcome.failure(td.status, td.reason, wall)
        return Outcome(y, status=td.status, reason=td.reason, wall_s=wall)

    def __repr__(self) -> str:
        return (
            f"DispersedLanding(vehicle={self.vehicle!r}, seed={self.seed}, n={self.n}, "
            f"turbulence={self.dispersions.turbulence!r}, runway={self.runway!r})"
        )
