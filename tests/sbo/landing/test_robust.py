"""Robust landing design on the real twin: N = 1 without dispersion is the still-air objective,
every query flies the same draws, and kill -9 during ``--robust`` then ``--resume`` is exact."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sbo.landing import LandingProblem, RobustLandingProblem, landing_objective
from sbo.landing.robust_config import RobustConfig
from tests.sbo.landing.store_rows import count_rows, strip_times

twin = pytest.importorskip("twin")
from twin.dispersions import Dispersions  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def base():
    return LandingProblem()


def test_one_undispersed_flight_is_the_still_air_objective(base):
    still = base.evaluate(base.nominal)
    assert still.ok
    for statistic in ("mean", "mean_std", "cvar"):
        robust = RobustLandingProblem(
            base, Dispersions.none(), RobustConfig(n=1, statistic=statistic)
        )
        out = robust.evaluate(base.nominal)
        assert out.ok
        assert out.y[0] == landing_objective()(np.asarray(still.y))  # bit-identical


def test_every_query_flies_the_same_draws(base, monkeypatch):
    seen: list = []
    real = twin.fly

    def spy(reference, vehicle=None, disturbances=None, **kw):
        seen.append((vehicle, disturbances))
        return real(reference, vehicle=vehicle, disturbances=disturbances, **kw)

    monkeypatch.setattr(twin, "fly", spy)
    robust = RobustLandingProblem(base, Dispersions.default("light"), RobustConfig(n=3, seed=5))
    other = base.nominal.copy()
    other[0] = base.nominal[0] + 10.0  # other i-loads (qbar 315 psf: ALIP solves it)
    flight = robust.member_problem()
    for x in (base.nominal, other):
        for j in range(3):
            flight.evaluate(np.array(robust.member_inputs(x, j)))
    first, second = seen[:3], seen[3:]
    assert len(second) == 3
    for (v1, d1), (v2, d2) in zip(first, second, strict=True):
        assert v1 == v2  # same weight, CG and aero scales
        assert (d1.headwind_kt, d1.crosswind_kt, d1.seed) == (
            d2.headwind_kt,
            d2.crosswind_kt,
            d2.seed,
        )
    assert len({d.seed for _, d in first}) == 3  # three different days


def test_the_flights_are_stored_in_the_run_flights(base):
    from sbo.evaluators.expansion import member_run_id

    robust = RobustLandingProblem(base, Dispersions.none(), RobustConfig(n=2))
    assert member_run_id("default", robust) == "default/flights"  # the stores' run id


@pytest.mark.slow
def test_robust_kill_9_then_resume_equals_uninterrupted(tmp_path):
    args = [
        "--robust", "3", "--initial", "6", "--iterations", "3", "--trials", "0",
        "--starts", "8", "--steps", "40", "--workers", "2", "--quiet",
    ]  # fmt: skip
    cfg = tmp_path / "robust.toml"
    cfg.write_text('[robust]\nturbulence = "light"\nseed = 3\n')
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.optimize", "--config", str(cfg), *args]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    assert (ref / "flights.csv").exists()
    flights = "run_id = 'default/flights'"
    n_flights = count_rows(ref / "store.sqlite", flights)
    simulated = "run_id = 'default' and source != 'screen'"  # ALIP-screened points fly nothing
    assert n_flights == 3 * count_rows(ref / "store.sqlite", simulated)

    out = tmp_path / "cut"
    proc = subprocess.Popen(
        [*cmd, "--out", str(out)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.time() + 300
    n = 0
    while time.time() < deadline and proc.poll() is None:  # kill inside the iterations' flights
        n = count_rows(out / "store.sqlite", f"{flights} and key like 'iter/%/draw/%'")
        if n >= 1:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it was killed"
    assert n >= 1 and not (out / "results.json").exists()
    assert count_rows(out / "store.sqlite", flights) < n_flights
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    a = strip_times(json.loads((ref / "results.json").read_text()))
    b = strip_times(json.loads((out / "results.json").read_text()))
    assert a == b
    assert count_rows(out / "store.sqlite", flights) == n_flights  # none repeated, none lost


def test_a_robust_query_is_screened_by_alip_like_a_single_flight(base):
    """The robust problem's screen is the still-air problem's (ALIP plans every member the
    same way): a rejected query fails in every member flight."""
    robust = RobustLandingProblem(base, Dispersions.default("light"), RobustConfig(n=2, seed=1))
    assert robust.screen(base.nominal) is None
    rng = np.random.default_rng(0)
    for _ in range(40):
        x = base.bounds[:, 0] + rng.random(len(base.bounds)) * np.ptp(base.bounds, 1)
        reason = robust.screen(x)
        assert reason == base.screen(x)
        if reason is not None:
            out = robust.evaluate(x)
            assert out.status == "infeasible" and not out.ok, (out.status, out.reason)
            return
    pytest.fail("no ALIP-infeasible i-loads in 40 samples (about 2/3 of the box is)")
