"""The landing problem end to end with a small budget (skipped until alip and twin are importable)."""

import json

import pytest

from sbo.config import LoopConfig, SearchConfig, StopConfig, TuningConfig
from sbo.problem import STATUSES


def _available():
    try:
        import alip
        import twin

        return hasattr(twin, "fly") and hasattr(alip, "solve")
    except ImportError:
        return False


pytestmark = pytest.mark.skipif(not _available(), reason="alip/twin not available yet")


def test_small_budget_beats_nominal():
    from sbo.evaluator import SerialEvaluator
    from sbo.landing import LandingProblem
    from sbo.loop import Loop

    p = LandingProblem()
    cfg = LoopConfig(
        n_initial=64,
        max_iterations=4,
        tuning=TuningConfig(n_trials=0),
        search=SearchConfig(starts=32, steps=150),
        stop=StopConfig(tolerances=dict(p.default_tolerances), patience=0),
    )
    res = Loop(p, config=cfg, evaluator=SerialEvaluator()).run()
    assert res.nominal.status == "ok", res.nominal.reason
    assert res.best.loss < res.nominal.loss
    statuses = {h.status for h in res.history}
    assert statuses <= set(STATUSES)


def test_cli_aero_perturbation(tmp_path):
    from sbo.optimize import main

    out = tmp_path / "o"
    argv = [
        "--aero",
        "drag=1.11,lift=0.99,pitch_moment=1.13",
        "--initial",
        "8",
        "--iterations",
        "1",
        "--trials",
        "0",
        "--starts",
        "8",
        "--steps",
        "20",
        "--quiet",
        "--out",
        str(out),
    ]
    assert main(argv) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["n_evaluations"] >= 9
    assert main([*argv[:2], "--out", str(tmp_path / "x"), "--aero", "drag=abc"]) == 2


def test_simulation_version_is_stable_and_in_the_fingerprint():
    from sbo.landing import LandingProblem, simulation_version

    v = simulation_version()
    assert len(v) == 16 and v == simulation_version()
    assert LandingProblem().fingerprint_extra()["simulation_version"] == v
