"""Determinism across machines: a run does not depend on the CPU's kernels or thread counts.

Each case runs a small surrogate optimisation (landing-like, tuned, searched) in a fresh Python
process with a different environment: OMP/MKL thread counts, worker processes and torch's vector
ISA (``ATEN_CPU_CAPABILITY``: what an AVX-512, an AVX2 and an old CPU would pick). With the
portable kernels of :mod:`sbo.numerics` the stores and results are bit-identical. The native case
shows the check is sensitive: without the pin, the ISA alone changes the run.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sbo.numerics import PORTABLE_ENV, kernel_state, pin_kernels

ROOT = Path(__file__).resolve().parents[2]

# pins like sbo.optimize's main(), then a run through the public API; prints what it computed
DRIVER = """
import dataclasses, json, sys
from sbo.numerics import kernel_state, pin_kernels
pin_kernels()
from sbo.config import LoopConfig
from sbo.evaluators import make_evaluator
from sbo.landing.standin import get_problem
from sbo.methods.surrogate import Loop

problem = get_problem("landing-like")
cfg = LoopConfig(n_initial=16, max_iterations=2, seed=5)
cfg = dataclasses.replace(
    cfg,
    tuning=dataclasses.replace(cfg.tuning, n_trials=2),
    train=dataclasses.replace(cfg.train, max_epochs=40),
    search=dataclasses.replace(cfg.search, starts=8, steps=40),
)
workers = int(sys.argv[1])
with make_evaluator(workers=workers) as ev:
    loop = Loop(problem, problem.default_objective(), cfg, evaluator=ev)
    res = loop.run()
    digest = loop.store.digest()
print(json.dumps({"digest": digest, "best": repr(res.best.loss), "key": res.best.key,
                  "iterations": res.iterations, "kernels": kernel_state()}))
"""


def _cpu_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    return {f for line in text.splitlines() if line.startswith("flags") for f in line.split()}


def _run(tmp_path: Path, env: dict[str, str], workers: int = 1) -> dict:
    base = {k: v for k, v in os.environ.items() if k not in (*PORTABLE_ENV, "SBO_KERNELS")}
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, str(workers)],
        env={**base, "PYTHONPATH": str(ROOT), **env},
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.skipif("avx2" not in _cpu_flags(), reason="the portable kernels need an AVX2 CPU")
def test_runs_are_identical_across_isa_thread_counts_and_workers(tmp_path):
    native_isa = "avx512" if "avx512f" in _cpu_flags() else "avx2"
    a = _run(tmp_path, {"OMP_NUM_THREADS": "1", "ATEN_CPU_CAPABILITY": native_isa})
    b = _run(
        tmp_path,
        {"OMP_NUM_THREADS": "2", "MKL_NUM_THREADS": "2", "ATEN_CPU_CAPABILITY": "default"},
        workers=2,
    )
    assert a["kernels"]["portable"] and b["kernels"]["portable"]
    assert a["kernels"]["cpu_capability"] == b["kernels"]["cpu_capability"] == "AVX2"
    assert (a["digest"], a["best"], a["key"]) == (b["digest"], b["best"], b["key"])
    assert a["iterations"] == b["iterations"] == 2
    # without the pin, the vector ISA alone (AVX2 vs the scalar kernels) changes the run
    c = _run(tmp_path, {"SBO_KERNELS": "native", "ATEN_CPU_CAPABILITY": "default"})
    assert c["kernels"] == {
        "kernels": "native",
        "cpu_capability": "DEFAULT",
        "mkl_cbwr": None,
        "portable": False,
    }
    assert c["digest"] != a["digest"]


def test_pin_kernels_sets_the_portable_env_and_native_opts_out(monkeypatch):
    env = {"ATEN_CPU_CAPABILITY": "avx512", "MKL_CBWR": "AUTO"}
    assert pin_kernels(env) is True
    assert env["MKL_CBWR"] == "COMPATIBLE"
    if env.get("ATEN_CPU_CAPABILITY") != "avx512":  # x86-64 only
        assert env["ATEN_CPU_CAPABILITY"] == "avx2"
    native = {"SBO_KERNELS": "native", "MKL_CBWR": "AUTO"}
    assert pin_kernels(native) is False and native["MKL_CBWR"] == "AUTO"
    monkeypatch.setenv("SBO_KERNELS", "native")
    assert kernel_state()["portable"] is False


@pytest.mark.parametrize("mode", ["portable", "native"])
def test_kernel_state_is_json_ready(monkeypatch, mode):
    monkeypatch.setenv("SBO_KERNELS", mode)
    state = kernel_state()
    assert set(state) == {"kernels", "cpu_capability", "mkl_cbwr", "portable"}
    assert state["kernels"] == mode
    assert json.loads(json.dumps(state)) == state
