"""--min-flights: the look schedule, the first look's size, bad values, and kill -9 + resume."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sbo.landing.montecarlo.cli import main
from sbo.landing.montecarlo.decide import fly_until_decided, look_sizes, max_looks
from sbo.landing.montecarlo.run import MonteCarloConfig
from sbo.landing.montecarlo.summary import Flight
from sbo.landing.requirements import Requirement, Requirements
from sbo.landing.verdict import per_look_confidence
from tests.sbo.landing.montecarlo.conftest import EASY

ROOT = Path(__file__).resolve().parents[4]
CLEAN = {"sink_rate_fps": 3.0, "horizontal_velocity_kt": 190.0, "keas": 190.0, "downrange_ft": 2000.0,
         "crossrange_ft": 0.0, "nz_max_g": 1.5, "pitch_deg": 8.0}  # fmt: skip
#: This test's own requirements (independent of the defaults' values and of which outputs the
#: Monte Carlo records); ``alpha`` reads a quantity the Monte Carlo does not store.
REQS = Requirements(
    (
        Requirement("sink_rate", "sink_rate_fps", "max",
                    per_weight=((211_000.0, 9.6), (240_000.0, 6.0))),
        Requirement("tail_scrape", "pitch_deg", "max", limit=15.0),
        Requirement("touchdown_speed", "keas", "window", lower=185.0, upper=196.0, level=0.95),
        Requirement("alpha", "alpha_deg", "max", limit=20.0),
    )
)  # fmt: skip


@pytest.mark.parametrize(
    "cap, batch, first, sizes",
    [
        (100, 30, None, [30, 60, 90, 100]),  # the old schedule: j * batch
        (100, 30, 50, [50, 80, 100]),
        (100, 30, 100, [100]),
        (12000, 500, 3000, [3000 + 500 * j for j in range(19)]),
        (10, 30, None, [10]),
    ],
)
def test_look_sizes(cap, batch, first, sizes):
    assert look_sizes(cap, batch, first) == sizes
    assert max_looks(cap, batch, first) == len(sizes)


def test_no_look_before_min_flights_even_when_violated_at_once():
    """Every flight crashes: a look at 5 would say violated; the first look is at 20."""
    asked: list[int] = []

    def fly(config):
        asked.append(config.n)
        return [Flight(i, "crashed", "sink", None, {"weight_lb": 2e5}) for i in range(config.n)]

    config = MonteCarloConfig(iloads=None, n=60)
    flights, looks = fly_until_decided(config, fly, REQS, 5, 0.95, 20)
    assert asked == [20] and len(flights) == 20
    assert (looks.looks, looks.n, looks.max_looks, looks.min_flights) == (1, 20, 9, 20)
    assert looks.per_look == per_look_confidence(0.95, 9)  # 1 + ceil(40 / 5) looks
    assert "first look at 20, batches of 5" in looks.line()


def test_until_undecided_looks_go_on_by_batches_after_the_first():
    asked: list[int] = []

    def fly(config):
        asked.append(config.n)
        return [Flight(i, "ok", "", CLEAN, {"weight_lb": 2e5}) for i in range(config.n)]

    config = MonteCarloConfig(iloads=None, n=47)
    _, looks = fly_until_decided(config, fly, REQS, 10, 0.95, 15)
    assert asked == [15, 25, 35, 45, 47] and not looks.decided  # 3 sigma needs > 2,218


def test_stop_on_violation_ends_at_the_first_look_with_a_violated_requirement():
    """Every flight lands at 200 KEAS (touchdown speed violated at once) and otherwise clean
    (the sink rate and tail scrape undecided below 2,218 flights): the plain rule flies to the
    cap, the verification's rule stops at the first look with the overall verdict violated."""
    fast = {**CLEAN, "keas": 200.0}
    asked: dict[bool, list[int]] = {False: [], True: []}

    for stop in (False, True):

        def fly(config, stop=stop):
            asked[stop].append(config.n)
            return [Flight(i, "ok", "", fast, {"weight_lb": 2e5}) for i in range(config.n)]

        flights, looks = fly_until_decided(
            MonteCarloConfig(iloads=None, n=60), fly, REQS, 10, 0.95, 20, stop_on_violation=stop
        )
        assert not looks.decided  # the sink rate is undecided either way
    assert asked[False] == [20, 30, 40, 50, 60]
    assert asked[True] == [20] and len(flights) == 20


@pytest.mark.parametrize(
    "args, message",
    [
        (["--min-flights", "5"], "--min-flights: applies only with --until-decided"),
        (["--until-decided", "--n", "10", "--min-flights", "11"], "--min-flights: must be in 1"),
        (["--until-decided", "--min-flights", "0"], "--min-flights"),
    ],
)
def test_bad_min_flights_exit_2(tmp_path, capsys, args, message):
    try:
        code = main([*args, "--out", str(tmp_path / "o"), "--quiet"])
    except SystemExit as exc:  # the parser's own range check (positive_int)
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "store.sqlite").exists()


def _stored(store: Path) -> int:
    con = sqlite3.connect(f"file:{store}?mode=ro", uri=True)
    try:
        return con.execute("select count(*) from evaluations").fetchone()[0]
    finally:
        con.close()


def test_kill_9_with_min_flights_then_resume_decides_the_same(tmp_path):
    """Easy requirements (level 0.7) are decided from 16 flights at 1 - 0.05 / 11 per look; the
    first look at 20 takes the decision there, killed or not."""
    easy = tmp_path / "easy.toml"
    easy.write_text(EASY)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.montecarlo", "--n", "60", "--batch-flights", "4"]
    cmd += ["--until-decided", "--min-flights", "20", "--requirements", str(easy)]
    cmd += ["--quiet", "--workers", "2"]
    ref, cut = tmp_path / "ref", tmp_path / "cut"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    proc = subprocess.Popen(
        [*cmd, "--out", str(cut)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        try:
            if _stored(cut / "store.sqlite") >= 6:
                break
        except sqlite3.Error:
            pass
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "finished before it was killed"
    assert not (cut / "summary.json").exists()
    subprocess.run(
        [*cmd, "--out", str(cut), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    a, b = (json.loads((d / "summary.json").read_text()) for d in (ref, cut))
    assert a["verdict"] == b["verdict"] and a["verdict_by_class"] == b["verdict_by_class"]
    looks = a["verdict"]["looks"]
    assert (a["n"], looks["n"], looks["looks"], looks["min_flights"]) == (20, 20, 1, 20)
    assert looks["max_looks"] == 11 and looks["decided"] and _stored(cut / "store.sqlite") == 20
