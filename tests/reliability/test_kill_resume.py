"""``kill -9`` of ``python -m sbo.optimize`` at chosen moments, then ``--resume``.

Each case checks: the resumed run exits 0; its store holds exactly the evaluations of an
uninterrupted run with the same seed (same keys, bit-identical inputs and outputs, same order),
with no key twice; ``results.json`` is equal apart from wall-clock fields; and the simulation was
called at most once more per kill than in the uninterrupted run (the evaluation that was running).
"""

from __future__ import annotations

import signal
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from clirun import FAST, OPTIMIZE, calls, env, integrity, popen, records, results, run

pytestmark = pytest.mark.timeout(600)

N_INIT, ITERS = 12, 5
N_FIRST = N_INIT + 1  # nominal + initial design
ARGS = ["--problem", "faults:SlowQuadratic", "--initial", str(N_INIT), "--iterations", str(ITERS)]
ARGS += ["--seed", "3", *FAST]


def optimize(out: Path, *extra: str) -> list[str]:
    return [*OPTIMIZE, *ARGS, "--out", str(out), *extra]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reference")
    log = tmp / "calls.log"
    res = run(optimize(tmp / "out"), env=env(SBO_CALL_LOG=str(log)))
    assert res.returncode == 0, res.stderr[-3000:]
    recs = records(tmp / "out" / "store.sqlite")
    assert len(recs) == N_FIRST + ITERS
    return recs, results(tmp / "out"), calls(log)


Trigger = Callable[[Path, Path], bool]


def after_finished(n: int, then_s: float = 0.0) -> Trigger:
    """Kill once ``n`` simulations have finished (+ ``then_s`` seconds)."""

    def trig(log: Path, store: Path) -> bool:
        if calls(log)[1] >= n:
            time.sleep(then_s)
            return True
        return False

    return trig


def while_running(n: int) -> Trigger:
    """Kill while the ``n``-th simulation (1-based) is running."""

    def trig(log: Path, store: Path) -> bool:
        started, finished = calls(log)
        return started >= n and started > finished

    return trig


def kill_at(out: Path, log: Path, trigger: Trigger, *extra: str) -> None:
    proc = popen(optimize(out, *extra), env=env(SBO_CALL_LOG=str(log)))
    try:
        deadline = time.monotonic() + 240
        while not trigger(log, out / "store.sqlite"):
            assert proc.poll() is None, f"run ended before the kill point:\n{proc.stderr.read()}"
            assert time.monotonic() < deadline, "kill point never reached"
            time.sleep(0.005)
        proc.kill()
        proc.wait(30)
    finally:
        proc.kill()
        proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def resume(out: Path, log: Path, *extra: str) -> None:
    res = run(optimize(out, "--resume", *extra), env=env(SBO_CALL_LOG=str(log)))
    assert res.returncode == 0, res.stderr[-3000:]


def check_same_as_reference(reference, out: Path, log: Path, kills: int, ordered: bool = True):
    ref_recs, ref_results, (ref_started, _) = reference
    recs = records(out / "store.sqlite")
    keys = [r[1] for r in recs]
    assert len(keys) == len(set(keys)), "an evaluation was stored twice"
    if ordered:
        assert recs == ref_recs
    else:  # parallel initial design: completion order differs, content must not
        assert sorted(r[1:] for r in recs) == sorted(r[1:] for r in ref_recs)
    assert results(out) == ref_results
    started, finished = calls(log)
    assert finished >= len(ref_recs)
    assert started <= ref_started + kills, "more simulations repeated than were interrupted"
    assert integrity(out / "store.sqlite") == "ok"


KILL_POINTS = {
    "initial-design": after_finished(5),
    "training": after_finished(N_FIRST, then_s=0.3),
    "evaluation": while_running(N_FIRST + 2),
}


@pytest.mark.parametrize("point", sorted(KILL_POINTS))
def test_kill9_then_resume_equals_uninterrupted(reference, tmp_path, point):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    kill_at(out, log, KILL_POINTS[point])
    resume(out, log)
    check_same_as_reference(reference, out, log, kills=1)


@pytest.mark.slow
def test_kill9_with_two_workers_then_resume_equals_serial_slow(reference, tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    kill_at(out, log, after_finished(6), "--workers", "2")
    resume(out, log, "--workers", "2")
    check_same_as_reference(reference, out, log, kills=2, ordered=False)


SLOW_POINTS = [
    *(after_finished(n) for n in (1, 3, 7, 10, N_FIRST - 1)),
    after_finished(N_FIRST, then_s=0.05),
    after_finished(N_FIRST, then_s=0.6),
    *(while_running(n) for n in (2, 9, N_FIRST + 1, N_FIRST + 3, N_FIRST + ITERS)),
    *(after_finished(n, then_s=0.15) for n in (N_FIRST + 1, N_FIRST + 3)),
]


@pytest.mark.slow
@pytest.mark.parametrize("index", range(len(SLOW_POINTS)))
def test_kill9_at_many_points_slow(reference, tmp_path, index):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    kill_at(out, log, SLOW_POINTS[index])
    resume(out, log)
    check_same_as_reference(reference, out, log, kills=1)


@pytest.mark.slow
def test_repeated_kills_of_the_resumed_run_slow(reference, tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    points = [after_finished(4), while_running(9), after_finished(N_FIRST, 0.2)]
    points += [while_running(N_FIRST + 2), after_finished(N_FIRST + 4)]
    kill_at(out, log, points[0])
    for p in points[1:]:
        kill_at(out, log, p, "--resume")
    resume(out, log)
    check_same_as_reference(reference, out, log, kills=len(points))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_then_resume_equals_uninterrupted_slow(reference, tmp_path, sig):
    """Ctrl-C (exit 130, "--resume" hint) and SIGTERM (batch schedulers) lose nothing either."""
    out, log = tmp_path / "out", tmp_path / "calls.log"
    proc = popen(optimize(out, "--workers", "2"), env=env(SBO_CALL_LOG=str(log)))
    try:
        deadline = time.monotonic() + 240
        while not while_running(N_FIRST + 2)(log, out):
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.005)
        proc.send_signal(sig)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "--resume" in stderr, stderr[-2000:]
        assert "Traceback" not in stderr, stderr[-3000:]
    else:
        assert proc.returncode != 0
    resume(out, log)
    check_same_as_reference(reference, out, log, kills=2, ordered=False)
