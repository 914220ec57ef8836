"""Contract and fault tests of :class:`sbo.store.store.Store` (durability, locking, compatibility)."""

from __future__ import annotations

import csv
import math
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sbo.problems.protocol import Outcome
from sbo.store.export import export_csv, export_parquet
from sbo.store.keys import initial_key
from sbo.store.store import (
    MEMORY,
    DuplicateKeyError,
    EvaluationRecord,
    IncompatibleStoreError,
    Store,
    StoreError,
    StoreLockedError,
    fingerprint_diff,
)

FP = {
    "problem": "tests.quadratic",
    "input_names": ["a", "b"],
    "bounds": [[0.0, 1.0], [-2.0, 2.0]],
    "output_names": ["y"],
}


def rec(i: int, run_id: str = "default", **kw) -> EvaluationRecord:
    base = dict(
        key=initial_key(i),
        run_id=run_id,
        iteration=-1,
        source="initial",
        seed=7,
        inputs=(0.1 * i, 1.0 / 3.0),
        outputs=(i + 0.2,),
        status="ok",
        reason="",
        wall_s=0.01,
    )
    base.update(kw)
    return EvaluationRecord(**base)


def child(code: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=60,
        **kw,
    )


def integrity(path: Path) -> str:
    conn = sqlite3.connect(path)
    try:
        return conn.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        conn.close()


# ------------------------------------------------------------------------------------- basics


def test_roundtrip_seq_order_and_exact_floats(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path, fingerprint=FP) as store:
        added = [store.add(rec(i)) for i in range(5)]
        added.append(
            store.add(rec(9, outputs=(math.nan,), status="diverged", reason="nan", wall_s=1.5))
        )
        added.append(store.add(rec(10, outputs=None, status="error", reason="boom")))
        assert [r.seq for r in added] == list(range(7))
        assert repr(store.records()) == repr(added)  # repr: nan != nan
        assert len(store) == 7 and "initial/000003" in store and "nope" not in store
        assert store.get("initial/000004") == added[4]
        assert store.get("missing") is None
    with Store(path, fingerprint=FP, create=False) as store:
        again = store.records()
    assert [r.key for r in again] == [r.key for r in added]
    assert again[3].inputs == (0.1 * 3, 1.0 / 3.0)  # bit-exact
    assert math.isnan(again[5].outputs[0]) and again[5].status == "diverged"
    assert again[6].outputs is None and again[6].reason == "boom"
    assert integrity(path) == "ok"


def test_record_validation_and_outcome_roundtrip():
    with pytest.raises(ValueError, match="status"):
        rec(0, status="Weird Status")
    with pytest.raises(ValueError, match="source"):
        rec(0, source="nowhere")
    with pytest.raises(ValueError, match="key"):
        rec(0, key="")
    out = Outcome(y=(1.0, float("nan")), status="ok")
    r = EvaluationRecord.from_outcome("iter/000001", "r", 1, "surrogate", 3, [0.5, 0.25], out)
    assert r.status == "diverged" and not r.ok
    assert r.outcome.status == "diverged"


def test_duplicate_key_refused_and_original_kept(tmp_path):
    with Store(tmp_path / "s.sqlite") as store:
        store.add(rec(1))
        with pytest.raises(DuplicateKeyError, match="initial/000001"):
            store.add(rec(1, outputs=(99.0,)))
        assert store.get("initial/000001").outputs == (1.2,)
        assert len(store) == 1


def test_wrong_run_id_refused(tmp_path):
    with Store(tmp_path / "s.sqlite", run_id="a") as store:
        with pytest.raises(StoreError, match="belongs to run 'b'"):
            store.add(rec(1, run_id="b"))


def test_meta_per_run(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path, run_id="a") as a, Store(path, run_id="b") as b:
        a.put_meta("state", {"iteration": 3, "best": [1.0, 2.5]})
        b.put_meta("state", "other")
        a.put_meta("state", {"iteration": 4})
        assert a.get_meta("state") == {"iteration": 4}
        assert b.get_meta("state") == "other"
        assert a.get_meta("missing", 42) == 42
        with pytest.raises(StoreError, match="JSON"):
            a.put_meta("bad", object())
        with pytest.raises(StoreError, match="finite"):
            a.put_meta("bad", float("nan"))
        assert a.runs() == ["a", "b"]


def test_closed_store_raises_store_error(tmp_path):
    store = Store(tmp_path / "s.sqlite")
    store.close()
    store.close()
    with pytest.raises(StoreError, match="closed"):
        store.records()


# ------------------------------------------------------------------------------------- memory


def test_memory_store_has_the_file_store_semantics(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a memory store must leave no file (database, WAL, lock) behind
    with Store(tmp_path / "f.sqlite", fingerprint=FP) as f, Store(MEMORY, fingerprint=FP) as m:
        assert m.in_memory and not f.in_memory
        for s in (f, m):
            s.add(rec(1))
            s.add(rec(0, outputs=None, status="crashed", reason="boom"))
            s.put_meta("state", {"best": [1.0, 2.5], "t": (1, 2)})
            with pytest.raises(DuplicateKeyError, match="initial/000001"):
                s.add(rec(1))
            with pytest.raises(StoreError, match="JSON-serialisable and finite"):
                s.put_meta("bad", float("nan"))
        assert m.records() == f.records() and [r.seq for r in m.records()] == [0, 1]
        assert m.get_meta("state") == f.get_meta("state") == {"best": [1.0, 2.5], "t": [1, 2]}
        assert m.fingerprint == f.fingerprint == FP and m.digest() == f.digest()
        assert len(m) == 2 and initial_key(0) in m and m.runs() == ["default"]
        assert os.listdir(tmp_path) != [] and not [p for p in os.listdir(tmp_path) if "memory" in p]
    with Store(MEMORY) as a, Store(MEMORY) as b:  # private: two memory stores share nothing
        a.add(rec(0))
        assert len(a) == 1 and len(b) == 0
    m.close()
    with pytest.raises(StoreError, match="closed"):
        m.records()


# ------------------------------------------------------------------------------------- locking


def test_second_opener_same_process_refused_then_free_after_close(tmp_path):
    path = tmp_path / "s.sqlite"
    first = Store(path, run_id="r")
    with pytest.raises(
        StoreLockedError, match=rf"in use by another optimisation \(held by pid {os.getpid()}"
    ):
        Store(path, run_id="r")
    other = Store(path, run_id="other")  # a different run of the same file is fine
    other.close()
    first.close()
    Store(path, run_id="r").close()


def test_second_opener_other_process_refused(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path, run_id="r"):
        res = child(
            f"""
            from sbo.store.store import Store, StoreLockedError
            try:
                Store({str(path)!r}, run_id="r")
            except StoreLockedError as e:
                print("LOCKED", e)
            """
        )
    assert "LOCKED" in res.stdout and "in use by another optimisation" in res.stdout, res.stderr


def test_lock_of_killed_process_does_not_block_resume(tmp_path):
    path = tmp_path / "s.sqlite"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import sys, time
                from sbo.store.store import Store, EvaluationRecord
                s = Store({str(path)!r}, run_id="r")
                s.add(EvaluationRecord("k0", "r", -1, "initial", 0, (1.0,), (2.0,), "ok", "", 0.0))
                print("READY", flush=True)
                time.sleep(60)
                """
            ),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout.readline().strip() == "READY"
        with pytest.raises(StoreLockedError):
            Store(path, run_id="r")
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        proc.kill()
        proc.wait()
    with Store(path, run_id="r", create=False) as store:
        assert [r.key for r in store.records()] == ["k0"]


# ------------------------------------------------------------------------------- compatibility


def test_incompatible_fingerprint_names_every_difference(tmp_path):
    path = tmp_path / "s.sqlite"
    Store(path, fingerprint=FP).close()
    changed = dict(FP, bounds=[[0.0, 1.0], [-3.0, 2.0]], output_names=["y", "z"])
    with pytest.raises(IncompatibleStoreError) as info:
        Store(path, fingerprint=changed)
    msg = str(info.value)
    assert "bounds['b']" in msg and "[-2.0, 2.0]" in msg and "[-3.0, 2.0]" in msg
    assert "output_names" in msg and "'z'" in msg
    assert "bounds['a']" not in msg
    # the refused open did not change the stored run, and the lock was released
    with Store(path, fingerprint=FP) as store:
        assert store.fingerprint == FP


def test_overwrite_clears_only_this_run_and_respects_the_lock(tmp_path):
    path = tmp_path / "s.sqlite"
    with Store(path, run_id="a", fingerprint=FP) as a, Store(path, run_id="b") as b:
        a.add(rec(1, run_id="a"))
        a.put_meta("m", 1)
        b.add(rec(1, run_id="b"))
        with pytest.raises(StoreLockedError):
            Store(path, run_id="a", overwrite=True)
        assert len(a) == 1
    other = dict(FP, bounds=[[5.0, 6.0], [0.0, 1.0]])
    with Store(path, run_id="a", fingerprint=other, overwrite=True) as a:
        assert len(a) == 0 and a.get_meta("m") is None and a.fingerprint == other
    with Store(path, run_id="b", create=False) as b:
        assert len(b) == 1


def test_fingerprint_diff_missing_and_extra_keys():
    diffs = fingerprint_diff({"a": 1, "b": [1, 2]}, {"b": [1, 3], "c": True})
    assert any(d.startswith("a:") and "missing" in d for d in diffs)
    assert any(d.startswith("c:") and "not in the stored run" for d in diffs)
    assert any(d.startswith("b:") for d in diffs)
    assert fingerprint_diff(FP, dict(FP)) == []


def test_resume_requires_existing_store_and_run(tmp_path):
    path = tmp_path / "s.sqlite"
    with pytest.raises(StoreError, match="no store at"):
        Store(path, create=False)
    assert not path.exists()
    Store(path, run_id="a").close()
    with pytest.raises(StoreError, match=r"no run 'b' to resume \(runs: 'a'\)"):
        Store(path, run_id="b", create=False)


def test_not_a_store_refused(tmp_path):
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(StoreError, match="not a valid SQLite store"):
        Store(junk)
    foreign = tmp_path / "foreign.sqlite"
    conn = sqlite3.connect(foreign)
    conn.execute("CREATE TABLE t(x)")
    conn.commit()
    conn.close()
    with pytest.raises(StoreError, match="not an sbo store"):
        Store(foreign)


# ------------------------------------------------------------------------------- disk / perms


def test_disk_full_refused_at_open(tmp_path, monkeypatch):
    with pytest.raises(StoreError, match="disk full"):
        Store(tmp_path / "s.sqlite", min_free_bytes=2**62)
    import shutil

    monkeypatch.setattr(shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10, 10, 1000))
    with pytest.raises(StoreError, match=r"disk full: only 0\.0 MiB free"):
        Store(tmp_path / "t.sqlite")


def test_unwritable_location_refused_at_open(tmp_path):
    with pytest.raises(StoreError, match="cannot create store directory|not writable"):
        Store("/proc/sbo-no-such-dir/store.sqlite")
    with pytest.raises(StoreError, match="is a directory"):
        Store(tmp_path)


def test_read_only_directory_refused_at_open(tmp_path, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    if os.geteuid() == 0:  # root ignores permission bits: emulate what access(2) tells others
        real = os.access
        monkeypatch.setattr(
            os, "access", lambda p, m, **k: False if Path(p) == ro else real(p, m, **k)
        )
    with pytest.raises(StoreError, match=r"store directory .*ro is not writable"):
        Store(ro / "store.sqlite")
    assert os.listdir(ro) == []


def test_disk_full_mid_run_is_clear_and_loses_nothing(tmp_path):
    """RLIMIT_FSIZE makes writes fail like a full disk; acknowledged records survive."""
    path = tmp_path / "s.sqlite"
    res = child(
        f"""
        import resource, signal
        from sbo.store.store import Store, EvaluationRecord, StoreError
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        s = Store({str(path)!r}, run_id="r", min_free_bytes=0)
        resource.setrlimit(resource.RLIMIT_FSIZE, (200_000, 200_000))
        for i in range(100_000):
            try:
                s.add(EvaluationRecord(f"k{{i}}", "r", -1, "initial", 0, (float(i),) * 40,
                                       (1.0,), "ok", "x" * 200, 0.0))
                print("ACK", i, flush=True)
            except StoreError as e:
                print("ERR", e, flush=True)
                break
        """
    )
    acked = [int(line.split()[1]) for line in res.stdout.splitlines() if line.startswith("ACK")]
    err = [line for line in res.stdout.splitlines() if line.startswith("ERR")]
    assert err and "disk full" in err[0], res.stdout[-500:] + res.stderr
    assert acked, res.stderr
    with Store(path, run_id="r", create=False) as store:
        keys = [r.key for r in store.records()]
    assert keys[: len(acked)] == [f"k{i}" for i in acked]
    assert len(keys) <= len(acked) + 1
    assert integrity(path) == "ok"


# --------------------------------------------------------------------------------- crash / load


def test_kill9_during_writes_loses_no_acknowledged_record(tmp_path):
    path = tmp_path / "s.sqlite"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                from sbo.store.store import Store, EvaluationRecord
                s = Store({str(path)!r}, run_id="r")
                i = 0
                while True:
                    s.add(EvaluationRecord(f"k{{i:06d}}", "r", i, "surrogate", 0, (i * 0.1,),
                                           (i * 0.2,), "ok", "", 0.0))
                    print(i, flush=True)
                    i += 1
                """
            ),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    acked = []
    try:
        deadline = time.monotonic() + 30
        while len(acked) < 40 and time.monotonic() < deadline:
            acked.append(int(proc.stdout.readline()))
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        acked += [int(v) for v in proc.stdout.read().split()]
    finally:
        proc.kill()
        proc.wait()
    with Store(path, run_id="r", create=False) as store:
        recs = store.records()
    assert len(acked) >= 40
    assert [r.key for r in recs][: len(acked)] == [f"k{i:06d}" for i in acked]
    assert [r.seq for r in recs] == list(range(len(recs)))
    assert integrity(path) == "ok"


def test_two_processes_sharing_one_file_with_different_runs(tmp_path):
    path = tmp_path / "s.sqlite"
    Store(path).close()
    code = f"""
        import sys
        from sbo.store.store import Store, EvaluationRecord
        run = sys.argv[1]
        with Store({str(path)!r}, run_id=run) as s:
            for i in range(150):
                s.add(EvaluationRecord(f"k{{i}}", run, 0, "surrogate", 0, (i,), (i,), "ok", "", 0.0))
        """
    procs = [
        subprocess.Popen([sys.executable, "-c", textwrap.dedent(code), run], stderr=subprocess.PIPE)
        for run in ("a", "b")
    ]
    for p in procs:
        _, err = p.communicate(timeout=120)
        assert p.returncode == 0, err.decode()
    for run in ("a", "b"):
        with Store(path, run_id=run, create=False) as s:
            assert [r.key for r in s.records()] == [f"k{i}" for i in range(150)]
    assert integrity(path) == "ok"


# ------------------------------------------------------------------------------------ exports


def test_export_csv_roundtrips_floats(tmp_path):
    with Store(tmp_path / "s.sqlite", fingerprint=FP) as store:
        for i in range(3):
            store.add(rec(i))
        store.add(rec(3, outputs=None, status="infeasible", reason="no junction, h_flare"))
        export_csv(store, tmp_path / "e.csv")
        recs = store.records()
    with open(tmp_path / "e.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0])[-3:] == ["x.a", "x.b", "y.y"]
    for row, r in zip(rows, recs, strict=True):
        assert (float(row["x.a"]), float(row["x.b"])) == r.inputs
        assert row["status"] == r.status and row["reason"] == r.reason
    assert rows[3]["y.y"] == ""
    assert not [p for p in os.listdir(tmp_path) if ".tmp-" in p]


def test_export_parquet_optional(tmp_path):
    with Store(tmp_path / "s.sqlite", fingerprint=FP) as store:
        store.add(rec(0))
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            with pytest.raises(StoreError, match="pip install pyarrow"):
                export_parquet(store, tmp_path / "e.parquet")
            assert not (tmp_path / "e.parquet").exists()
        else:  # pragma: no cover - depends on the environment
            export_parquet(store, tmp_path / "e.parquet")
            assert (tmp_path / "e.parquet").stat().st_size > 0


def test_digest_ignores_wall_time_only(tmp_path):
    digests = []
    for name, wall in (("a", 0.1), ("b", 9.0)):
        with Store(tmp_path / f"{name}.sqlite") as s:
            for i in range(4):
                s.add(rec(i, wall_s=wall))
            digests.append(s.digest())
    assert digests[0] == digests[1]
    with Store(tmp_path / "c.sqlite") as s:
        for i in range(4):
            s.add(rec(i, inputs=(0.1 * i + (1e-16 if i == 2 else 0.0), 1.0 / 3.0)))
        assert s.digest() != digests[0]


finite = st.floats(allow_nan=False, allow_infinity=True, width=64)


@settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    xs=st.lists(finite, min_size=1, max_size=13),
    ys=st.one_of(st.none(), st.lists(st.floats(width=64), min_size=1, max_size=3)),
    reason=st.text(max_size=50),
)
def test_any_floats_and_text_roundtrip_exactly(tmp_path, xs, ys, reason):
    path = tmp_path / "h.sqlite"
    with Store(path, run_id="h") as s:
        r = EvaluationRecord(
            f"k{len(s)}", "h", 0, "surrogate", 1, tuple(xs), ys, "error", reason, 0.0
        )
        got = s.get(s.add(r).key)
    assert got.inputs == tuple(xs) or all(
        a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(got.inputs, xs, strict=True)
    )
    if ys is None:
        assert got.outputs is None
    else:
        assert all(
            a == b or (math.isnan(a) and math.isnan(b))
            for a, b in zip(got.outputs, ys, strict=True)
        )
    assert got.reason == reason
