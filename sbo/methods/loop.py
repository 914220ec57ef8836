"""The ask/tell framework every method of the product runs on: :class:`MethodLoop`.

A method is a subclass that proposes the next input (:meth:`MethodLoop.propose`, or a whole
batch by overriding :meth:`MethodLoop.next_tasks`); the framework does the rest:

1. evaluate the nominal input (key ``"nominal"``, source ``baseline``) and a scrambled-Sobol
   initial design of ``n_initial`` points (keys ``"initial/000000"``...; the scheme is
   :mod:`sbo.store.keys`);
2. before every query, check the stopping criteria (:mod:`sbo.methods.stopping`: goal reached,
   no improvement over ``patience`` iterations, the proposal repeats, ``max_iterations``);
3. screen every candidate through the problem's ``screen`` (when it has one) before it becomes
   a simulation, asking the method again for a rejected query (:mod:`sbo.methods.screening`);
4. store every told outcome at once; the run's :class:`~sbo.result.Result` and per-iteration
   history.

Determinism and resume: every random choice takes a seed derived from (seed, iteration, purpose)
(:func:`sbo.seeds.derive_seed`); the data are ordered by key, not completion order; per-iteration
statistics are kept in the store's metadata. A loop built on a store that already holds records
skips every key present and re-derives the same decisions, so an interrupted and resumed run
equals an uninterrupted one. Without a store the loop keeps the same records and metadata in an
in-memory :class:`~sbo.store.store.Store` (``Store(MEMORY)``), so both runs give the same result.

The methods: the paper's surrogate loop (:class:`sbo.methods.surrogate.Loop`), the ensemble
(:mod:`sbo.methods.ensemble`) and the baselines (:mod:`sbo.methods.driver`); the registry is
:mod:`sbo.methods`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from sbo.config import LoopConfig, to_dict
from sbo.methods.constrained import constrained_best, constraint_extra, constraint_indices
from sbo.methods.lane_hooks import LaneHooks
from sbo.methods.screening import Screen
from sbo.methods.stopping import (
    REPEATS,
    goal_tolerances,
    no_proposal_reason,
    proposal_repeats,
    stop_before,
)
from sbo.objective import Objective
from sbo.problems.protocol import Outcome, Problem
from sbo.result import IterationStats, Point, Result, iteration_stats
from sbo.search.input_search import sobol
from sbo.seeds import derive_seed
from sbo.store.keys import (
    ITERATION_PREFIX,
    LATEST_HYPER,
    NOMINAL,
    SCREEN,
    initial_index,
    initial_key,
    is_initial_data,
    is_screen_key,
    source_of,
)
from sbo.store.records import EvaluationRecord
from sbo.store.store import MEMORY, Store

__all__ = ["MethodLoop"]


def _task(key: str, x: Iterable[float]):
    from sbo.evaluators import Task

    return Task(key=key, x=tuple(float(v) for v in x))


class MethodLoop(LaneHooks):
    """Ask/tell optimisation loop over a :class:`sbo.Problem`, the base of every method.

    Parameters
    ----------
    problem : Problem
        The simulation. May have ``nominal`` (shape (d,)); otherwise the box centre is used.
    objective : Objective, optional
        Defaults to ``problem.default_objective()``.
    config : LoopConfig, optional
        Loop settings.
    store : Store, optional
        Where evaluations and metadata are kept; records already in it are reused (resume).
        Default: a new in-memory store (``Store(MEMORY)``), same semantics, nothing on disk.
    evaluator : Evaluator, optional
        Used by :meth:`run` (default: serial ``make_evaluator()``).
    progress : bool
        Show tqdm progress bars in :meth:`run`.
    lanes : int
        Proposals computed at once after the design (``--async N``; 1: one at a time, the
        synchronous loop). With ``lanes > 1`` query ``i`` is proposed from the records of the
        queries up to ``i - lanes`` (:mod:`sbo.methods.asynchronous`); only a method with
        :attr:`supports_async` takes it.
    """

    def __init__(
        self,
        problem: Problem,
        objective: Objective | None = None,
        config: LoopConfig | None = None,
        *,
        store: Store | None = None,
        evaluator: Any = None,
        progress: bool = False,
        lanes: int = 1,
    ) -> None:
        self.problem = problem
        if objective is None:
            if not hasattr(problem, "default_objective"):
                raise ValueError("no objective given and the problem has no default_objective()")
            objective = problem.default_objective()
        self.objective = objective
        if objective.n_outputs != len(problem.output_names):
            raise ValueError(
                f"objective has {objective.n_outputs} targets, problem has "
                f"{len(problem.output_names)} outputs {tuple(problem.output_names)}"
            )
        self.config = config or LoopConfig()
        self.bounds = np.asarray(problem.bounds, dtype=float)
        self.store = Store(MEMORY) if store is None else store
        self.evaluator = evaluator
        self.progress = progress
        self.run_id = self.store.run_id
        self._capacity = self.design_capacity()
        # only this method's own keys: a shared run may also hold other methods' queries
        self._records: dict[str, EvaluationRecord] = {
            r.key: r for r in self.store.records() if self.owns(r.key)
        }
        self._meta: dict[str, Any] = {}
        self._meta_log: dict[str, Any] | None = None  # a lane's metadata writes (asynchronous)
        self._pending: list = []  # asked, not yet told (one iteration's tasks)
        self._stop_reason: str | None = None
        self._tolerances = goal_tolerances(self.config.stop, problem.output_names)
        cfg = self.config
        # the Sobol sequence's first points (a longer design starts with the same n_initial)
        self.design = sobol(self._capacity, self.bounds, derive_seed(cfg.seed, -1, "initial"))
        nominal = getattr(problem, "nominal", None)
        self.nominal = self.bounds.mean(axis=1) if nominal is None else np.asarray(nominal, float)
        self._put_meta("config", to_dict(cfg))
        self._put_meta("objective", objective.to_dict())
        self._screen = Screen(self)
        self.lanes = self.checked_lanes(lanes)

    #: the method this driver runs (``results.json`` "method"; :mod:`sbo.methods` has the others)
    method: str = ""
    #: key prefix of the method's queries (:mod:`sbo.store.keys`; baselines: ``baseline/<method>/``)
    query_prefix: str = ITERATION_PREFIX

    def query_key(self, i: int) -> str:
        """Store key of the method's query ``i`` (the surrogate's: :func:`sbo.store.keys.iteration_key`)."""
        return f"{self.query_prefix}{i:06d}"

    def iteration_of_key(self, key: str) -> int:
        """Iteration of one of the method's query keys (here: the query index)."""
        return int(key[len(self.query_prefix) :])

    def owns(self, key: str) -> bool:
        """True for the keys of this run's method: its initial data and its queries.

        Its initial data is the nominal and the design points below :meth:`design_capacity`:
        a store shared with a method whose design grew (``--method ensemble`` with the adaptive
        rule) keeps those extra points out of a fixed design of ``n_initial``.
        """
        j = initial_index(key)
        if j is not None:
            return j < self._capacity
        return key == NOMINAL or key.startswith(self.query_prefix)

    def design_capacity(self) -> int:
        """Most initial-design points this method can use (here: ``n_initial``)."""
        return self.config.n_initial

    def method_info(self) -> dict[str, Any]:
        """``{"name", "settings"}`` of the method, for ``results.json``."""
        drop = ("n_initial", "max_iterations", "seed", "stop")  # the run's, shared by every method
        return {
            "name": self.method,
            "settings": {k: v for k, v in to_dict(self.config).items() if k not in drop},
        }

    # ------------------------------------------------------------------ metadata
    def _put_meta(self, key: str, value: Any) -> None:
        self._meta[key] = value
        self.store.put_meta(key, value)
        if self._meta_log is not None:
            self._meta_log[key] = value

    def _get_meta(self, key: str) -> Any:
        if key not in self._meta:
            value = self.store.get_meta(key)
            if value is not None:
                self._meta[key] = value
        return self._meta.get(key)

    # ------------------------------------------------------------------ data
    @property
    def records(self) -> list[EvaluationRecord]:
        """All records of the run, ordered by key."""
        return [self._records[k] for k in sorted(self._records)]

    def loss(self, record: EvaluationRecord) -> float:
        """Objective loss of a record's real outputs (inf when it failed)."""
        return float(self.objective(np.asarray(record.outputs))) if record.ok else math.inf

    @property
    def iterations_done(self) -> int:
        """Surrogate iterations whose query has been told (screened candidates do not count)."""
        return sum(
            1 for k in self._records if k.startswith(self.query_prefix) and not is_screen_key(k)
        )

    def simulated(self) -> list[EvaluationRecord]:
        """The run's records that are simulations (not rejected by the screen), by key."""
        return [r for r in self.records if r.source != SCREEN]

    #: queries per iteration (the progress bar's scale; a batch method's batch size)
    queries_per_iteration: int = 1

    def best_record(self, before_iteration: int | None = None) -> EvaluationRecord | None:
        """Lowest-loss successful record (ties: first key), optionally before an iteration;
        with output constraints the first by their rank (:mod:`sbo.methods.constrained`)."""
        if constraint_indices(self.problem):
            return constrained_best(self, before_iteration)
        best, best_loss = None, math.inf
        for rec in self.records:
            if before_iteration is not None and rec.key.startswith(self.query_prefix):
                if rec.iteration >= before_iteration:
                    continue
            loss = self.loss(rec)
            if loss < best_loss:
                best, best_loss = rec, loss
        return best

    def _best_loss(self, before_iteration: int | None = None) -> float:
        rec = self.best_record(before_iteration)
        return math.inf if rec is None else self.loss(rec)

    # ------------------------------------------------------------------ decisions
    def propose(self, i: int) -> tuple[np.ndarray | None, dict[str, Any]]:
        """The method's proposal for iteration ``i`` (physical units) and its statistics
        (``None`` and ``{"error": ...}`` when it has none); every method implements it or
        overrides :meth:`next_tasks`."""
        raise NotImplementedError(f"{type(self).__name__} proposes no input")

    # ------------------------------------------------------------------ ask / tell
    @property
    def stop_reason(self) -> str | None:
        """Why the loop stopped, or None while it runs."""
        return self._stop_reason

    def ask(self) -> list:
        """The evaluations to run next (empty once stopped).

        Returns the nominal and every missing initial-design point as one batch, then the
        :class:`~sbo.evaluators.Task` list of one iteration (:meth:`next_tasks`). Asking again
        before telling returns the tasks not yet told. Candidates the problem's screen rejects
        are stored here and never returned (:mod:`sbo.methods.screening`).
        """
        if self._stop_reason is not None:
            return []
        while tasks := self.ask_initial():
            tasks = self._screen.initial(tasks)
            if tasks:
                return tasks
        if self._pending:
            return list(self._pending)
        self._pending, reason = self._screen.queries()
        if self._pending:
            return list(self._pending)
        self._stop_reason = reason
        self._put_meta("stop_reason", reason)
        return []

    def next_tasks(self) -> tuple[list, str | None]:
        """The next iteration's tasks, or ``([], stop_reason)`` when the run stops before it."""
        i, best, targets = self.iterations_done, self.best_record(), self.objective.targets
        reason = stop_before(i, self.config, best, targets, self._tolerances, self._best_loss)
        if reason is not None:
            return [], reason
        x, stats = self.propose(i)
        if x is None:
            return [], no_proposal_reason(stats)
        prev = self._records.get(self.query_key(i - 1)) if i > 0 else None
        if proposal_repeats(prev, x, self.bounds, self.config.stop.repeat_tol):
            return [], REPEATS
        self._put_meta(f"proposal/{self.query_key(i)}", stats)
        return [_task(self.query_key(i), x)], None

    def ask_initial(self) -> list:
        """The nominal and initial-design tasks not yet told (cheap; trains nothing)."""
        tasks = []
        if NOMINAL not in self._records:
            tasks.append(_task(NOMINAL, self.nominal))
        for j, x in enumerate(self.design[: self.config.n_initial]):
            if initial_key(j) not in self._records:
                tasks.append(_task(initial_key(j), x))
        return tasks

    def tell(self, task, outcome: Outcome) -> EvaluationRecord:
        """Record the outcome of an asked task (stored at once; ValueError if told or not asked)."""
        return self._told(task, self.store.add(self._record_of(task, outcome)))

    def _record_of(self, task, outcome: Outcome) -> EvaluationRecord:
        key = task.key
        if key in self._records:
            raise ValueError(f"{key!r} was already told")
        if not self.owns(key):
            raise ValueError(f"{key!r} is not a key this loop asked for")
        i = -1 if is_initial_data(key) else self.iteration_of_key(key)
        return EvaluationRecord.from_outcome(
            key, self.run_id, i, source_of(key), self.config.seed, task.x, outcome
        )

    def _told(self, task, rec: EvaluationRecord) -> EvaluationRecord:
        self._records[task.key] = rec
        self._pending = [t for t in self._pending if t.key != task.key]
        return rec

    # ------------------------------------------------------------------ run / result
    def run(self) -> Result:
        """Ask, evaluate and tell until a stopping criterion holds; the :class:`Result`
        (:func:`sbo.methods.drive.drive`)."""
        from sbo.methods.drive import drive

        return drive(self)

    def _point(self, rec: EvaluationRecord | None) -> Point | None:
        if rec is None:
            return None
        p = self.problem
        return Point.of_record(rec, p.input_names, p.output_names, self.loss(rec))

    def history(self) -> tuple[IterationStats, ...]:
        """One :class:`IterationStats` per iteration told so far."""
        out = []
        for i in range(self.iterations_done):
            rec = self._records.get(self.query_key(i))
            if rec is None:
                break
            stats = self._get_meta(f"proposal/{self.query_key(i)}") or {}
            out.append(iteration_stats(rec, i, self.loss(rec), self._best_loss(i + 1), stats))
        return tuple(out)

    def result(self) -> Result:
        """The :class:`Result` of the run so far (``stop_reason`` "running" if not stopped)."""
        hyper = self._get_meta(LATEST_HYPER) or (
            self.config.hyper.to_dict() if self.config.tuning.n_trials == 0 else {}
        )
        init = self._best_loss(0)
        return Result(
            nominal=self._point(self._records.get(NOMINAL)),
            best=self._point(self.best_record()),
            n_evaluations=len(self.simulated()),
            n_initial=self.config.n_initial,
            iterations=self.iterations_done,
            stop_reason=self._stop_reason or "running",
            history=self.history(),
            n_failed=sum(1 for r in self.simulated() if not r.ok),
            n_screened=len(self._records) - len(self.simulated()),
            run_id=self.run_id,
            hyper=dict(hyper),
            targets=dict(zip(self.problem.output_names, self.objective.targets, strict=True)),
            method=self.method_info(),
            extra={
                "failure_policy": self.config.failure_policy,
                "initial_best_loss": init if math.isfinite(init) else None,
                **constraint_extra(self),
            },
        )
