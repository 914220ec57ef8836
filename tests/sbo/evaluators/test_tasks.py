"""Run the missing tasks and store each outcome (:mod:`sbo.evaluators.tasks`): what is skipped,
when each record is stored, the callback, errors, and the evaluator never called for nothing."""

from __future__ import annotations

import numpy as np
import pytest

from sbo.evaluators import SerialEvaluator, Task
from sbo.evaluators.tasks import fixed_record, missing_tasks, run_missing
from sbo.problems.protocol import Outcome
from sbo.store.records import EvaluationRecord
from sbo.store.store import MEMORY, Store


class Square:
    input_names = ("x",)
    output_names = ("y",)
    bounds = np.array([[-10.0, 10.0]])

    def evaluate(self, x):
        return Outcome((float(x[0]) ** 2,))


class Watching:
    """Serial evaluator that records, before each outcome, how many records the store holds."""

    def __init__(self, store):
        self.store, self.seen, self.ran = store, [], []

    def run(self, problem, tasks):
        for task, out in SerialEvaluator().run(problem, tasks):
            self.seen.append(len(self.store))
            self.ran.append(task.key)
            yield task, out

    def close(self):
        pass


class Refusing:
    def run(self, problem, tasks):
        raise AssertionError("the evaluator must not be called")

    def close(self):
        pass


def _tasks(n=4):
    return [Task(f"t/{i:06d}", (float(i),)) for i in range(n)]


def test_runs_only_the_missing_tasks_in_order_and_stores_each_before_the_next():
    with Store(MEMORY, run_id="r") as store:
        ev = Watching(store)
        record_of = fixed_record("r", "baseline", 3)
        got = list(run_missing(ev, Square(), _tasks(), record_of, store=store, stored={"t/000001"}))
        assert ev.ran == ["t/000000", "t/000002", "t/000003"]  # the stored key is skipped
        assert ev.seen == [0, 1, 2]  # each record is in the store before the next outcome
        assert [t.key for t, _ in got] == ev.ran
        for task, rec in got:
            assert rec == store.get(task.key)  # the record as stored (with its seq)
            assert rec.outputs == (task.x[0] ** 2,) and rec.inputs == task.x


def test_is_lazy_and_a_consumer_that_stops_keeps_what_was_stored():
    with Store(MEMORY, run_id="r") as store:
        ev = Watching(store)
        gen = run_missing(ev, Square(), _tasks(), fixed_record("r", "baseline", 0), store=store)
        assert ev.ran == [] and len(store) == 0  # nothing runs before it is iterated
        next(gen)
        gen.close()
        assert len(store) == 1 and ev.ran == ["t/000000"]


def test_on_record_is_called_after_the_add_and_before_the_yield():
    log = []
    with Store(MEMORY, run_id="r") as store:

        def on_record(task, rec):
            log.append(("called", task.key, task.key in store))

        for task, _ in run_missing(
            SerialEvaluator(),
            Square(),
            _tasks(2),
            fixed_record("r", "baseline", 0),
            store=store,
            on_record=on_record,
        ):
            log.append(("yielded", task.key))
    assert log == [
        ("called", "t/000000", True),
        ("yielded", "t/000000"),
        ("called", "t/000001", True),
        ("yielded", "t/000001"),
    ]


def test_nothing_missing_does_not_call_the_evaluator():
    tasks = _tasks(3)
    with Store(MEMORY, run_id="r") as store:
        stored = {t.key for t in tasks}
        record_of = fixed_record("r", "baseline", 0)
        assert (
            list(run_missing(Refusing(), Square(), tasks, record_of, store=store, stored=stored))
            == []
        )
        assert list(run_missing(Refusing(), Square(), [], record_of, store=store)) == []


def test_a_refused_record_stores_nothing_for_it_and_keeps_the_earlier_ones():
    def record_of(task, outcome):
        if task.key == "t/000002":
            raise ValueError("not this one")
        return EvaluationRecord.from_outcome(task.key, "r", -1, "baseline", 0, task.x, outcome)

    with Store(MEMORY, run_id="r") as store:
        with pytest.raises(ValueError, match="not this one"):
            list(run_missing(SerialEvaluator(), Square(), _tasks(), record_of, store=store))
        assert sorted(r.key for r in store.records()) == ["t/000000", "t/000001"]


def test_fixed_record_and_missing_tasks():
    out = Outcome((4.0,), wall_s=0.5)
    rec = fixed_record("run", "montecarlo", 7, iteration=2)(Task("k", (2.0,)), out)
    assert (rec.key, rec.run_id, rec.source, rec.seed, rec.iteration) == (
        "k",
        "run",
        "montecarlo",
        7,
        2,
    )
    assert (rec.inputs, rec.outputs, rec.status, rec.wall_s) == ((2.0,), (4.0,), "ok", 0.5)
    tasks = _tasks(3)
    assert missing_tasks(tasks, {"t/000000"}) == tasks[1:]
    assert missing_tasks(iter(tasks)) == tasks
