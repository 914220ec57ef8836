"""One dispersed flight as a problem: a reference flown through draw ``index`` of a dispersion set.

:class:`DispersedFlight` flies a reference through the day ``dispersions.draw(seed, index)``
(turned into the flown vehicle and the day's disturbances by :func:`twin.dispersions.flight_inputs`),
so the same ``(seed, index)`` gives the same flight in any process: every robust query sees the
same N days (common random numbers), a Monte Carlo flight is rebuilt from its index alone, and a
resumed run flies nothing twice.

Its two configurations are named by their problem ids, which stores and fingerprints hold
together with the input vector, the outputs and the statuses (so each stays exactly as it is):

* :data:`ROBUST_MEMBER` (``"landing-dispersed-flight"``, :meth:`DispersedFlight.robust_member`),
  the member flight of the robust landing problem (:mod:`sbo.landing.robust`): inputs the 13
  i-loads and ``draw_index``; ALIP plans the i-loads with the designer's nominal knowledge (as
  :class:`~sbo.landing.LandingProblem` does; the last plan is reused for the same i-loads), the
  twin flies the landing problem's vehicle on the default runway, and the outcome is the landing
  problem's (:data:`~sbo.landing.LANDING_OUTPUTS`, its statuses; any exception is ``error``);
  with ``record=True`` (a chance-constrained robust run, :mod:`sbo.landing.robust_chance`) the
  outputs go on with every other Monte Carlo output and the draw's ``weight_lb``
  (:data:`RECORD_OUTPUTS`: what the requirements read);
* :data:`MONTECARLO` (``"twin-montecarlo"``, :meth:`DispersedFlight.montecarlo`), one flight of
  the Monte Carlo (:mod:`sbo.landing.montecarlo`): one reference planned once, inputs ``index``
  then the drawn values (:func:`draw_names`, so a stored flight carries its draw), the Monte
  Carlo's outputs (:data:`~sbo.landing.montecarlo.summary.OUTPUTS`: touchdown, then runway and
  rollout) on its runway and every status of the twin and the runway. A failed flight keeps its
  outputs when it touched down (its runway outputs may be NaN: a crash at touchdown never
  lowers the nose gear).

:mod:`alip` and :mod:`twin` are imported only by the configurations and the flights, so importing
this module (with :mod:`sbo.landing`) loads neither.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.landing.spec import LANDING_FAILURE_STATUSES, LANDING_OUTPUTS
from sbo.problems.protocol import Outcome

__all__ = [
    "MAX_INDEX",
    "MONTECARLO",
    "ROBUST_MEMBER",
    "DispersedFlight",
    "draw_names",
    "record_outputs",
]

#: Problem id of a robust landing query's member flight.
ROBUST_MEMBER = "landing-dispersed-flight"
#: Problem id of a Monte Carlo flight.
MONTECARLO = "twin-montecarlo"
#: Largest Monte Carlo draw index (the box of ``index``; fixed, so a resumed run may add flights).
MAX_INDEX = 2**31 - 1


def record_outputs() -> tuple[str, ...]:
    """Outputs of a recording robust member: :data:`~sbo.landing.LANDING_OUTPUTS`, the other
    Monte Carlo outputs (:data:`~sbo.landing.montecarlo.summary.OUTPUTS`) and ``weight_lb``."""
    from sbo.landing.montecarlo.summary import OUTPUTS

    return (*LANDING_OUTPUTS, *(o for o in OUTPUTS if o not in LANDING_OUTPUTS), "weight_lb")


def draw_names() -> tuple[str, ...]:
    """Names of the drawn values (the twin's dispersion sources), in the order the Monte Carlo
    input vector holds them after ``index``."""
    from twin.dispersion_sources import DEFAULT_SOURCES

    return tuple(DEFAULT_SOURCES)


class DispersedFlight:
    """:class:`sbo.problems.Problem` of one dispersed flight (see the module docstring).

    Build it with :meth:`robust_member` or :meth:`montecarlo`.

    Parameters
    ----------
    problem_id : str
        The configuration: :data:`ROBUST_MEMBER` or :data:`MONTECARLO`.
    dispersions : twin.Dispersions
        The dispersion set.
    seed : int
        Seed of the draws (a draw is ``dispersions.draw(seed, index)``).
    n : int
        Number of draws of the run (robust member: the box of ``draw_index`` is [0, n - 1]; Monte
        Carlo: the box of ``index`` is [0, :data:`MAX_INDEX`]).
    base : LandingProblem, optional
        Robust member: the still-air problem (it plans; its vehicle is the one before dispersions).
    reference : alip.Reference, optional
        Monte Carlo: the planned trajectory (ALIP solved once for the i-loads).
    schedule : sbo.landing.schedule.ILoadSchedule, optional
        Monte Carlo, instead of ``reference``: each flight flies the i-loads the schedule gives
        its day's known quantities (:func:`twin.forecast.known_before_approach`), planned by
        ALIP for that flight (a day outside the schedule's range fails as ``outside_schedule``,
        an i-load set ALIP cannot plan as ``infeasible``).
    vehicle : twin.Vehicle, optional
        Monte Carlo: the vehicle before dispersions (a draw multiplies its aero scales and
        replaces its weight and CG).
    runway : twin.Runway, optional
        Monte Carlo: the runway the touchdown is classified on.
    record : bool
        Robust member: output :func:`record_outputs` (what the requirements read), not only
        the landing problem's.

    Raises
    ------
    ValueError
        An unknown ``problem_id``, or arguments of the other configuration.
    """

    def __init__(
        self,
        problem_id: str,
        dispersions: Any,
        seed: int,
        n: int,
        *,
        base: Any = None,
        reference: Any = None,
        vehicle: Any = None,
        runway: Any = None,
        schedule: Any = None,
        record: bool = False,
    ) -> None:
        if problem_id not in (ROBUST_MEMBER, MONTECARLO):
            raise ValueError(
                f"problem_id {problem_id!r}: expected {ROBUST_MEMBER!r} or {MONTECARLO!r}"
            )
        fixed = (reference if schedule is None else schedule, vehicle, runway)
        if problem_id == ROBUST_MEMBER and (
            base is None or schedule is not None or any(v is not None for v in fixed)
        ):
            raise ValueError(f"{ROBUST_MEMBER}: give base only (not reference, vehicle, runway)")
        if problem_id == MONTECARLO and (
            base is not None
            or any(v is None for v in fixed)
            or (reference is not None and schedule is not None)
        ):
            raise ValueError(
                f"{MONTECARLO}: give reference or schedule, vehicle and runway (not base)"
            )
        self.schedule = schedule
        self.problem_id = problem_id
        self.dispersions = dispersions
        self.seed = int(seed)
        self.n = int(n)
        self.base, self.reference, self.vehicle, self.runway = base, reference, vehicle, runway
        self.record = bool(record)
        if self.record and problem_id != ROBUST_MEMBER:
            raise ValueError(f"record applies to {ROBUST_MEMBER} only")
        self._last: tuple[tuple[float, ...], Any] | None = None  # the last plan (per process)
        if problem_id == ROBUST_MEMBER:
            self.input_names = (*base.input_names, "draw_index")
            self.bounds = np.vstack([base.bounds, [[0.0, float(max(self.n - 1, 0))]]])
            self.output_names = record_outputs() if self.record else LANDING_OUTPUTS
            self.failure_statuses = LANDING_FAILURE_STATUSES
        else:
            self._montecarlo_layout()

    def _montecarlo_layout(self) -> None:
        from sbo.landing.montecarlo.summary import OUTPUTS
        from twin.dispersion_sources import HARD_LIMITS
        from twin.runway import RUNWAY_STATUSES
        from twin.touchdown import STATUSES as TWIN_STATUSES

        self.draw_names = draw_names()
        self.input_names = ("index", *self.draw_names)
        self.bounds = np.array(
            [[0.0, float(MAX_INDEX)], *(list(HARD_LIMITS[k]) for k in self.draw_names)]
        )
        self.output_names = OUTPUTS
        self.failure_statuses = tuple(  # (the twin's statuses already hold the runway's)
            s
            for s in (*TWIN_STATUSES, *RUNWAY_STATUSES)
            if s not in ("ok", "diverged", "timeout", "error")
        )
        if self.schedule is not None:  # a day outside the schedule's range
            self.failure_statuses += ("outside_schedule",)

    @classmethod
    def robust_member(
        cls, base: Any, dispersions: Any, seed: int, n: int, record: bool = False
    ) -> DispersedFlight:
        """The member flight of a robust landing query: ``(i-loads..., draw_index) -> touchdown``
        (:data:`ROBUST_MEMBER`; ``record``: :func:`record_outputs`)."""
        return cls(ROBUST_MEMBER, dispersions, seed, n, base=base, record=record)

    @classmethod
    def montecarlo(
        cls,
        reference: Any,
        vehicle: Any,
        dispersions: Any,
        seed: int,
        n: int,
        runway: Any,
        schedule: Any = None,
    ) -> DispersedFlight:
        """One Monte Carlo flight of ``reference`` (or of ``schedule``'s i-loads for the day, with
        ``reference`` None): ``(index, drawn values...) -> touchdown`` (:data:`MONTECARLO`)."""
        return cls(
            MONTECARLO, dispersions, seed, n, reference=reference, vehicle=vehicle,
            runway=runway, schedule=schedule,
        )  # fmt: skip

    def __getstate__(self) -> dict[str, Any]:
        keep = ("problem_id", "dispersions", "seed", "n", "base", "reference", "vehicle", "runway")
        state = {k: getattr(self, k) for k in keep}
        if self.schedule is not None:
            state["schedule"] = self.schedule
        if self.record:
            state["record"] = True
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        args = [state.pop(k) for k in ("problem_id", "dispersions", "seed", "n")]
        self.__init__(*args, **state)

    # ------------------------------------------------------------------ the flight
    def vector(self, index: int) -> tuple[float, ...]:
        """Monte Carlo input vector of flight ``index``: the index and its drawn values."""
        if self.problem_id != MONTECARLO:
            raise TypeError(f"vector() is the {MONTECARLO} input vector, not {self.problem_id}'s")
        draw = self.dispersions.draw(self.seed, index)
        return (float(index), *(float(draw.values[k]) for k in self.draw_names))

    def _touchdown(self, reference: Any, index: int, vehicle: Any) -> Any:
        """The twin's touchdown of ``reference`` flown by ``vehicle`` through draw ``index``."""
        import twin
        from twin.dispersions import flight_inputs

        draw = self.dispersions.draw(self.seed, index)
        flown, disturbances = flight_inputs(draw, vehicle, float(reference.touchdown.time_s))
        if self.runway is None:  # the twin's default runway
            return twin.fly(reference, vehicle=flown, disturbances=disturbances)
        return twin.fly(reference, vehicle=flown, disturbances=disturbances, runway=self.runway)

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Fly input vector ``x`` of the configuration; a robust member never raises."""
        if self.problem_id == MONTECARLO:
            return self._evaluate_montecarlo(x)
        return self._evaluate_member(x)

    def _plan(self, iloads: np.ndarray) -> Any:
        """ALIP's reference (or the ``InfeasibleILoads`` it raised), reused for the same i-loads."""
        key = tuple(float(v) for v in iloads)
        if self._last is None or self._last[0] != key:
            from alip import InfeasibleILoads

            try:
                self._last = (key, self.base.plan(iloads))
            except InfeasibleILoads as exc:
                self._last = (key, exc)
        return self._last[1]

    def _evaluate_member(self, x: np.ndarray) -> Outcome:
        """Plan the i-loads ``x[:-1]`` and fly draw ``x[-1]``; never raises."""
        t0 = time.perf_counter()
        x = np.asarray(x, dtype=float)
        try:
            import twin

            reference = self._plan(x[:-1])
            if isinstance(reference, Exception):
                return Outcome.failure("infeasible", str(reference), time.perf_counter() - t0)
            vehicle = self.base.vehicle if self.base.vehicle is not None else twin.Vehicle()
            index = int(round(float(x[-1])))
            td = self._touchdown(reference, index, vehicle)
        except Exception as exc:  # noqa: BLE001 - every failure becomes a stored outcome
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        out = self.base.outcome(td, time.perf_counter() - t0)
        if not self.record or not out.y:
            return out
        return self._recorded(out, td, index)

    def _recorded(self, out: Outcome, td: Any, index: int) -> Outcome:
        """``out`` with the other Monte Carlo outputs and the draw's weight appended (an ``ok``
        flight with a non-finite one is not ok, as in the Monte Carlo: :class:`Outcome`)."""
        weight = float(self.dispersions.draw(self.seed, index).values["weight_lb"])
        extra = [float(getattr(td, n)) for n in self.output_names[len(out.y) : -1]]
        return Outcome((*out.y, *extra, weight), out.status, out.reason, out.wall_s)

    def _scheduled_reference(self, index: int) -> Any:
        """The reference of the schedule's i-loads for draw ``index``'s known quantities, or the
        exception that stops it (outside the schedule, infeasible for ALIP)."""
        from alip import ILoads, InfeasibleILoads, solve
        from sbo.landing.schedule import OutsideScheduleError
        from twin.forecast import known_before_approach

        known = known_before_approach(self.dispersions.draw(self.seed, index).values)
        try:
            vec = self.schedule.iloads_at(known)
        except OutsideScheduleError as exc:
            return exc
        key = tuple(float(v) for v in vec)
        if self._last is None or self._last[0] != key:
            try:
                self._last = (key, solve(ILoads.from_vector(vec)))
            except InfeasibleILoads as exc:
                self._last = (key, exc)
        return self._last[1]

    def _evaluate_montecarlo(self, x: np.ndarray) -> Outcome:
        """Fly draw ``int(x[0])`` of the fixed reference, or of the schedule's i-loads for the
        day (a failing flight is a status)."""
        t0 = time.perf_counter()
        from sbo.landing.montecarlo.summary import TOUCHDOWN_OUTPUTS

        index = int(round(float(x[0])))
        reference = self.reference
        if self.schedule is not None:
            reference = self._scheduled_reference(index)
            if isinstance(reference, Exception):
                from sbo.landing.schedule import OutsideScheduleError

                outside = isinstance(reference, OutsideScheduleError)
                status = "outside_schedule" if outside else "infeasible"
                return Outcome.failure(status, str(reference), time.perf_counter() - t0)
        td = self._touchdown(reference, index, self.vehicle)
        y = tuple(float(getattr(td, name)) for name in self.output_names)
        wall = time.perf_counter() - t0
        if not np.all(np.isfinite(y)):
            if td.status == "ok":
                return Outcome.failure("diverged", f"non-finite touchdown outputs {y}", wall)
            if not np.all(np.isfinite(y[: len(TOUCHDOWN_OUTPUTS)])):
                return Outcome.failure(td.status, td.reason, wall)
        return Outcome(y, status=td.status, reason=td.reason, wall_s=wall)

    def __repr__(self) -> str:
        if self.problem_id == MONTECARLO:
            scheduled = "" if self.schedule is None else ", schedule=..."
            return (
                f"DispersedFlight.montecarlo(vehicle={self.vehicle!r}, seed={self.seed}, "
                f"n={self.n}, turbulence={self.dispersions.turbulence!r}, runway={self.runway!r}"
                f"{scheduled})"
            )
        return f"DispersedFlight.robust_member(base={self.base!r}, seed={self.seed}, n={self.n})"
