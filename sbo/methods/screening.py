"""Known constraints cost no simulation: every candidate passes the problem's screen first.

A problem may declare ``screen(x) -> str | None`` (:func:`sbo.problems.protocol.screen_of`; the
landing problem: ALIP's solve). :class:`~sbo.methods.loop.MethodLoop` (every ``--method``: the
surrogate, the ensemble and every baseline) sends each candidate through it before it becomes a
simulation task:

* **initial data** (the nominal and the Sobol design, the same for every method): a rejected
  point is stored under its own key (``"initial/000017"``) with status ``infeasible`` and source
  ``screen``; it is not replaced, so every method keeps the same design;
* **a query**: a rejected candidate is stored as ``<query key>/screen/<j>``
  (:func:`sbo.store.keys.screen_key`, status ``infeasible``, source ``screen``, the query's
  iteration) and the method is asked again for the same query. It sees the rejected candidate as
  an infeasible evaluation (the surrogate's and the ensemble's feasibility classifier and the
  penalty policy learn from it; a baseline is told ``loss = inf``), so its replacement differs. A
  batch (``--method ensemble --batch q``) is proposed again whole until every slot passes.

A ranked search (the surrogate, :mod:`sbo.methods.surrogate`): a method whose search ranks many
results screens them itself, best first, through :meth:`Screen.acceptor` (which stores each
rejected one as the query's next screened record, the same way), and proposes the first that
passes, so a query costs one training instead of one per rejection. The search is computed from
:meth:`Screen.visible` (the records without the rejections of the current search, so a resumed
run, whose store already holds some of them, computes the same search; the stored ones count as
evaluated and are skipped, as the uninterrupted walk skips points near the ones it rejected).
Only a search with no passing result is followed by another that sees its rejections
(:meth:`Screen.exhausted`, a metadata entry per query), at most :data:`MAX_SEARCHES` per query;
then the run stops (``"screened: the screen rejected every result of ..."``).

Bounds: at most :data:`MAX_SCREENED` rejected candidates per query of a method that re-proposes
after each rejection (a ranked search, above, is bounded by :data:`MAX_SEARCHES` searches of at
most two candidates per start each instead: up to ~1,000 screen calls per query with 100 starts,
milliseconds each on the landing problem). The run stops (reason
``"screened: ..."``, never a simulation of a rejected point) when that bound is reached, or at
once when a replacement repeats a candidate already rejected for the same query (a method whose
failure handling ignores failures, e.g. ``failure_policy = "exclude"``, would repeat it forever).

Counting: screened records are never simulations: the iteration budget, ``n_evaluations`` and
``n_failed`` count simulations only; ``n_screened`` (``results.json``, the reports) counts the
screened records. Resume: a screened record is in the store like any record, so a resumed run
replays it (the method's next proposal sees it) and re-derives the same decisions; the screen is
deterministic, so a candidate that passed before passes again.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from types import SimpleNamespace
from typing import Any

import numpy as np

from sbo.problems.protocol import screen_of
from sbo.store.keys import SCREEN, is_screen_key, screen_key, screen_parent
from sbo.store.records import EvaluationRecord

__all__ = ["MAX_SCREENED", "MAX_SEARCHES", "SCREEN_STOP", "Screen", "screened_by_parent"]

#: Most candidates the screen may reject for one query before the run stops. A method that
#: re-proposes after each rejection learns the infeasible region from the rejections (its
#: feasibility model is told each one); 20 stopped constrained BoTorch after 2 landing queries,
#: 100 let it run its whole budget (86 rejections in 100 queries, scratch seed 5, docs/sbo.md).
MAX_SCREENED = 100
#: Most searches of one query whose every result the screen rejected before the run stops.
MAX_SEARCHES = 5
#: Metadata key prefix of a query's exhausted searches (:meth:`Screen.exhausted`).
SEARCHES_META = "screen/searches/"
#: Prefix of the stop reasons of this module.
SCREEN_STOP = "screened: "


def screened_by_parent(records: dict[str, EvaluationRecord]) -> dict[str, list[EvaluationRecord]]:
    """The screened candidates of each query key, in the order they were rejected (key order)."""
    out: dict[str, list[EvaluationRecord]] = {}
    for key in sorted(k for k in records if is_screen_key(k)):
        out.setdefault(screen_parent(key), []).append(records[key])
    return out


class Screen:
    """The screen of one loop: rejects candidates, stores them, asks the method again.

    Parameters
    ----------
    loop : MethodLoop
        The loop whose problem, store, records and ``next_tasks`` are used.
    """

    def __init__(self, loop: Any) -> None:
        self.loop = loop
        self.check = screen_of(loop.problem)

    def _reject(self, task: Any, key: str, iteration: int, reason: str, wall_s: float) -> None:
        loop = self.loop
        rec = EvaluationRecord(
            key=key,
            run_id=loop.run_id,
            iteration=iteration,
            source=SCREEN,
            seed=loop.config.seed,
            inputs=tuple(float(v) for v in task.x),
            outputs=None,
            status="infeasible",
            reason=f"screen: {reason}",
            wall_s=wall_s,
        )
        loop._records[key] = loop.store.add(rec)

    def _reason(self, task: Any) -> tuple[str | None, float]:
        t0 = time.perf_counter()
        reason = self.check(np.asarray(task.x, dtype=float))
        return reason, time.perf_counter() - t0

    # ------------------------------------------------------------------ a method's ranked search
    def acceptor(self, parent: str, iteration: int) -> Callable[[np.ndarray], bool] | None:
        """``accept(x) -> bool`` for a search's ranked results for the query ``parent``.

        True when ``x`` passes the screen; otherwise ``x`` is stored as the query's next
        screened record (``<parent>/screen/<j>``, as :meth:`queries` stores a rejected
        candidate) and False. None when the problem has no screen.
        """
        if self.check is None:
            return None

        def accept(x: np.ndarray) -> bool:
            task = SimpleNamespace(x=x)
            reason, wall = self._reason(task)
            if reason is None:
                return True
            n = len(screened_by_parent(self.loop._records).get(parent, []))
            self._reject(task, screen_key(parent, n), iteration, reason, wall)
            return False

        return accept

    def visible(self, records: list[EvaluationRecord], parents: Iterable[str]) -> list:
        """``records`` without the screened candidates of the queries ``parents`` that the
        current search rejected: what that search was computed from (resume re-derives it)."""
        parents = set(parents)
        seen = set(self._searches(parents)["seen"])
        return [
            r
            for r in records
            if not (is_screen_key(r.key) and screen_parent(r.key) in parents) or r.key in seen
        ]

    def exhausted(self, parents: Iterable[str]) -> str | None:
        """Note that a search for ``parents`` found no result the screen passes: the next one
        sees its rejections. The stop reason after :data:`MAX_SEARCHES` such searches."""
        parents = sorted(set(parents))
        done = self._searches(parents)["searches"] + 1
        seen = sorted(
            k for k in self.loop._records if is_screen_key(k) and screen_parent(k) in parents
        )
        self.loop._put_meta(SEARCHES_META + parents[0], {"searches": done, "seen": seen})
        if done < MAX_SEARCHES:
            return None
        return (
            f"{SCREEN_STOP}the screen rejected every result of {done} searches for {parents[0]} "
            f"({len(seen)} candidates)"
        )

    def _searches(self, parents: Iterable[str]) -> dict[str, Any]:
        meta = self.loop._get_meta(SEARCHES_META + min(parents))
        return meta or {"searches": 0, "seen": []}

    def initial(self, tasks: list) -> list:
        """The initial-data ``tasks`` that pass; the others are stored under their own key."""
        if self.check is None:
            return tasks
        fly = []
        for task in tasks:
            reason, wall = self._reason(task)
            if reason is None:
                fly.append(task)
            else:
                self._reject(task, task.key, -1, reason, wall)
        return fly

    def queries(self, next_tasks: Callable[[], tuple[list, str | None]] | None = None):
        """The loop's next tasks once every one passes, or ``([], stop reason)``.

        ``next_tasks``: what proposes them (default the loop's :meth:`next_tasks`; an
        asynchronous lane passes its query's proposal, :mod:`sbo.methods.asynchronous`).
        """
        loop = self.loop
        propose = loop.next_tasks if next_tasks is None else next_tasks
        if self.check is None:
            return propose()
        while True:
            tasks, reason = propose()
            if not tasks:
                return [], reason
            rejected = [(t, *self._reason(t)) for t in tasks]
            rejected = [(t, r, w) for t, r, w in rejected if r is not None]
            if not rejected:
                return tasks, None
            done = screened_by_parent(loop._records)
            for task, why, wall in rejected:
                before = done.get(task.key, [])
                stop = self._stop_reason(task, before, why)
                if stop is not None:
                    return [], stop
                key = screen_key(task.key, len(before))
                self._reject(task, key, loop.iteration_of_key(task.key), why, wall)

    def _stop_reason(self, task: Any, before: list[EvaluationRecord], why: str) -> str | None:
        bounds = self.loop.bounds
        tol = self.loop.config.stop.repeat_tol * (bounds[:, 1] - bounds[:, 0])
        x = np.asarray(task.x, dtype=float)
        if any(np.all(np.abs(x - np.asarray(r.inputs)) <= tol) for r in before):
            return (
                f"{SCREEN_STOP}{task.key} was proposed again after the screen rejected it ({why})"
            )
        if len(before) >= MAX_SCREENED:
            return f"{SCREEN_STOP}{MAX_SCREENED} candidates for {task.key} in a row failed ({why})"
        return None
