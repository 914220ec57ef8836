"""Every baseline method, and the ensemble with batches in flight, resumes exactly after kill -9
(as the surrogate does, tests/sbo/landing/test_optimize_cli.py).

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

ROOT = Path(__file__).resolve().parents[3]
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
    "turbo": "n_candidates = 256\n",
    "scbo": "n_candidates = 256\n",
    # the GP for 3 queries, then the ensemble: a kill in the GP phase, resumed through the switch
    "hybrid": "switch = 3\ngp_num_restarts = 2\ngp_raw_samples = 32\ngp_maxiter = 30\n"
    "gp_mc_samples = 16\nmembers = 4\nwidth = 16\nepochs = 60\nstarts = 16\nsteps = 30\n",
}
#: HEBO takes ~5 s per proposal; the legacy variants (botorch, botorch-exclude, cmaes) share
#: their resume path with botorch-constrained and cmaes-resample: their kill tests are slow-suite
#: scbo shares turbo's resume path (the region replayed from the told data; ~30 s per kill test)
_SLOW = ("hebo", "hebo-constrained", "botorch", "botorch-exclude", "cmaes", "scbo")
NAMES = [
    pytest.param(m, marks=pytest.mark.slow) if m in _SLOW else m
    for m in METHODS
    if m
    not in (
        "surrogate",
        "ensemble",
    )  # their kill tests: tests/sbo/landing/test_optimize_cli.py, below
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


def rows(path):
    """Every stored evaluation's key, inputs, outputs and status, by key."""
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        q = "select key, inputs, outputs, status from evaluations order by key"
        return con.execute(q).fetchall()
    finally:
        con.close()


def decisions(path):
    d = json.loads(Path(path).read_text())
    for h in d["history"]:
        for k in ("train_s", "search_s", "simulate_s", "tune_s"):
            h.pop(k)
    return d


def write_config(tmp_path, name, method_options=""):
    mod = f"killsim_{name.replace('-', '_')}"
    (tmp_path / f"{mod}.py").write_text(SIM)
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[run]\nproblem = "{mod}:sim"\nmethod = "{name}"\nquiet = true\n'
        '[problem]\ninputs = {a = [-1.0, 1.0], b = [-1.0, 1.0]}\noutputs = ["y"]\n'
        "[objective]\ntargets = {y = 0.0}\n[stop]\npatience = 0\nrepeat_tol = 0.0\n"
        + (f"[method]\n{method_options}" if method_options else "")
    )
    return cfg


def kill_9_when(cmd, out, env, query_like, ready, poll_s):
    """Start ``cmd --out out``, SIGKILL it once ``ready(n)`` holds for the number ``n`` of stored
    queries whose key is ``like query_like``; return ``n`` (asserts the kill came first)."""
    proc = subprocess.Popen(
        [*cmd, "--out", str(out)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline, n = time.time() + 120, 0
    while time.time() < deadline and proc.poll() is None:
        n = count(out / "store.sqlite", f"where key like '{query_like}'")
        if ready(n):
            break
        time.sleep(poll_s)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it was killed"
    return n


@pytest.mark.parametrize("name", NAMES)
def test_kill_9_then_resume_equals_uninterrupted(tmp_path, monkeypatch, name):
    if name.startswith("hebo"):
        pytest.importorskip("hebo")
    cfg = write_config(tmp_path, name, OPTIONS.get(name, ""))
    args = ["--config", str(cfg), "--initial", "6", "--iterations", "6"]
    monkeypatch.syspath_prepend(str(tmp_path))
    ref = tmp_path / "ref"
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(tmp_path))
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    # the reference runs in the same environment as the cut run (one BLAS/torch thread): with a
    # different thread count, reductions can round differently and a GP-based method (HEBO) then
    # occasionally proposes differently (seen once in 2 runs of the slow suite)
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)

    out = tmp_path / "cut"
    n = kill_9_when(cmd, out, env, "baseline/%", lambda n: n >= 2, 0.02)  # during the queries
    assert n >= 2 and not (out / "results.json").exists()
    n_ref = count(ref / "store.sqlite")
    assert count(out / "store.sqlite") < n_ref
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert decisions(out / "results.json") == decisions(ref / "results.json")
    assert count(out / "store.sqlite") == n_ref
    assert decisions(ref / "results.json")["method"]["name"] == name


def test_ensemble_kill_9_with_a_batch_in_flight_then_resume_equals_uninterrupted(
    tmp_path, monkeypatch
):
    """``--method ensemble --batch 4 --workers 2``: killed while a batch of 4 is being simulated
    (2 workers: some of its queries stored, the others in flight), the resumed run re-proposes
    the same batch, simulates only its missing queries and ends with the uninterrupted run's
    records and results."""
    fast = "members = 4\nwidth = 16\nepochs = 60\nstarts = 16\nsteps = 30\n"
    cfg = write_config(tmp_path, "ensemble", fast)
    args = ["--config", str(cfg), "--initial", "6", "--iterations", "3", "--batch", "4"]
    args += ["--workers", "2"]
    monkeypatch.syspath_prepend(str(tmp_path))
    ref = tmp_path / "ref"
    assert main([*args, "--out", str(ref)]) == 0

    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(tmp_path))
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    out = tmp_path / "cut"
    n = kill_9_when(cmd, out, env, "ensemble/q4/%", lambda n: n >= 2 and n % 4, 0.01)  # in a batch
    assert n % 4 and not (out / "results.json").exists()
    n_ref = count(ref / "store.sqlite")
    assert n_ref == 1 + 6 + 4 * 3 and count(out / "store.sqlite") < n_ref
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert decisions(out / "results.json") == decisions(ref / "results.json")
    assert count(out / "store.sqlite") == n_ref
    assert rows(out / "store.sqlite") == rows(ref / "store.sqlite")
    res = decisions(ref / "results.json")
    assert res["method"]["name"] == "ensemble" and res["iterations"] == 3


@pytest.mark.parametrize(
    "name", ["ensemble", pytest.param("surrogate", marks=pytest.mark.slow)]
)  # the surrogate's lanes share the ensemble's path; its kill test (with tuning) is slow-suite
def test_async_kill_9_with_proposals_in_flight_then_resume_equals_uninterrupted(
    tmp_path, monkeypatch, name
):
    """``--async 2 --workers 2``: killed while the lanes compute proposals (some queries told),
    the resumed run computes the missing proposals from the same information sets and ends with
    the uninterrupted run's records and results."""
    fast = "members = 4\nwidth = 16\nepochs = 60\nstarts = 16\nsteps = 30\n"
    cfg = write_config(tmp_path, name, fast if name == "ensemble" else "")
    args = ["--config", str(cfg), "--initial", "6", "--iterations", "6", "--workers", "2"]
    args += ["--async", "2"] + (["--trials", "2", "--starts", "8"] if name == "surrogate" else [])
    monkeypatch.syspath_prepend(str(tmp_path))
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(tmp_path))
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    like = "ensemble/q1/%" if name == "ensemble" else "iter/%"
    out = tmp_path / "cut"
    n = kill_9_when(cmd, out, env, like, lambda n: n >= 2, 0.02)
    assert 2 <= n < 6 and not (out / "results.json").exists()
    n_ref = count(ref / "store.sqlite")
    assert n_ref == 1 + 6 + 6 and count(out / "store.sqlite") < n_ref
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert decisions(out / "results.json") == decisions(ref / "results.json")
    assert rows(out / "store.sqlite") == rows(ref / "store.sqlite")


SCREENED_SIM = """import time

import numpy as np

from sbo.problems.protocol import Outcome


class Sim:
    \"\"\"The kill test's simulation with a known infeasible region a + b > 0.4 and its screen.\"\"\"

    input_names = ("a", "b")
    bounds = np.array([[-1.0, 1.0], [-1.0, 1.0]])
    output_names = ("y",)
    problem_id = "killsim-screened"

    def screen(self, x):
        return f"known region a + b = {x[0] + x[1]:.3f} > 0.4" if x[0] + x[1] > 0.4 else None

    def evaluate(self, x):
        time.sleep(0.25)
        if self.screen(x):
            return Outcome.failure("infeasible", self.screen(x))
        if x[0] > 0.6:
            return Outcome.failure("error", "failing region a > 0.6")
        return Outcome(((x[0] - 0.3) ** 2 + (x[1] + 0.2) ** 2,))
"""


@pytest.mark.parametrize(
    "name",
    [
        "sobol",
        "surrogate",
        "ensemble",
        pytest.param("turbo", marks=pytest.mark.slow),  # ~40 s each
        pytest.param("scbo", marks=pytest.mark.slow),
        pytest.param("botorch-constrained", marks=pytest.mark.slow),
    ],
)
def test_kill_9_with_screening_then_resume_equals_uninterrupted(tmp_path, name):
    """With a problem that screens, a run killed during its queries and resumed has the
    uninterrupted run's records (screened ones included, replayed from the store) and results."""
    mod = f"killscreen_{name.replace('-', '_')}"
    (tmp_path / f"{mod}.py").write_text(SCREENED_SIM)
    opts = OPTIONS.get(name, "")
    if name == "ensemble":
        opts = "members = 4\nwidth = 16\nepochs = 60\nstarts = 16\nsteps = 30\n"
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        f'[run]\nproblem = "{mod}:Sim"\nmethod = "{name}"\nquiet = true\n'
        "[objective]\ntargets = {y = 0.0}\n[stop]\npatience = 0\nrepeat_tol = 0.0\n"
        + (f"[method]\n{opts}" if opts else "")
    )
    args = ["--config", str(cfg), "--initial", "6", "--iterations", "6", "--trials", "0"]
    args += ["--starts", "16", "--steps", "60"]
    env = dict(os.environ, OMP_NUM_THREADS="1", PYTHONPATH=str(tmp_path))
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    res = decisions(ref / "results.json")
    n_screen = count(ref / "store.sqlite", "where source = 'screen'")
    assert res["n_screened"] == n_screen > 0 and res["iterations"] == 6
    assert count(ref / "store.sqlite", "where source != 'screen' and status = 'infeasible'") == 0

    out = tmp_path / "cut"
    like = {"surrogate": "iter/%", "ensemble": "ensemble/%"}.get(name, "baseline/%")
    n = kill_9_when(cmd, out, env, like, lambda n: n >= 2, 0.02)
    assert n >= 2 and not (out / "results.json").exists()
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert decisions(out / "results.json") == res
    assert rows(out / "store.sqlite") == rows(ref / "store.sqlite")
