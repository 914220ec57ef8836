"""The Monte Carlo driver: plan once, fly N dispersed draws on an evaluator, store every flight.

Every flight is committed to the SQLite store (:class:`sbo.store.store.Store`, the optimiser's store)
as it finishes (:func:`sbo.evaluators.tasks.run_missing`), under the key ``mc/<index>``
(:func:`flight_key`; the run :data:`RUN_ID`, source :data:`SOURCE`), with its draw as the input
vector (:meth:`sbo.landing.dispersed.DispersedFlight.montecarlo`); ``--resume`` flies only the
indices not yet stored, so a killed run loses at most the flights in progress and repeats none.
The store's fingerprint covers the i-loads, the vehicle, the dispersion set, the seed, the
runway and the simulation version, so a resume with anything else is refused.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sbo.evaluators import Evaluator, Task
from sbo.evaluators.tasks import fixed_record, run_missing
from sbo.landing.dispersed import DispersedFlight, draw_names
from sbo.landing.montecarlo.summary import OUTPUTS, Flight, Limits, summarize
from sbo.store.fingerprint import fingerprint_of
from sbo.store.records import EvaluationRecord
from sbo.store.store import Store
from twin.dispersions import Dispersions
from twin.runway import Runway
from twin.vehicle import Vehicle
from twin.version import simulation_version

__all__ = [
    "DRAW_NAMES",
    "MONTECARLO_PREFIX",
    "MonteCarloConfig",
    "RUN_ID",
    "SOURCE",
    "flight_key",
    "flight_of",
    "load_flights",
    "run_montecarlo",
]

#: Run id of a Monte Carlo run inside its store.
RUN_ID = "montecarlo"
#: Source tag of the stored flights (one of :data:`sbo.store.keys.SOURCES`).
SOURCE = "montecarlo"
#: Key prefix of the flights of a Monte Carlo run (a run of its own, not the loop's).
MONTECARLO_PREFIX = "mc/"
#: Names of the drawn values, in input-vector order after ``index``.
DRAW_NAMES: tuple[str, ...] = draw_names()


def flight_key(index: int) -> str:
    """Store key of flight ``index``: ``mc/<index>``, zero-padded to six digits (key order is
    index order)."""
    return f"{MONTECARLO_PREFIX}{index:06d}"


@dataclass(frozen=True)
class MonteCarloConfig:
    """What a Monte Carlo run flies.

    Attributes
    ----------
    iloads : alip.ILoads
        The i-load set (with ``schedule``: not flown, kept as the run's nominal).
    vehicle : twin.Vehicle
        The vehicle before dispersions.
    dispersions : twin.Dispersions
        The dispersion set.
    n : int
        Number of flights (>= 1).
    seed : int
        Seed of the draws (>= 0).
    runway : twin.Runway
        Runway geometry.
    limits : Limits
        Limits of the exceedance probabilities.
    schedule : sbo.landing.schedule.ILoadSchedule, optional
        Fly each day the schedule's i-loads for its known quantities instead of ``iloads``.
    """

    iloads: Any
    vehicle: Vehicle = field(default_factory=Vehicle)
    dispersions: Dispersions = field(default_factory=Dispersions)
    n: int = 1000
    seed: int = 0
    runway: Runway = field(default_factory=Runway)
    limits: Limits = field(default_factory=Limits)
    schedule: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.n, int) or isinstance(self.n, bool) or self.n < 1:
            raise ValueError(f"n={self.n!r} must be an integer >= 1")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"seed={self.seed!r} must be an integer >= 0")

    def fingerprint(self, problem: DispersedFlight) -> dict[str, Any]:
        """What must match for ``--resume`` (``n`` may grow: more flights of the same draws)."""
        scheduled = {} if self.schedule is None else {"schedule": self.schedule.to_dict()}
        return fingerprint_of(
            problem,
            **scheduled,
            iloads=self.iloads.to_dict(),
            vehicle=repr(self.vehicle),
            dispersions=self.dispersions.to_dict(),
            seed=self.seed,
            runway=self.runway.to_dict(),
            simulation_version=simulation_version(),
        )


def flight_problem(config: MonteCarloConfig, reference: Any) -> DispersedFlight:
    """The problem of one flight of the run: :meth:`DispersedFlight.montecarlo` of ``reference``
    (of ``config.schedule``, with ``reference`` None, for a scheduled run)."""
    return DispersedFlight.montecarlo(
        reference, config.vehicle, config.dispersions, config.seed, config.n, config.runway,
        schedule=config.schedule,
    )  # fmt: skip


def flight_of(rec: EvaluationRecord) -> Flight:
    """The :class:`Flight` of a stored record (input vector: index, then the draw)."""
    draw = dict(zip(DRAW_NAMES, rec.inputs[1:], strict=True))
    outputs = dict(zip(OUTPUTS, rec.outputs, strict=True)) if rec.outputs else None
    return Flight(int(rec.inputs[0]), rec.status, rec.reason, outputs, draw)


def load_flights(store: Store) -> list[Flight]:
    """Every stored flight, in index order (keys are zero-padded)."""
    recs = sorted(store.records(), key=lambda r: r.key)
    return [flight_of(r) for r in recs if r.key.startswith(MONTECARLO_PREFIX)]


def run_montecarlo(
    config: MonteCarloConfig,
    reference: Any,
    store: Store,
    evaluator: Evaluator,
    on_flight: Callable[[Flight], None] | None = None,
) -> list[Flight]:
    """Fly every index of ``range(config.n)`` not yet in ``store``; return all flights.

    Parameters
    ----------
    reference : alip.Reference
        ALIP's solution for ``config.iloads``.
    store : Store
        Opened with ``config.fingerprint(...)`` (the CLI's ``_open_store``).
    on_flight : callable, optional
        Called after each flight is stored (progress).
    """
    problem = flight_problem(config, reference)
    done = {r.key for r in store.records()}
    tasks = (Task(flight_key(i), problem.vector(i)) for i in range(config.n))
    record_of = fixed_record(store.run_id, SOURCE, config.seed)
    for _, rec in run_missing(evaluator, problem, tasks, record_of, store=store, stored=done):
        if on_flight is not None:
            on_flight(flight_of(rec))
    return [f for f in load_flights(store) if f.index < config.n]


def write_summary(
    flights: Iterable[Flight], config: MonteCarloConfig, path: Path, extra: dict | None = None
) -> dict[str, Any]:
    """Write ``summary.json`` and return it."""
    doc = summarize(list(flights), config.runway, config.limits, config.dispersions.to_dict())
    doc.update(extra or {})
    path.write_text(json.dumps(doc, indent=2, sort_keys=False) + "\n")
    return doc
