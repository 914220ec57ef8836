"""Dask backend: same outcomes as serial, faults, a lost worker, timeouts, and an external
scheduler reached over TCP (``--dask tcp://...``)."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "reliability"))

from faults import Faulty, Sphere  # noqa: E402

from sbo.evaluators import DaskEvaluator, SerialEvaluator, Task, make_evaluator  # noqa: E402

pytestmark = pytest.mark.timeout(240)

TASKS = [Task(f"t/{i:03d}", (round(0.05 + 0.1 * i, 6), 0.37)) for i in range(8)]


def strip(pairs):
    return {t.key: (repr(o.y), o.status, o.reason) for t, o in pairs}


@pytest.fixture(scope="module")
def dask_ev():
    ev = make_evaluator(2, dask="local", timeout_s=20)
    assert isinstance(ev, DaskEvaluator)
    yield ev
    ev.close()


def test_dask_matches_serial_including_faults(dask_ev):
    problem = Faulty(((0.05, "raise"), (0.15, "nan"), (0.25, "crashed"), (0.35, "wrong_len")))
    got = strip(dask_ev.run(problem, TASKS))
    assert got == strip(SerialEvaluator().run(problem, TASKS))
    assert got["t/000"][1] == "error" and "simulated solver failure" in got["t/000"][2]
    assert got["t/001"][1] == "diverged"


def test_dask_timeout_kills_hung_simulation(dask_ev):
    ev = DaskEvaluator.__new__(DaskEvaluator)  # same cluster, shorter limit
    ev.__dict__.update(dask_ev.__dict__, timeout_s=1.0)
    out = strip(ev.run(Faulty(((0.05, "hang"),)), TASKS[:3]))
    assert out["t/000"][1] == "timeout" and "timed out after 1 s" in out["t/000"][2]
    assert out["t/001"][1] == out["t/002"][1] == "ok"


def test_dask_worker_lost_mid_evaluation_is_retried(dask_ev):
    client = dask_ev.client
    pids = client.run(os.getpid)
    gen = dask_ev.run(Sphere(sleep_s=1.5), TASKS[:4])
    time.sleep(1.0)  # both workers busy
    os.kill(next(iter(pids.values())), signal.SIGKILL)
    out = dict(gen)
    assert all(o.ok for o in out.values()), {t.key: o.reason for t, o in out.items()}
    assert strip(out.items()) == strip(SerialEvaluator().run(Sphere(), TASKS[:4]))
    client.wait_for_workers(2, timeout=60)


def test_dask_worker_dying_every_time_is_stored_as_error(dask_ev, tmp_path):
    dask_ev.client.wait_for_workers(2, timeout=60)
    problem = Faulty(((0.05, "sigkill"),))
    ev = DaskEvaluator.__new__(DaskEvaluator)  # no inner process: the Dask worker itself dies
    ev.__dict__.update(dask_ev.__dict__, timeout_s=None)
    out = strip(ev.run(problem, TASKS[:3]))
    assert out["t/000"][1] == "error"
    assert "Dask worker process died while evaluating, also on the retry" in out["t/000"][2]
    assert out["t/001"][1] == out["t/002"][1] == "ok"


# ------------------------------------------------------------------------------------------
# an external scheduler and worker, each its own process (what ``--dask tcp://...`` talks to;
# the ``dask_tcp_cluster`` fixture is in tests/conftest.py)
# ------------------------------------------------------------------------------------------


@pytest.fixture
def tcp_scheduler(dask_tcp_cluster):
    """Address of a ``dask scheduler`` process with one ``dask worker`` process attached."""
    return dask_tcp_cluster(1).address


@pytest.mark.timeout(60)
def test_external_tcp_scheduler_matches_serial(tcp_scheduler):
    from sbo.problems.analytic import Quadratic

    problem = Quadratic()
    tasks = [Task(f"q/{i}", (-0.9 + 0.45 * i, 0.3 - 0.2 * i)) for i in range(5)]
    ev = make_evaluator(dask=tcp_scheduler)
    try:
        assert isinstance(ev, DaskEvaluator) and ev.address == tcp_scheduler
        ev.client.wait_for_workers(1, timeout=30)
        got = strip(ev.run(problem, tasks))
    finally:
        ev.close()
    assert got == strip(SerialEvaluator().run(problem, tasks))
    assert {status for _, status, _ in got.values()} == {"ok"}
