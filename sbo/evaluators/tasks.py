"""Run the tasks a store does not hold yet and store each outcome as it finishes: :func:`run_missing`.

Every driver of the project does the same step: given the tasks of a run (keys and inputs) and
the keys its store already holds, it runs the others on an evaluator and adds one
:class:`~sbo.store.records.EvaluationRecord` per outcome to the store *as it arrives* (so a
``kill -9`` loses at most the evaluations in progress and a resumed call repeats none). Only the
record differs (its run id, source, iteration, seed) and what the driver does after each one
(tell an optimiser, move a progress bar, call back). :func:`run_missing` is that step;
:func:`fixed_record` makes the record of a run whose records share one source, seed and
iteration.

Order: tasks run in the order given (the store's keys removed); the records are added in the
evaluator's completion order, each before the next outcome is read, and ``on_record`` is called
after each add, before it is yielded.
"""

from __future__ import annotations

from collections.abc import Callable, Container, Iterable, Iterator

from sbo.evaluators.base import Evaluator, Task
from sbo.problems.protocol import Outcome, Problem
from sbo.store.records import EvaluationRecord
from sbo.store.store import Store

__all__ = ["RecordOf", "fixed_record", "missing_tasks", "run_missing"]

#: Makes the record of a finished task: ``(task, outcome) -> EvaluationRecord`` (may raise to
#: refuse the task; nothing is stored then).
RecordOf = Callable[[Task, Outcome], EvaluationRecord]


def missing_tasks(tasks: Iterable[Task], stored: Container[str] = ()) -> list[Task]:
    """The ``tasks`` whose key is not in ``stored``, in their order."""
    return [t for t in tasks if t.key not in stored]


def run_missing(
    evaluator: Evaluator,
    problem: Problem,
    tasks: Iterable[Task],
    record_of: RecordOf,
    *,
    store: Store,
    stored: Container[str] = (),
    on_record: Callable[[Task, EvaluationRecord], None] | None = None,
) -> Iterator[tuple[Task, EvaluationRecord]]:
    """Run the tasks not yet stored; add each record to ``store`` as it finishes.

    A generator: nothing runs until it is iterated, and each ``(task, record)`` is yielded right
    after the record was added (the caller may act on it before the next outcome is read). When
    every task is stored already the evaluator is not called.

    Parameters
    ----------
    evaluator : Evaluator
        Runs the tasks (any backend; completion order).
    problem : Problem
        The problem the tasks evaluate.
    tasks : iterable of Task
        The run's tasks (read once, at the first iteration).
    record_of : callable
        ``(task, outcome) -> EvaluationRecord``: the record to store (:func:`fixed_record`, or
        the caller's own, which may raise to refuse a task before anything is stored).
    store : Store
        Where each record is added (:meth:`Store.add`, durable before the next outcome).
    stored : container of str
        Keys already stored (skipped); read once, at the first iteration.
    on_record : callable, optional
        ``(task, stored record)``, called after each add (progress, a tell, a report).

    Yields
    ------
    tuple of (Task, EvaluationRecord)
        Each task run and its record as the store returned it, in completion order.

    Raises
    ------
    Exception
        Whatever ``record_of``, ``store.add`` or ``on_record`` raises (the record of that
        outcome is then not yielded; those stored before it stay stored).
    """
    todo = missing_tasks(tasks, stored)
    if not todo:
        return
    for task, outcome in evaluator.run(problem, todo):
        rec = store.add(record_of(task, outcome))
        if on_record is not None:
            on_record(task, rec)
        yield task, rec


def fixed_record(run_id: str, source: str, seed: int, iteration: int = -1) -> RecordOf:
    """``record_of`` for :func:`run_missing` when every record of the run shares its run id,
    source (one of :data:`sbo.store.keys.SOURCES`), seed and iteration; inputs are the task's."""

    def record_of(task: Task, outcome: Outcome) -> EvaluationRecord:
        return EvaluationRecord.from_outcome(
            task.key, run_id, iteration, source, seed, task.x, outcome
        )

    return record_of
