"""Contract and fault tests of the serial and process-pool evaluators."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "reliability"))

import faults  # noqa: E402
from faults import Faulty, Sphere, Unpicklable  # noqa: E402

from sbo.evaluators import (  # noqa: E402
    EvaluatorError,
    ProcessEvaluator,
    SerialEvaluator,
    Task,
    evaluate_once,
    make_evaluator,
)

pytestmark = pytest.mark.timeout(120)

POINTS = [(round(0.05 + 0.1 * i, 6), 0.37) for i in range(10)]
TASKS = [Task(f"t/{i:03d}", x) for i, x in enumerate(POINTS)]
FAULTS = (
    (0.05, "raise"),
    (0.15, "nan"),
    (0.25, "inf"),
    (0.35, "exit"),
    (0.45, "wrong_type"),
    (0.55, "wrong_len"),
    (0.65, "diverged"),
    (0.75, "crashed"),
    (0.85, "infeasible"),
)


def collect(evaluator, problem, tasks=TASKS):
    out = dict(evaluator.run(problem, tasks))
    assert set(out) == set(tasks), "every task yields exactly one outcome"
    return out


def strip(outcomes):
    """Outcome minus wall time, keyed by task key."""
    return {t.key: (repr(o.y), o.status, o.reason) for t, o in outcomes.items()}  # repr: nan


def test_task_and_factory_validation():
    assert Task("k", np.array([1, 2])).x == (1.0, 2.0)
    assert isinstance(make_evaluator(), SerialEvaluator)
    ev = make_evaluator(1, timeout_s=5)
    assert isinstance(ev, ProcessEvaluator) and ev.workers == 1
    ev.close()
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(EvaluatorError, match="workers must be an integer"):
            make_evaluator(bad)
    for bad in (0, -1, float("nan"), float("inf"), "x"):
        with pytest.raises(EvaluatorError, match="timeout_s must be a positive"):
            make_evaluator(2, timeout_s=bad)
    with pytest.raises(EvaluatorError, match="dask must be"):
        make_evaluator(2, dask="  ")


def test_each_fault_becomes_its_status_serial():
    out = strip(collect(SerialEvaluator(), Faulty(FAULTS)))
    assert out["t/000"][1:] == ("error", out["t/000"][2])
    assert "RuntimeError: simulated solver failure at x0=0.050" in out["t/000"][2]
    assert "faults.py" in out["t/000"][2]  # where it was raised
    assert out["t/001"][1] == "diverged" and "non-finite" in out["t/001"][2]
    assert out["t/002"][1] == "diverged"
    assert out["t/003"][1] == "error" and "SystemExit: 3" in out["t/003"][2]
    assert out["t/004"][1] == "error" and "returned tuple, expected sbo.Outcome" in out["t/004"][2]
    assert out["t/005"][1] == "error" and "3 outputs, expected 2" in out["t/005"][2]
    assert [out[f"t/{i:03d}"][1] for i in (6, 7, 8, 9)] == [
        "diverged",
        "crashed",
        "infeasible",
        "ok",
    ]


def test_backends_give_identical_outcomes():
    problem = Faulty(FAULTS)
    serial = strip(collect(SerialEvaluator(), problem))
    with ProcessEvaluator(2) as pool:
        two = strip(collect(pool, problem))
        again = strip(collect(pool, problem))  # workers reused, problem not re-sent
        assert pool.started == 2
    with ProcessEvaluator(1, timeout_s=30) as one:
        single = strip(collect(one, problem))
    assert serial == two == again == single
    sphere = Sphere(d=3)
    xs = [Task(f"s/{i}", np.random.default_rng(i).random(3)) for i in range(6)]
    with ProcessEvaluator(2) as pool:
        assert strip(collect(pool, sphere, xs)) == strip(collect(SerialEvaluator(), sphere, xs))


def test_wall_time_is_measured():
    out = evaluate_once(Sphere(sleep_s=0.05), (0.1, 0.2))
    assert out.ok and 0.04 < out.wall_s < 2.0


def test_hung_simulation_times_out_and_worker_is_replaced():
    problem = Faulty(((0.05, "hang"), (0.15, "hang")))
    with ProcessEvaluator(2, timeout_s=1.0) as pool:
        t0 = time.monotonic()
        out = collect(pool, problem, TASKS[:6])
        elapsed = time.monotonic() - t0
        statuses = {t.key: o.status for t, o in out.items()}
        assert statuses == {
            "t/000": "timeout",
            "t/001": "timeout",
            **{f"t/{i:03d}": "ok" for i in range(2, 6)},
        }
        timed = out[TASKS[0]]
        assert "timed out after 1 s" in timed.reason and "killed" in timed.reason
        assert 0.9 < timed.wall_s < 5
        assert elapsed < 15
        assert pool.started == 4  # two hung workers replaced
        assert all(o.ok for o in dict(pool.run(Sphere(), TASKS[:4])).values())


def test_timeout_clock_starts_after_slow_problem_loading():
    """Unpickling a problem that imports heavy modules must not eat into the timeout."""
    problem = faults.SlowToLoad(load_s=1.5)
    with ProcessEvaluator(2, timeout_s=0.5) as pool:
        out = collect(pool, problem, TASKS[:4])
    assert all(o.ok for o in out.values()), {t.key: o.reason for t, o in out.items()}


def test_worker_killing_itself_is_retried_once_then_error(tmp_path):
    problem = Faulty(((0.05, "sigkill_once"), (0.15, "sigkill")), marker_dir=str(tmp_path))
    with ProcessEvaluator(2) as pool:
        out = strip(collect(pool, problem, TASKS[:5]))
    assert out["t/000"][1] == "ok"  # died once, the retry succeeded
    assert out["t/000"][0] == strip(collect(SerialEvaluator(), Sphere(), TASKS[:1]))["t/000"][0]
    assert out["t/001"][1] == "error"
    assert (
        "worker process died while evaluating (killed by SIGKILL), also on the retry"
        in (out["t/001"][2])
    )
    assert all(out[f"t/{i:03d}"][1] == "ok" for i in (2, 3, 4))


def test_external_sigkill_of_a_worker_mid_evaluation():
    problem = Sphere(sleep_s=0.4)
    with ProcessEvaluator(2) as pool:
        list(pool.run(problem, TASKS[:2]))  # warm up
        victim = pool.worker_pids()[0]
        gen = pool.run(problem, TASKS[:6])
        first = next(gen)
        os.kill(victim, signal.SIGKILL)
        out = dict([first, *gen])
    assert len(out) == 6 and all(o.ok for o in out.values())
    assert strip(out) == strip(collect(SerialEvaluator(), Sphere(), TASKS[:6]))


def test_consumer_stopping_early_abandons_work_cleanly():
    with ProcessEvaluator(2) as pool:
        gen = pool.run(Sphere(sleep_s=0.3), TASKS)
        next(gen)
        gen.close()
        out = collect(pool, Sphere(), TASKS[:3])
        assert all(o.ok for o in out.values())


def test_unpicklable_problem_is_a_clear_error():
    with ProcessEvaluator(2) as pool, pytest.raises(EvaluatorError, match="cannot be pickled"):
        pool.run(Unpicklable(), TASKS[:1])
    out = collect(SerialEvaluator(), Unpicklable(), TASKS[:1])  # serial needs no pickling
    assert next(iter(out.values())).ok


def test_problem_defined_in_main_script_is_a_clear_error():
    proc = _run_child(
        """
        import numpy as np
        from sbo.evaluators import EvaluatorError, ProcessEvaluator, Task
        from sbo.problems.protocol import Outcome
        class Local:
            input_names, output_names, bounds = ("a",), ("y",), np.array([[0.0, 1.0]])
            def evaluate(self, x):
                return Outcome(y=(1.0,))
        try:
            ProcessEvaluator(1).run(Local(), [Task("k", (0.5,))])
        except EvaluatorError as e:
            print("REFUSED", e)
        """
    )
    stdout, stderr = proc.communicate(timeout=60)
    assert "REFUSED" in stdout and "defined in the __main__ script" in stdout, stderr


def test_empty_task_list_and_closed_evaluator():
    pool = ProcessEvaluator(2)
    assert list(pool.run(Sphere(), [])) == []
    pool.close()
    pool.close()
    with pytest.raises(EvaluatorError, match="closed"):
        pool.run(Sphere(), TASKS[:1])


def _run_child(code: str) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[2] / "reliability"))
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # zombies count as gone
        return fh.read().split()[2] != "Z"


def test_workers_exit_when_the_parent_is_killed():
    proc = _run_child(
        """
        from faults import Faulty
        from sbo.evaluators import ProcessEvaluator, Task
        pool = ProcessEvaluator(2, timeout_s=600)
        gen = pool.run(Faulty(((0.5, "hang"), (0.6, "hang"))), [Task("a", (0.5, 0)), Task("b", (0.6, 0))])
        import threading, time
        threading.Thread(target=lambda: list(gen), daemon=True).start()
        time.sleep(1.0)
        print(*pool.worker_pids(), flush=True)
        time.sleep(600)
        """
    )
    try:
        pids = [int(p) for p in proc.stdout.readline().split()]
        assert len(pids) == 2 and all(_alive(p) for p in pids)
        proc.kill()
        proc.wait(10)
        deadline = time.monotonic() + 10
        while any(_alive(p) for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(_alive(p) for p in pids), "orphan workers left running"
    finally:
        proc.kill()
        proc.wait()


def test_simulation_prints_do_not_pollute_stdout():
    proc = _run_child(
        """
        from faults import Faulty
        from sbo.evaluators import ProcessEvaluator, Task
        with ProcessEvaluator(1, timeout_s=60) as pool:
            out = list(pool.run(Faulty(((0.5, "print"),)), [Task("a", (0.5, 0.1))]))
        print("STATUS", out[0][1].status)
        """
    )
    stdout, stderr = proc.communicate(timeout=60)
    assert stdout.split() == ["STATUS", "ok"]
    assert "noise on stdout" in stderr


def test_two_workers_nearly_double_throughput():
    """~0.15 s simulations: 2 persistent workers >= 1.8x the rate of 1 (overhead is small)."""
    problem = Sphere(sleep_s=0.15)
    tasks = [Task(f"p/{i}", (i / 20, 0.5)) for i in range(16)]
    rates = {}
    for n in (1, 2):
        with ProcessEvaluator(n, timeout_s=60) as pool:
            list(pool.run(problem, tasks[:n]))  # start workers, ship the problem
            t0 = time.perf_counter()
            assert len(list(pool.run(problem, tasks))) == len(tasks)
            rates[n] = len(tasks) / (time.perf_counter() - t0)
    assert rates[2] / rates[1] >= 1.8, rates
