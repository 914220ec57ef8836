"""Every baseline method resumes exactly after kill -9 (as the surrogate does, tests/sbo/test_cli.py).

The problem is a user callable that sleeps per call (so the run can be killed between queries)
and fails in a region of the box (so the replayed failures matter)."""

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sbo.methods import METHODS
from sbo.optimize import main

ROOT = Path(__file__).resolve().parents[2]
SIM = """import time

def sim(x):
    time.sleep(0.25)
    if x["a"] > 0.6:
        raise RuntimeError("failing region a > 0.6")
    return {"y": (x["a"] - 0.3) ** 2 + (x["b"] + 0.2) ** 2}
"""
FAST_GP = "num_restarts = 2\nraw_samples = 32\nmaxiter = 30\n"
OPTIONS = {
    "botorch": FAST_GP,
    "botorch-exclude": FAST_GP,
    "botorch-constrained": FAST_GP,
    "botorch-composite": FAST_GP + "mc_samples = 16\n",
}
#: HEBO takes ~5 s per proposal; the legacy variants (botorch, botorch-exclude, cmaes) share
#: their resume path with botorch-constrained and cmaes-resample: their kill tests are slow-suite
_SLOW = ("hebo", "botorch", "botorch-exclude", "cmaes")
NAMES = [
    pytest.param(m, marks=pytest.mark.slow) if m in _SLOW else m
    for m in METHODS
    if m != "surrogate"  # its kill test: tests/sbo/test_cli.py
]


def count(path, where=""):
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    except sqlite3.Error:  # not created yet
        return 0
    try:
        return con.execute(f"select count(*) from evaluations {where}").fetchone()[0]
    except sqlite3.Error:
        return 0
    finally:
        con.close()


def decisions(path):
    d = json.loads(Path(path).read_text())
    for h in d["history"]:
        for k in ("train_s", "search_s", "simulate_s", "tune_s"):
            h.pop(k)
    return d


@pytest.mark.parametrize("name", NAMES)
def test_kill_9_then_resume_equals_uninterrupted(tmp_path, monkeypatch, name):
    if name == "hebo":
        pytest.importorskip("hebo")
    mod = f"killsim_{name.replace('-', '_')}"
    (tmp_path / f"{mod}.py").write_text(SIM)
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[run]\nproblem = "{mod}:sim"\nmethod = "{name}"\nquiet = true\n'
        '[problem]\ninputs = {a = [-1.0, 1.0], b = [-1.0, 1.0]}\noutputs = ["y"]\n'
        "[objective]\ntargets = {y = 0.0}\n[stop]\npatience = 0\nrepeat_tol = 0.0\n"
        + (f"[method]\n{OPTIONS[name]}" if name in OPTIONS else "")
    )
    args = ["--config", str(cfg), "--initial", "6", "--iterations", "6"]
    monkeypatch.syspath_prepend(str(tmp_path))
    ref = tmp_path / "ref"
    assert main([*args, "--out", str(ref)]) == 0

    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(tmp_path))
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    out = tmp_path / "cut"
    proc = subprocess.Popen(
        [*cmd, "--out", str(out)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline, n = time.time() + 120, 0
    while time.time() < deadline and proc.poll() is None:  # kill during the queries
        n = count(out / "store.sqlite", "where key like 'baseline/%'")
        if n >= 2:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it was killed"
    assert n >= 2 and not (out / "results.json").exists()
    n_ref = count(ref / "store.sqlite")
    assert count(out / "store.sqlite") < n_ref
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert decisions(out / "results.json") == decisions(ref / "results.json")
    assert count(out / "store.sqlite") == n_ref
    assert decisions(ref / "results.json")["method"]["name"] == name
