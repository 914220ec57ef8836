"""Run the three command lines as subprocesses, and read stores without locking them."""

from __future__ import annotations

import json
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

#: the real command line; the test problems of :mod:`faults` are reached as ``faults:<Class>``
OPTIMIZE = [sys.executable, "-m", "sbo.optimize"]

#: small, fast budget for analytic problems
FAST = ["--trials", "0", "--starts", "8", "--steps", "30", "--quiet"]


def env(**extra: str) -> dict[str, str]:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join([str(HERE), str(ROOT), e.get("PYTHONPATH", "")])
    e.setdefault("OMP_NUM_THREADS", "1")
    e.update(extra)
    return e


def run(cmd: list[str], timeout: float = 300, **kw) -> subprocess.CompletedProcess:
    kw.setdefault("env", env())
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT, **kw)


def popen(cmd: list[str], **kw) -> subprocess.Popen:
    kw.setdefault("env", env())
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, **kw
    )


def records(store: Path, run_id: str = "default") -> list[tuple]:
    """``(seq, key, iteration, source, seed, inputs, outputs, status, reason)`` in seq order."""
    if not store.exists():
        return []
    conn = sqlite3.connect(f"file:{store}?mode=ro", uri=True, timeout=30)
    try:
        rows = conn.execute(
            "SELECT seq, key, iteration, source, seed, inputs, outputs, status, reason "
            "FROM evaluations WHERE run_id=? ORDER BY seq",
            (run_id,),
        ).fetchall()
    except sqlite3.OperationalError:  # not created yet
        return []
    finally:
        conn.close()
    return rows


def integrity(store: Path) -> str:
    conn = sqlite3.connect(store)
    try:
        return conn.execute("PRAGMA integrity_check").fetchone()[0]
    finally:
        conn.close()


def results(out: Path) -> dict:
    """results.json without wall-clock fields (anything named ``*_s``)."""

    def strip(v):
        if isinstance(v, dict):
            return {k: strip(x) for k, x in v.items() if not k.endswith("_s")}
        if isinstance(v, list):
            return [strip(x) for x in v]
        return v

    return strip(json.loads((out / "results.json").read_text()))


def calls(log: Path) -> tuple[int, int]:
    """(started, finished) simulation calls in a ``$SBO_CALL_LOG`` file."""
    if not log.exists():
        return 0, 0
    lines = log.read_text().splitlines()
    return sum(ln.startswith("start") for ln in lines), sum(ln.startswith("end") for ln in lines)


def assert_clean_usage_error(res: subprocess.CompletedProcess, *needles: str) -> None:
    """Exit 2, no traceback, a message containing every needle (case-insensitive)."""
    text = res.stderr + res.stdout
    assert res.returncode == 2, f"exit {res.returncode}\n{text[-3000:]}"
    assert "Traceback" not in text, text[-3000:]
    for n in needles:
        assert n.lower() in text.lower(), f"{n!r} not in:\n{text[-3000:]}"


def optimize_in_process(argv: list[str]) -> subprocess.CompletedProcess:
    """``sbo.optimize.main(argv)`` in this process (no interpreter start-up: for fast checks of
    refusals that happen before any work)."""
    import contextlib
    import io
    import traceback

    from sbo.optimize import main

    out, err = io.StringIO(), io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except Exception:
        err.write(traceback.format_exc())
        code = 1
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())
