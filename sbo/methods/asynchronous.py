"""Asynchronous proposals (``--async N``): N queries proposed at once, each in its own process.

The synchronous loop (:meth:`sbo.methods.loop.MethodLoop.run`) proposes one query, flies it,
tells it, and only then trains the next model, so with ``--workers 2`` one core idles while the
model trains (a landing flight takes 0.1-0.3 s, a proposal 1-10 s). With ``lanes = N > 1``, after
the initial design (which runs as before), :func:`run_lanes` keeps N *lanes*, processes that
each compute one proposal at a time, busy, and flies each proposal on the run's evaluator as it
is told, in key order.

The information set: query ``i``'s proposal is computed, in a lane, by the method's own code on
a private in-memory store that holds the initial data and every record of the queries
``j <= i - N`` (with their screened candidates), plus the candidates the screen rejected for
query ``i`` itself on an earlier, interrupted attempt. Its seeds derive from ``i`` as in the
synchronous loop, so the N proposals that share an information set differ (the ensemble's
Thompson members and search starts, the surrogate's training and starts). So:

* a lane may start query ``i`` as soon as query ``i - N`` is told: with N lanes, N proposals
  are computed at once, from N different information sets;
* the queries ``i - N < j < i`` are pending when ``i`` is proposed. Their inputs are not known
  yet (they are being proposed in the other lanes), so they cannot enter as fantasies; the
  differing seeds spread the N proposals instead;
* ``lanes = 1`` is the synchronous rule (query ``i`` sees every query ``j < i``).

Determinism and resume: every decision is a function of the seed, N and the records of lower
queries, never of which lane finished first or of the machine's load: the same (seed, N) gives
the same run, and a run killed with proposals and flights in flight resumes exactly (the
proposals not told are computed again from the same information sets; a told query is never
proposed again).

The stopping rules read the same information set: before query ``i`` is proposed,
:meth:`~sbo.methods.loop.MethodLoop.async_stop_before` checks the goal, the budget and the
patience on the queries ``< i - N + 1``. So a run that reaches its goal at query ``k`` also
flies the up to N - 1 queries proposed before ``k`` was told (they were in flight). The repeat
rule compares a proposal with the previous query, in key order, before it is flown.

A method takes ``lanes > 1`` when its proposal of query ``i`` is a function of the records it
is given and of ``i`` (:attr:`~sbo.methods.loop.MethodLoop.supports_async`): the surrogate (a
proposal waits for the one that tunes its hyper-parameters,
:meth:`~sbo.methods.loop.MethodLoop.async_dependencies`) and the ensemble with batch 1. The
baselines and ``hybrid`` replay every earlier query in order and do not.

Lanes are started with ``spawn`` (a fresh interpreter, no forked torch state) when the run
starts, so they load the method and the problem while the design flies; they receive them once
and exit by themselves when the run's process dies. As with any ``spawn`` pool, a script that
runs ``lanes > 1`` through the Python API needs the ``if __name__ == "__main__":`` guard (else
every lane would run the script again); a lane that dies or cannot start ends the run with
one error saying so, never a hang.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import queue
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

import numpy as np

from sbo.methods.stopping import REPEATS, proposal_repeats
from sbo.store.keys import is_initial_data, is_screen_key, screen_parent
from sbo.store.records import EvaluationRecord

__all__ = ["LaneJob", "LaneResult", "information_set", "run_lanes"]


@dataclass(frozen=True)
class LaneSetup:
    """What every lane receives once: the method's class and arguments, the run's id."""

    cls: type
    problem: Any
    objective: Any
    config: Any
    kwargs: dict[str, Any]
    run_id: str


@dataclass(frozen=True)
class LaneJob:
    """One proposal: query ``i``, the records it sees and the metadata it reads."""

    i: int
    records: tuple[EvaluationRecord, ...]
    meta: dict[str, Any]


@dataclass(frozen=True)
class LaneResult:
    """A lane's proposal of query ``i``: its tasks (none: ``reason`` stops the run), the
    candidates the screen rejected on the way, the metadata written, the wall time (s)."""

    i: int
    tasks: tuple
    reason: str | None
    records: tuple[EvaluationRecord, ...]
    meta: dict[str, Any]
    wall_s: float


# ---------------------------------------------------------------------------- the lanes
_SETUP: LaneSetup | None = None


def _watch_parent(parent: int) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(0)
        time.sleep(0.5)


def _lane_init(setup: bytes, parent: int) -> None:
    global _SETUP
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    _SETUP = pickle.loads(setup)  # imports the method (torch) and the problem
    from sbo.problems.protocol import screen_of

    screen, nominal = screen_of(_SETUP.problem), getattr(_SETUP.problem, "nominal", None)
    if screen is not None and nominal is not None:  # warm (the landing problem: ALIP's solver)
        screen(np.asarray(nominal, dtype=float))


def _lane_propose(job: LaneJob) -> LaneResult:
    """Build the method on a private store holding ``job``'s records and propose query ``i``."""
    from sbo.store.store import MEMORY, Store

    setup = _SETUP
    assert setup is not None, "lane not initialised"
    t0 = time.perf_counter()
    store = Store(MEMORY, run_id=setup.run_id)
    for rec in job.records:
        store.add(rec)
    for key, value in job.meta.items():
        store.put_meta(key, value)
    loop = setup.cls(setup.problem, setup.objective, setup.config, store=store, **setup.kwargs)
    loop._meta_log = {}
    before = set(loop._records)
    tasks, reason = loop._screen.queries(lambda: loop.async_tasks(job.i))
    made = tuple(rec for key, rec in sorted(loop._records.items()) if key not in before)
    wall = time.perf_counter() - t0
    return LaneResult(job.i, tuple(tasks), reason, made, dict(loop._meta_log), wall)


# ---------------------------------------------------------------------------- the run
def information_set(loop: Any, i: int, lanes: int) -> list[EvaluationRecord]:
    """The records query ``i``'s proposal sees: the initial data, the queries ``<= i - lanes``
    with their screened candidates, and the candidates already screened out for query ``i``."""
    visible, key = i - lanes + 1, loop.query_key(i)
    out = []
    for rec in loop.records:
        if is_initial_data(rec.key):
            out.append(rec)
        elif is_screen_key(rec.key) and screen_parent(rec.key) == key:
            out.append(rec)
        elif rec.iteration < visible:
            out.append(rec)
    return out


class _Pipeline:
    """Launches proposals in lanes as their information sets complete; applies them in order."""

    def __init__(self, loop: Any, pool: Any, bar: Any) -> None:
        self.loop, self.pool, self.bar = loop, pool, bar
        self.lanes = loop.lanes
        self.results: queue.Queue = queue.Queue()
        self.inflight: set[int] = set()
        self.ready: dict[int, LaneResult] = {}
        self.stop: tuple[int, str] | None = None
        self.next_apply = self._first_untold(0)
        self.next_launch = self.next_apply

    def _told(self, i: int) -> bool:
        return self.loop.query_key(i) in self.loop._records

    def _first_untold(self, i: int) -> int:
        while self._told(i):
            i += 1
        return i

    def _meta_for(self, i: int) -> dict[str, Any]:
        meta = {}
        for key in self.loop.lane_meta_keys(i):
            value = self.loop._get_meta(key)
            if value is not None:
                meta[key] = value
        return meta

    def _launch(self) -> None:
        loop, w = self.loop, self.lanes
        while self.stop is None and len(self.inflight) < w:
            i = self.next_launch = self._first_untold(self.next_launch)
            if i >= self.next_apply + w:  # query i - w not told yet
                return
            if any(d >= self.next_apply for d in loop.async_dependencies(i)):
                return
            reason = loop.async_stop_before(i, i - w + 1)
            if reason is not None:
                self.stop = (i, reason)
                return
            job = LaneJob(i, tuple(information_set(loop, i, w)), self._meta_for(i))
            self.pool.submit(_lane_propose, job).add_done_callback(
                lambda future, i=i: self.results.put((i, future))
            )
            self.inflight.add(i)
            self.next_launch = i + 1

    def _receive(self) -> None:
        while True:
            try:
                item = self.results.get(timeout=0.5)
                break
            except queue.Empty:
                continue
        i, future = item
        exc = future.exception()
        if isinstance(exc, BrokenProcessPool):
            raise RuntimeError(
                f"a lane process died while proposing query {i} (or could not start: a script "
                "that runs --async through the Python API needs the "
                "`if __name__ == '__main__':` guard of multiprocessing's spawn)"
            ) from exc
        if exc is not None:
            raise RuntimeError(f"the proposal of query {i} failed in its lane: {exc!r}") from exc
        self.inflight.discard(i)
        self.ready[i] = future.result()

    def _apply(self) -> str | None:
        """Store the ready proposals from ``next_apply`` on, fly them together, tell them;
        the stop reason when one of them ends the run."""
        loop, tasks, reason = self.loop, [], None
        prev = loop._records.get(loop.query_key(self.next_apply - 1))
        last_x = None if prev is None else np.asarray(prev.inputs, dtype=float)
        i = self.next_apply
        while i in self.ready and reason is None:
            res = self.ready.pop(i)
            for rec in res.records:
                loop._records[rec.key] = loop.store.add(rec)
            for key, value in res.meta.items():
                loop._put_meta(key, value)
            if not res.tasks:
                reason = res.reason
                break
            task = res.tasks[0]
            x = np.asarray(task.x, dtype=float)
            if last_x is not None and proposal_repeats(
                _Inputs(last_x), x, loop.bounds, loop.config.stop.repeat_tol
            ):
                reason = REPEATS
                break
            tasks.append(task)
            last_x = x
            i = self._first_untold(i + 1)
        if tasks:
            self._fly(tasks)
        self.next_apply = i
        return reason

    def _fly(self, tasks: list) -> None:
        from sbo.evaluators.tasks import run_missing

        loop = self.loop
        stored = run_missing(loop.evaluator, loop.problem, tasks, loop._record_of, store=loop.store)
        for task, rec in stored:
            loop._told(task, rec)
            self.bar.set_postfix(best=f"{loop._best_loss():.4g}", refresh=False)
            self.bar.update(1)

    def run(self) -> str:
        """Run to the end; the stop reason."""
        while True:
            self._launch()
            if self.next_apply in self.ready:
                reason = self._apply()
                if reason is not None:
                    return reason
                continue
            if self.stop is not None and self.next_apply >= self.stop[0]:
                return self.stop[1]
            if not self.inflight:  # pragma: no cover - a proposal is always launchable here
                raise RuntimeError(f"asynchronous run stalled before query {self.next_apply}")
            self.bar.set_postfix_str(
                f"best={self.loop._best_loss():.4g} ({len(self.inflight)} proposing)"
            )
            self._receive()


@dataclass(frozen=True)
class _Inputs:  # what proposal_repeats reads of the previous query
    inputs: np.ndarray


def start_lanes(loop: Any) -> ProcessPoolExecutor:
    """Start ``loop.lanes`` lane processes (they load the method and the problem while the
    design flies); :func:`stop_lanes` ends them."""
    from sbo.evaluators.base import pickle_problem

    pickle_problem(loop.problem)  # a problem the lanes cannot receive: one clear error
    setup = LaneSetup(
        type(loop), loop.problem, loop.objective, loop.config, loop.lane_kwargs(), loop.run_id
    )
    pool = ProcessPoolExecutor(
        loop.lanes,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_lane_init,
        initargs=(pickle.dumps(setup), os.getpid()),
    )
    for _ in range(loop.lanes):  # start every lane now, not at the first proposal
        pool.submit(int)
    return pool


def stop_lanes(pool: ProcessPoolExecutor) -> None:
    """End the lanes at once (a proposal still computing is abandoned: it is not stored)."""
    processes = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.kill()
    for proc in processes:
        proc.join()


def run_lanes(loop: Any, bar: Any, pool: Any) -> None:
    """Propose and fly ``loop``'s queries on the lanes ``pool`` (:func:`start_lanes`) until a
    stopping rule holds (module docstring); the stop reason is the loop's, as synchronously."""
    reason = _Pipeline(loop, pool, bar).run()
    loop._stop_reason = reason
    loop._put_meta("stop_reason", reason)
