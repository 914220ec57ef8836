"""Queries made of many member evaluations: :class:`ExpandingEvaluator`.

A robust query evaluates one input vector N times (e.g. the landing application's robust problem
flies it through N dispersed days: :mod:`sbo.landing.robust`). The loop does not need to know:
it asks for one task per query, as always, and tells one outcome. An :class:`ExpandingEvaluator`
sits between the loop and any other evaluator (serial, processes, Dask):

1. a task of an *expanded problem* (one with ``n_members``, ``member_problem()``,
   ``member_inputs(x, j)`` and ``aggregate(outcomes)``; optionally ``member_run_suffix``, what
   its members are called, which names their run: :func:`member_run_id`) becomes N member tasks,
   keyed :func:`sbo.store.keys.draw_key` (``"iter/000005/draw/000003"``), whose inputs are
   ``member_inputs`` (e.g. the query's inputs and the member index);
2. every member task of the batch runs on the inner evaluator, all at once, so the members of a
   query (and the queries of an initial design) run in parallel;
3. each finished member is stored at once in the *member store* (a second run of the same store
   file, see :func:`member_run_id`; :func:`sbo.evaluators.tasks.run_missing`), so a ``kill -9``
   loses at most the members in progress;
4. once all N members of a query are stored, the query's outcome is ``aggregate`` of their
   outcomes in member order, yielded to the loop, which stores it as the query's record.

On resume the member store already holds the members of interrupted queries: they are read back,
not run again, and the aggregate (a function of the stored outcomes only) is the same as in an
uninterrupted run. Tasks of any other problem pass straight through to the inner evaluator.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from sbo.evaluators.base import Task
from sbo.evaluators.tasks import run_missing
from sbo.problems.protocol import Outcome, Problem
from sbo.store.keys import draw_key, is_loop_key, iteration_of, source_of
from sbo.store.records import EvaluationRecord
from sbo.store.store import Store

__all__ = [
    "DEFAULT_MEMBER_RUN_SUFFIX",
    "ExpandingEvaluator",
    "is_expanded",
    "member_run_id",
    "member_run_suffix",
    "open_member_store",
]

#: ``member_run_suffix`` of an expanded problem that names none.
DEFAULT_MEMBER_RUN_SUFFIX = "evaluations"


def member_run_suffix(problem: Any) -> str:
    """What the members of the expanded ``problem`` are called: its ``member_run_suffix``
    (e.g. ``"flights"``), else :data:`DEFAULT_MEMBER_RUN_SUFFIX`."""
    return str(getattr(problem, "member_run_suffix", DEFAULT_MEMBER_RUN_SUFFIX))


def member_run_id(run_id: str, problem: Any) -> str:
    """Run id of the member evaluations of run ``run_id`` of the expanded ``problem``, in the same
    store file: ``<run_id>/<suffix>`` (:func:`member_run_suffix`)."""
    return f"{run_id}/{member_run_suffix(problem)}"


def is_expanded(problem: Any) -> bool:
    """True for a problem whose queries expand into member evaluations."""
    return all(
        hasattr(problem, a) for a in ("n_members", "member_problem", "member_inputs", "aggregate")
    )


def _member_record(store: Store, key: str, parent: str, x: Sequence[float], out: Outcome, seed):
    iteration = iteration_of(parent) if is_loop_key(parent) else -1
    source = source_of(parent) or "baseline"
    return EvaluationRecord.from_outcome(key, store.run_id, iteration, source, seed, x, out)


class ExpandingEvaluator:
    """Evaluator that expands the queries of an expanded problem into stored member tasks.

    Parameters
    ----------
    inner : Evaluator
        Runs the member tasks (closed by :meth:`close`).
    store : Store
        Member store (e.g. run :func:`member_run_id` of the optimiser's store file, or
        ``Store(MEMORY)``); members already in it are reused. Closed by :meth:`close` when
        ``own_store``.
    seed : int
        Seed written into the member records (the run's root seed).
    own_store : bool
        Close ``store`` in :meth:`close`.
    """

    def __init__(self, inner: Any, store: Store, seed: int = 0, own_store: bool = True) -> None:
        self.inner = inner
        self.store = store
        self.seed = int(seed)
        self.own_store = own_store
        self._members: dict[str, EvaluationRecord] = {r.key: r for r in store.records()}
        #: member evaluations run by this evaluator (not read back from the store)
        self.n_run = 0

    def run(self, problem: Problem, tasks: Sequence[Any]) -> Iterator[tuple[Any, Outcome]]:
        """Yield ``(task, outcome)`` per query as its last member is stored (any order)."""
        if not is_expanded(problem):
            return self.inner.run(problem, tasks)
        return self._expand(problem, list(tasks))

    def _expand(self, problem: Any, tasks: list) -> Iterator[tuple[Any, Outcome]]:
        n = int(problem.n_members)
        keys = {t.key: [draw_key(t.key, j) for j in range(n)] for t in tasks}
        missing: dict[str, int] = {}
        todo = []
        for t in tasks:
            left = [(j, k) for j, k in enumerate(keys[t.key]) if k not in self._members]
            missing[t.key] = len(left)
            todo += [Task(key=k, x=problem.member_inputs(t.x, j)) for j, k in left]
        by_key = {t.key: t for t in tasks}
        parent_of = {k: p for p, ks in keys.items() for k in ks}
        for t in tasks:  # queries whose members are all stored already (killed before the tell)
            if missing[t.key] == 0:
                yield t, self._aggregate(problem, keys[t.key])
        if not todo:
            return

        def record_of(member: Task, out: Outcome) -> EvaluationRecord:
            parent = parent_of[member.key]
            return _member_record(self.store, member.key, parent, member.x, out, self.seed)

        stored = run_missing(
            self.inner, problem.member_problem(), todo, record_of, store=self.store
        )
        for member, rec in stored:
            parent = parent_of[member.key]
            self._members[member.key] = rec
            self.n_run += 1
            missing[parent] -= 1
            if missing[parent] == 0:
                yield by_key[parent], self._aggregate(problem, keys[parent])

    def _aggregate(self, problem: Any, keys: list[str]) -> Outcome:
        return problem.aggregate([self._members[k].outcome for k in keys])

    def members(self, parent: str) -> list[EvaluationRecord]:
        """The stored member records of query ``parent``, in member order."""
        prefix = draw_key(parent, 0)[: -len("000000")]
        return [self._members[k] for k in sorted(self._members) if k.startswith(prefix)]

    def close(self) -> None:
        """Close the inner evaluator (and the member store when owned); idempotent."""
        self.inner.close()
        if self.own_store:
            self.store.close()

    def __repr__(self) -> str:
        return f"ExpandingEvaluator({self.inner!r}, store={self.store!r})"


def open_member_store(
    problem: Any, path: Any, run_id: str, fingerprint: dict, *, resume: bool, overwrite: bool
) -> Store:
    """The member store of run ``run_id`` of the expanded ``problem``: run :func:`member_run_id`
    of the same store file.

    Its fingerprint is the run's plus ``members_of``. Without ``resume`` it must be empty (as
    the run itself), unless ``overwrite`` clears it.

    Raises
    ------
    ConfigError
        The member run cannot be opened, or holds members of a run started without ``--resume``.
    """
    from sbo.store.opening import open_store

    return open_store(
        path,
        run_id=member_run_id(run_id, problem),
        fingerprint={**fingerprint, "members_of": run_id},
        resume=resume,
        overwrite=overwrite,
        holds=f"member {member_run_suffix(problem)} of run {run_id!r}",
        create=True,
    )
