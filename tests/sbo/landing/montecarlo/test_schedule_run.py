"""python -m sbo.montecarlo --schedule: a schedule of one set flies as that set; days outside its
range are refused and counted; the per-cell verdict; bad input; kill -9 + resume."""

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

from alip import ILoads
from sbo.landing.montecarlo.cli import main
from sbo.landing.schedule import ILoadSchedule
from tests.sbo.landing.montecarlo.conftest import EASY

ROOT = Path(__file__).resolve().parents[4]
WEIGHTS = (200_000.0, 230_000.0)
WINDS = (-10.0, 25.0)


def _schedule(path: Path, weights=WEIGHTS, winds=WINDS, iloads: ILoads | None = None) -> str:
    s = iloads or ILoads.nominal()
    sets = {(w, h): s for w in weights for h in winds}
    sched = ILoadSchedule.from_sets(("weight_lb", "headwind_kt"), (weights, winds), sets)
    path.write_text(sched.to_toml())
    return str(path)


def _easy(tmp_path: Path) -> str:
    p = tmp_path / "easy.toml"
    p.write_text(EASY)
    return str(p)


def test_a_schedule_of_one_set_flies_exactly_as_that_set(tmp_path, store_rows):
    common = ["--n", "6", "--quiet", "--turbulence", "light", "--seed", "3"]
    assert main([*common, "--out", str(tmp_path / "fixed")]) == 0
    sched = _schedule(tmp_path / "s.toml")
    assert main([*common, "--schedule", sched, "--out", str(tmp_path / "sched")]) == 0
    fixed, scheduled = (store_rows(tmp_path / d / "store.sqlite") for d in ("fixed", "sched"))
    assert [r[1:] for r in fixed] == [r[1:] for r in scheduled]  # status, reason, in/outputs
    summary = json.loads((tmp_path / "sched" / "summary.json").read_text())
    assert summary["iloads"] is None and summary["schedule"]["variables"] == [
        "weight_lb",
        "headwind_kt",
    ]
    cells = summary["verdict_by_cell"]
    assert list(cells) == ["weight_lb 200000..230000, headwind_kt -10..25"]
    assert cells[list(cells)[0]]["n"] == 6
    report = (tmp_path / "sched" / "report.md").read_text()
    assert "Requirements verdict by schedule cell" in report and "schedule" in report.split("\n")[0]


def test_days_outside_the_range_are_refused_and_judged_as_failed(tmp_path, capsys):
    # a narrow schedule: 210-220 klb only; the default days' weights are U(200, 230) klb
    sched = _schedule(tmp_path / "narrow.toml", weights=(210_000.0, 220_000.0))
    out = tmp_path / "narrow"
    args = ["--n", "12", "--quiet", "--turbulence", "none", "--schedule", sched]
    assert main([*args, "--requirements", _easy(tmp_path), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    refused = summary["statuses"].get("outside_schedule", 0)
    cells = summary["verdict_by_cell"]
    assert refused > 0 and cells["outside"]["n"] == refused == cells["outside"]["failed"]
    inside = cells["weight_lb 210000..220000, headwind_kt -10..25"]
    assert inside["n"] + refused == 12 and inside["failed"] == 0
    assert summary["verdict"]["failed"] >= refused
    printed = capsys.readouterr().out
    assert "schedule cell outside" in printed


@pytest.mark.parametrize(
    ("make", "extra", "message"),
    [
        (lambda p: p.write_text("[schedule]\nvariables = ['crosswind_kt']\n"), [], "crosswind_kt"),
        (lambda p: p.write_text("[schedule\n"), [], "not valid TOML"),
        (None, ["--iloads", "nominal.toml"], "not both"),
        (lambda p: None, [], "cannot read schedule file"),
    ],
)
def test_bad_schedules_exit_2_with_one_line(tmp_path, capsys, make, extra, message):
    path = tmp_path / "bad.toml"
    if make is None:
        _schedule(path)
        (tmp_path / "nominal.toml").write_text(
            "\n".join(f"{k} = {v!r}" for k, v in ILoads.nominal().to_dict().items())
        )
        extra = ["--iloads", str(tmp_path / "nominal.toml")]
    else:
        make(path)
    code = main(["--n", "2", "--schedule", str(path), *extra, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and len(err.splitlines()) == 1, err


def test_a_node_alip_cannot_plan_is_refused_before_flying(tmp_path, capsys):
    # a steep glide of -17 deg from the nominal aim point: no circle-exponential junction
    bad = ILoads.from_dict({**ILoads.nominal().to_dict(), "gamma_steep_deg": -17.0})
    sched = _schedule(tmp_path / "s.toml", iloads=bad)
    code = main(["--n", "2", "--schedule", sched, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "--schedule: node[0]" in err and "ALIP cannot plan" in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "store.sqlite").exists()


def test_kill_9_then_resume_equals_uninterrupted(tmp_path, store_rows):
    sched = _schedule(tmp_path / "s.toml", weights=(200_000.0, 215_000.0, 230_000.0))
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.montecarlo", "--n", "16", "--quiet", "--workers", "2"]
    cmd += ["--schedule", sched]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    cut = tmp_path / "cut"
    proc = subprocess.Popen(
        [*cmd, "--out", str(cut)], env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline, n = time.time() + 120, 0
    while time.time() < deadline and proc.poll() is None:
        try:
            n = len(store_rows(cut / "store.sqlite"))
        except sqlite3.Error:
            n = 0
        if n >= 4:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "finished before it was killed"
    assert 4 <= len(store_rows(cut / "store.sqlite")) < 16
    subprocess.run(
        [*cmd, "--out", str(cut), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert store_rows(cut / "store.sqlite") == store_rows(ref / "store.sqlite")
    strip = lambda d: {k: v for k, v in d.items() if k not in ("wall_s", "source")}  # noqa: E731
    assert strip(json.loads((cut / "summary.json").read_text())) == strip(
        json.loads((ref / "summary.json").read_text())
    )
    # a resume with another schedule is refused (the store holds this schedule's flights)
    other = _schedule(tmp_path / "other.toml")
    bad = subprocess.run(
        [*cmd[:-1], other, "--out", str(cut), "--resume"], env=env, cwd=ROOT, capture_output=True
    )
    assert bad.returncode == 2
