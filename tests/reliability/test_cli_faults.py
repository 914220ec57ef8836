"""Faults injected into whole ``python -m sbo.optimize`` runs: failing simulations, dying workers,
concurrent runs on one store, incompatible resumes, full disks and unwritable directories."""

from __future__ import annotations

import resource
import signal
import sqlite3
import time
from pathlib import Path

import numpy as np
import psutil
import pytest
from clirun import (
    FAST,
    OPTIMIZE,
    assert_clean_usage_error,
    calls,
    env,
    integrity,
    optimize_in_process,
    popen,
    records,
    results,
    run,
)

pytestmark = pytest.mark.timeout(600)


def optimize(out: Path, *extra: str) -> list[str]:
    return [*OPTIMIZE, "--out", str(out), *FAST, *extra]


# ------------------------------------------------------------------------ failing simulations


def test_every_failure_kind_is_stored_with_reason_and_run_completes(tmp_path):
    """16 Sobol points stratify x0 in 1/8-wide bands: one point lands in each failure band."""
    out = tmp_path / "out"
    res = run(
        optimize(out, "--problem", "faults:FaultyQuadratic", "--initial", "16", "--iterations", "3")
        + ["--workers", "2", "--timeout", "1.5"],
        env=env(SBO_TEST_DELAY="0.02"),
    )
    assert res.returncode == 0, res.stderr[-3000:]
    recs = records(out / "store.sqlite")
    by_status: dict[str, list] = {}
    for r in recs:
        by_status.setdefault(r[7], []).append(r)
    for status in ("error", "diverged", "timeout", "crashed", "infeasible"):
        assert status in by_status, f"no {status!r} record: {sorted(by_status)}"
        assert all(r[8] for r in by_status[status]), f"{status} without reason"
    assert any(
        "FloatingPointError: simulated integrator blow-up" in r[8] for r in by_status["error"]
    )
    assert any("non-finite" in r[8] for r in by_status["diverged"])
    assert all("timed out after 1.5 s" in r[8] for r in by_status["timeout"])
    res_json = results(out)
    # the loop may stop on its goal before the 3rd iteration; every iteration it ran is stored
    assert 1 <= res_json["iterations"] <= 3
    assert res_json["stop_reason"] in ("max_iterations", "goal") or res_json[
        "stop_reason"
    ].startswith("converged")
    assert (
        len(recs) == 1 + 16 + res_json["iterations"]
    )  # nominal + design + iterations: nothing lost
    assert res_json["n_failed"] == sum(len(v) for k, v in by_status.items() if k != "ok")


@pytest.mark.parametrize("policy", ["exclude", "penalty", "classifier"])
def test_surrogate_never_trains_on_nan(tmp_path, monkeypatch, policy):
    import faults

    from sbo.evaluators import make_evaluator
    from sbo.landing.optimize_cli import parse
    from sbo.methods.surrogate import Loop
    from sbo.store.store import Store

    seen = []
    real_fit = __import__("sbo.models.surrogate", fromlist=["Surrogate"]).Surrogate.fit

    def checked_fit(self, X, Y, seed, **kw):
        assert np.isfinite(X).all() and np.isfinite(Y).all(), "NaN/inf in training data"
        seen.append(len(X))
        return real_fit(self, X, Y, seed, **kw)

    monkeypatch.setattr("sbo.models.surrogate.Surrogate.fit", checked_fit)
    monkeypatch.setenv("SBO_TEST_DELAY", "0")
    problem = faults.FaultyQuadratic()
    plan = parse(["--initial", "16", "--iterations", "3", *FAST])
    cfg = plan.loop.replace(failure_policy=policy)
    with (
        Store(tmp_path / "s.sqlite") as store,
        make_evaluator(2, timeout_s=1.0) as ev,
    ):
        result = Loop(
            problem, problem.default_objective(), cfg, store=store, evaluator=ev, progress=False
        ).run()
        statuses = {r.status for r in store.records()}
    assert {"diverged", "error", "timeout"} <= statuses
    assert seen and result.n_failed >= 6
    if policy == "exclude":
        assert max(seen) <= 20 - result.n_failed


# ------------------------------------------------------------------------------ dying workers


def _worker_children(pid: int, marker: str) -> list[psutil.Process]:
    try:
        kids = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    out = []
    for k in kids:
        try:
            if marker in " ".join(k.cmdline()):
                out.append(k)
        except psutil.Error:
            pass
    return out


def _kill_worker_mid_evaluation(proc, log: Path, marker: str, after_started: int) -> int:
    deadline = time.monotonic() + 180
    while True:
        assert proc.poll() is None, proc.stderr.read()[-3000:]
        assert time.monotonic() < deadline, "never saw a busy worker"
        started, finished = calls(log)
        workers = _worker_children(proc.pid, marker)
        if started >= after_started and started > finished and workers:
            last: dict[int, str] = {}  # each worker's last event: "start" = mid-evaluation
            for line in log.read_text().splitlines():
                event, pid = line.split()[:2]
                last[int(pid)] = event
            victims = [w for w in workers if last.get(w.pid) == "start"]
            if victims:  # never an idle worker: the test counts exactly one lost evaluation
                victims[0].send_signal(signal.SIGKILL)
                return victims[0].pid
        time.sleep(0.01)


def test_worker_sigkill_during_a_run_is_retried_and_run_completes(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    args = ["--problem", "faults:SlowQuadratic", "--initial", "8", "--iterations", "2"]
    proc = popen(
        optimize(out, *args, "--workers", "2", "--timeout", "60"),
        env=env(SBO_CALL_LOG=str(log), SBO_TEST_DELAY="0.3"),
    )
    try:
        _kill_worker_mid_evaluation(proc, log, "sbo.evaluators.worker", after_started=4)
        _, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0, stderr[-3000:]
    recs = records(out / "store.sqlite")
    assert len(recs) == 1 + 8 + 2 and all(r[7] == "ok" for r in recs)
    started, finished = calls(log)
    assert started == finished + 1  # exactly the killed evaluation was re-run


@pytest.mark.slow
def test_dask_worker_lost_during_a_run_slow(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    args = ["--problem", "faults:SlowQuadratic", "--initial", "12", "--iterations", "2"]
    proc = popen(
        optimize(out, *args, "--workers", "2", "--dask", "local"),
        env=env(SBO_CALL_LOG=str(log), SBO_TEST_DELAY="0.5"),
    )
    try:
        _kill_worker_mid_evaluation(proc, log, "spawn_main", after_started=3)
        _, stderr = proc.communicate(timeout=300)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0, stderr[-3000:]
    recs = records(out / "store.sqlite")
    assert len(recs) == 1 + 12 + 2
    assert all(r[7] == "ok" for r in recs), [r[8] for r in recs if r[7] != "ok"]


# ------------------------------------------------------------------------ concurrent writers


def test_second_optimisation_on_the_same_store_is_refused(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    args = ["--problem", "faults:SlowQuadratic", "--initial", "4", "--iterations", "1"]
    first = popen(optimize(out, *args), env=env(SBO_CALL_LOG=str(log), SBO_TEST_DELAY="1.0"))
    try:
        deadline = time.monotonic() + 120
        while calls(log)[1] < 1:
            assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
            time.sleep(0.02)
        for x in ([], ["--resume"], ["--overwrite"]):  # in-process: refused within milliseconds
            second = optimize_in_process(optimize(out, *args, *x)[3:])
            assert_clean_usage_error(second, "in use by another optimisation", "pid")
        assert first.poll() is None, "first run ended too early for this test to mean anything"
        _, stderr = first.communicate(timeout=300)
    finally:
        first.kill()
        first.wait()
    assert first.returncode == 0, stderr[-3000:]
    assert len(records(out / "store.sqlite")) == 1 + 4 + 1
    assert integrity(out / "store.sqlite") == "ok"


@pytest.mark.slow
def test_two_runs_share_one_store_file_safely_slow(tmp_path):
    store = tmp_path / "shared.sqlite"
    args = ["--problem", "faults:SlowQuadratic", "--initial", "6", "--iterations", "1", "--store"]
    procs = [
        popen(
            optimize(
                tmp_path / f"out{i}", *args, str(store), "--run-id", f"r{i}", "--seed", str(i)
            ),
            env=env(SBO_TEST_DELAY="0.05"),
        )
        for i in range(2)
    ]
    for p in procs:
        _, stderr = p.communicate(timeout=300)
        assert p.returncode == 0, stderr[-3000:]
    for i in range(2):
        recs = records(store, f"r{i}")
        assert len(recs) == 1 + 6 + 1 and [r[0] for r in recs] == list(range(8))
        assert {r[4] for r in recs} == {i}
    assert integrity(store) == "ok"


# -------------------------------------------------------------------------- incompatible stores


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "out"
    res = run(optimize(out, "--problem", "quadratic", "--initial", "6", "--iterations", "1"))
    assert res.returncode == 0, res.stderr[-3000:]
    return out


@pytest.mark.parametrize(
    ("change", "needles"),
    [
        (["--problem", "branin", "--initial", "6"], ["bounds", "[-1.0, 1.0]", "[-5.0, 10.0]"]),
        (["--problem", "quadratic", "--initial", "9"], ["different configuration", "n_initial"]),
    ],
)
def test_resume_with_incompatible_configuration_is_refused(finished_run, change, needles):
    before = records(finished_run / "store.sqlite")
    res = optimize_in_process(
        ["--out", finished_run, *FAST, *change, "--iterations", "3", "--resume"]
    )
    assert_clean_usage_error(res, *needles)
    assert records(finished_run / "store.sqlite") == before


def test_resume_of_a_missing_store_is_refused(tmp_path):
    res = optimize_in_process(
        optimize(tmp_path / "nothing", "--problem", "quadratic", "--resume")[3:]
    )
    assert_clean_usage_error(res, "does not exist")


# ------------------------------------------------------------------------- disk full / read-only


def _fsize_limit(n: int):
    def setup() -> None:  # pragma: no cover - runs in the child
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (n, n))

    return setup


def test_full_disk_is_refused_before_any_simulation(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    res = run(
        optimize(out, "--problem", "faults:SlowQuadratic", "--initial", "4", "--iterations", "1"),
        env=env(SBO_CALL_LOG=str(log)),
        preexec_fn=_fsize_limit(0),
    )
    assert_clean_usage_error(res, "disk full")
    assert calls(log) == (0, 0)


def test_disk_full_mid_run_is_clear_and_resumable(tmp_path):
    out, log = tmp_path / "out", tmp_path / "calls.log"
    args = ["--problem", "faults:SlowQuadratic", "--initial", "32", "--iterations", "1"]
    res = run(
        optimize(out, *args),
        env=env(SBO_CALL_LOG=str(log), SBO_TEST_DELAY="0"),
        preexec_fn=_fsize_limit(250_000),
    )
    text = res.stderr + res.stdout
    assert res.returncode != 0 and "Traceback" not in text, text[-3000:]
    assert "disk full" in text.lower(), text[-3000:]
    kept = records(out / "store.sqlite")
    assert 0 < len(kept) < 33
    assert integrity(out / "store.sqlite") == "ok"
    res = run(optimize(out, *args, "--resume"), env=env(SBO_TEST_DELAY="0"))
    assert res.returncode == 0, res.stderr[-3000:]
    assert records(out / "store.sqlite")[: len(kept)] == kept


@pytest.mark.parametrize(
    "where",
    ["/proc/sbo-readonly/out", "FILE"],
)
def test_unwritable_output_directory_is_refused_before_work(tmp_path, where):
    if where == "FILE":
        (tmp_path / "afile").write_text("x")
        where = str(tmp_path / "afile" / "out")
    res = optimize_in_process(optimize(Path(where), "--problem", "quadratic", "--initial", "4")[3:])
    assert_clean_usage_error(res, where.split("/")[1])


def test_unwritable_store_location_is_refused_before_work(tmp_path):
    res = optimize_in_process(
        optimize(tmp_path / "out", "--problem", "quadratic", "--store", "/proc/sbo-ro/s.sqlite")[3:]
    )
    assert_clean_usage_error(res, "/proc/sbo-ro")
    assert not (tmp_path / "out" / "results.json").exists()


def test_store_that_is_not_a_database_is_refused(tmp_path):
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"\x00garbage" * 512)
    res = optimize_in_process(
        optimize(tmp_path / "out", "--problem", "quadratic", "--store", str(junk))[3:]
    )
    assert_clean_usage_error(res, "not a valid SQLite store")
    sqlite3.connect(":memory:").close()
