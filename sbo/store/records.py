"""What one stored evaluation is: :class:`EvaluationRecord`, and its row form in the store."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sbo.problems.protocol import Outcome, is_status
from sbo.store.keys import SOURCES

__all__ = ["COLUMNS", "SOURCES", "EvaluationRecord", "row_to_record"]


def _float_tuple(name: str, values: Any) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"EvaluationRecord.{name} must be a sequence of numbers: {exc}") from exc


@dataclass(frozen=True)
class EvaluationRecord:
    """One finished simulation, as stored.

    Attributes
    ----------
    key : str
        Unique within a run, e.g. ``"initial/000017"``, ``"iter/000005"``,
        ``"baseline/<method>/000003"`` (the scheme is :mod:`sbo.store.keys`). Deterministic keys make
        resume idempotent.
    run_id : str
        Run this record belongs to.
    iteration : int
        Loop iteration (-1 for the initial design).
    source : str
        One of :data:`sbo.store.keys.SOURCES`.
    seed : int
        Seed of the run (or of the baseline repetition).
    inputs : tuple of float, shape (d,)
        Inputs, physical units.
    outputs : tuple of float, shape (n,), or None
        Outputs (``None`` when the simulation produced none).
    status : str
        A status name (:func:`sbo.problems.is_status`): a core status or one the problem
        declares in ``failure_statuses`` (the evaluators enforce which).
    reason : str
        Why the status is not ``ok`` (empty otherwise).
    wall_s : float
        Wall-clock time of the simulation, s.
    seq : int
        Insertion order within the run (0, 1, ...), assigned by :meth:`sbo.store.store.Store.add`;
        -1 before.
    """

    key: str
    run_id: str
    iteration: int
    source: str
    seed: int
    inputs: tuple[float, ...]
    outputs: tuple[float, ...] | None
    status: str
    reason: str
    wall_s: float
    seq: int = -1

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not self.key:
            raise ValueError(f"EvaluationRecord.key must be a non-empty string, got {self.key!r}")
        if not isinstance(self.run_id, str):
            raise ValueError(f"EvaluationRecord.run_id must be a string, got {self.run_id!r}")
        if self.source not in SOURCES:
            raise ValueError(
                f"EvaluationRecord.source must be one of {SOURCES}, got {self.source!r}"
            )
        if not is_status(self.status):
            raise ValueError(
                "EvaluationRecord.status must be a lowercase identifier (a core or declared "
                f"status), got {self.status!r}"
            )
        object.__setattr__(self, "iteration", int(self.iteration))
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "seq", int(self.seq))
        object.__setattr__(self, "wall_s", float(self.wall_s))
        object.__setattr__(self, "reason", str(self.reason))
        object.__setattr__(self, "inputs", _float_tuple("inputs", self.inputs))
        if self.outputs is not None:
            object.__setattr__(self, "outputs", _float_tuple("outputs", self.outputs))

    @property
    def ok(self) -> bool:
        """True when the outputs can be trusted (status ``ok`` and all finite)."""
        return (
            self.status == "ok"
            and self.outputs is not None
            and all(math.isfinite(v) for v in self.outputs)
        )

    @property
    def outcome(self) -> Outcome:
        """The record as an :class:`~sbo.problems.Outcome`."""
        return Outcome(y=self.outputs, status=self.status, reason=self.reason, wall_s=self.wall_s)

    @classmethod
    def from_outcome(
        cls,
        key: str,
        run_id: str,
        iteration: int,
        source: str,
        seed: int,
        x: Sequence[float],
        outcome: Outcome,
    ) -> EvaluationRecord:
        """Build a record from the inputs and the :class:`~sbo.problems.Outcome` of a simulation."""
        return cls(
            key=key,
            run_id=run_id,
            iteration=iteration,
            source=source,
            seed=seed,
            inputs=tuple(float(v) for v in x),
            outputs=outcome.y,
            status=outcome.status,
            reason=outcome.reason,
            wall_s=outcome.wall_s,
        )


#: columns of the ``evaluations`` table that make a record, in :func:`row_to_record` order
COLUMNS = "key, run_id, iteration, source, seed, inputs, outputs, status, reason, wall_s, seq"


def row_to_record(row: tuple) -> EvaluationRecord:
    """The record of one ``SELECT {COLUMNS} FROM evaluations`` row (inputs/outputs as JSON)."""
    key, run_id, iteration, source, seed, inputs, outputs, status, reason, wall_s, seq = row
    return EvaluationRecord(
        key=key,
        run_id=run_id,
        iteration=iteration,
        source=source,
        seed=seed,
        inputs=tuple(json.loads(inputs)),
        outputs=None if outputs is None else tuple(json.loads(outputs)),
        status=status,
        reason=reason,
        wall_s=wall_s,
        seq=seq,
    )
