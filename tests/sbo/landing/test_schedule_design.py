"""python -m sbo.optimize --schedule: settings, node neighbourhoods, resume logic, bad input."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.config import ConfigError
from sbo.landing.optimize_cli import parse
from sbo.landing.schedule import ILoadSchedule
from sbo.landing.schedule_design import half_cells, node_grid, schedule_settings
from sbo.landing.schedule_run import design_schedule, prepare
from sbo.optimize import main
from twin.dispersions import Dispersions

ROOT = Path(__file__).resolve().parents[3]


def test_defaults_span_the_day_set_and_the_wind_limits():
    plan = parse(["--robust", "4", "--schedule", "weight_lb,headwind_kt"])
    nodes, specs = prepare(plan)
    assert nodes == ((200_000.0, 230_000.0), (-10.0, 7.5, 25.0))
    assert [s.name for s in specs][:3] == ["node-0-0", "node-0-1", "node-0-2"]
    assert plan.schedule.verify_flights == 0  # no requirements: no verification by default
    chance = parse(["--robust", "4", "--schedule", "weight_lb", "--requirements", "default"])
    assert chance.schedule.verify_flights == 1000
    assert len({s.robust_seed for s in specs}) == len(specs)  # derived seeds, one per node


def test_node_neighbourhood_weight_half_cells_and_forecast_headwind():
    plan = parse(["--robust", "4", "--schedule", "weight_lb,headwind_kt"])
    _, specs = prepare(plan)
    spec = next(s for s in specs if s.name == "node-1-1")  # 230,000 lb, 7.5 kt
    d = spec.dispersions
    assert d["weight_lb"] == {"distribution": "uniform", "lo": 215_000.0, "hi": 230_000.0}
    assert d["headwind_kt"] == {
        "distribution": "normal",
        "mean": 7.5,
        "sigma": 4.0,
        "lo": -10.0,
        "hi": 25.0,
    }
    disp = Dispersions.from_mapping(d)  # the twin accepts it; the other sources as usual
    assert disp.sources["crosswind_kt"] == Dispersions.default().sources["crosswind_kt"]
    w = [disp.draw(spec.robust_seed, i)["weight_lb"] for i in range(200)]
    assert 215_000 <= min(w) and max(w) <= 230_000
    assert half_cells((-10.0, 7.5, 25.0), 0) == (-10.0, -1.25)


def test_nodes_outside_the_day_set_are_refused():
    plan = parse(["--robust", "4", "--schedule", "weight_lb"])
    bad = type(plan.schedule)(("weight_lb",), {"weight_lb": (190_000.0, 230_000.0)})
    with pytest.raises(ConfigError, match=r"schedule.weight_lb=.*\[200000, 230000\] lb"):
        node_grid(bad, Dispersions.default())


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-50, 50, allow_nan=False), min_size=0, max_size=4))
def test_node_lists_must_increase_with_two_or_more(nodes):
    robust = parse(["--robust", "2"]).robust
    table = {"variables": ["headwind_kt"], "headwind_kt": nodes}
    ok = len(nodes) >= 2 and all(b > a for a, b in zip(nodes, nodes[1:], strict=False))
    if ok:
        assert schedule_settings(table, None, None, robust).nodes["headwind_kt"] == tuple(nodes)
    else:
        with pytest.raises(ConfigError, match="schedule.headwind_kt=.*strictly increasing"):
            schedule_settings(table, None, None, robust)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--schedule", "weight_lb"], "--schedule: applies only with --robust"),
        (["--robust", "2", "--schedule", "mach"], "unknown variable 'mach'; allowed: weight_lb"),
        (["--robust", "2", "--schedule", "weight_lb,weight_lb"], "each once"),
        (["--verify-schedule", "5"], "--verify-schedule: applies only with --schedule"),
        (["--robust", "2", "--schedule", "weight_lb", "--store", "x.sqlite"], "--store: not"),
    ],
)
def test_bad_flags_exit_2_with_one_line(argv, message, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_bad_config_nodes_exit_2(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[schedule]\nheadwind_kt = [-12.0, 25.0]\nvariables = ["headwind_kt"]\n')
    argv = ["--config", str(cfg), "--robust", "2", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "[-10, 25] kt" in capsys.readouterr().err


def _fake_runs(calls, fail_at=None):
    """A stand-in for one node's run: records its plan, writes a results.json."""
    from alip import ILoads

    def run(plan):
        out = Path(plan.run.out)
        calls.append((out.name, plan.resume, plan.robust.seed, plan.robust.dispersions))
        out.mkdir(parents=True, exist_ok=True)
        (out / "store.sqlite").touch()
        if out.name == fail_at:
            return 130
        x = dict(zip(ILoads.names(), ILoads.nominal().to_vector(), strict=True))
        doc = {"best": {"inputs": x, "loss": 1.0 + len(calls)}, "nominal": {"loss": 9.0}}
        (out / "results.json").write_text(json.dumps({**doc, "n_evaluations": 3, "extra": {}}))
        return 0

    return run


def test_resume_skips_finished_nodes_and_continues_the_started_one(tmp_path):
    argv = ["--robust", "2", "--schedule", "weight_lb", "--out", str(tmp_path)]
    plan = parse(argv)
    calls: list = []
    assert design_schedule(plan, _fake_runs(calls, fail_at="node-1")) == 130
    assert [c[:2] for c in calls] == [("node-0", False), ("node-1", False)]
    assert (tmp_path / "node-0" / "node.json").exists()
    assert not (tmp_path / "node-1" / "node.json").exists()
    assert design_schedule(plan, _fake_runs([])) == 2  # a new run refuses the finished node
    resumed: list = []
    assert design_schedule(parse([*argv, "--resume"]), _fake_runs(resumed)) == 0
    assert [c[:2] for c in resumed] == [("node-1", True)]
    assert resumed[0][2:] == calls[1][2:]  # the same seeds and days as before the cut
    schedule = ILoadSchedule.from_file(tmp_path / "schedule.toml")
    assert schedule.nodes == ((200_000.0, 230_000.0),)
    doc = json.loads((tmp_path / "results.json").read_text())
    rows = doc["schedule"]["nodes_designed"]
    assert [r["point"] for r in rows] == [{"weight_lb": 200_000.0}, {"weight_lb": 230_000.0}]
    assert doc["verification"] is None
    assert "| qbar_ref_psf |" in (tmp_path / "report.md").read_text()
    again: list = []  # all finished: nothing re-run
    assert design_schedule(parse([*argv, "--resume"]), _fake_runs(again)) == 0 and not again
    other = tmp_path / "c.toml"
    other.write_text("[schedule]\nweight_lb = [205000.0, 230000.0]\n")
    changed = parse(["--config", str(other), *argv, "--resume"])
    assert design_schedule(changed, _fake_runs([])) == 2  # other nodes: refused


@pytest.mark.slow
def test_kill_9_then_resume_equals_uninterrupted(tmp_path):
    args = ["--robust", "2", "--schedule", "weight_lb", "--initial", "3", "--iterations", "1",
            "--trials", "0", "--starts", "4", "--steps", "20", "--quiet",
            "--verify-schedule", "0"]  # fmt: skip
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    out = tmp_path / "cut"
    proc = subprocess.Popen([*cmd, "--out", str(out)], env=env, cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:  # kill inside the second node
        if (out / "node-1" / "store.sqlite").exists():
            break
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the design finished before it was killed"
    subprocess.run([*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT,
                   capture_output=True)  # fmt: skip
    a = ILoadSchedule.from_file(ref / "schedule.toml")
    b = ILoadSchedule.from_file(out / "schedule.toml")
    assert a.iloads == b.iloads


def test_verification_reads_the_verdict_by_cell_and_counts_cells(tmp_path):
    argv = ["--robust", "2", "--schedule", "weight_lb", "--verify-schedule", "300"]
    plan = parse([*argv, "--out", str(tmp_path)])
    from sbo.landing.schedule_verify import monte_carlo_argv

    mc = monte_carlo_argv(plan, tmp_path, resume=False)
    assert mc[mc.index("--n") + 1] == "300" and "--until-decided" in mc
    assert mc[mc.index("--batch-flights") + 1] == "300" and "--resume" not in mc
    (tmp_path / "verify").mkdir()
    cells = {"a": {"overall": "demonstrated", "n": 200, "rows": []},
             "b": {"overall": "undecided", "n": 100, "rows": []}}  # fmt: skip
    summary = {"n": 300, "verdict": {"overall": "undecided"}, "verdict_by_cell": cells}
    (tmp_path / "verify" / "summary.json").write_text(json.dumps(summary))
    assert design_schedule(plan, _fake_runs([])) == 0  # a finished verification: read, not flown
    v = json.loads((tmp_path / "results.json").read_text())["verification"]
    assert v["counts"] == {"demonstrated": 1, "violated": 0, "undecided": 1}
    assert "1 cells demonstrated, 0 violated, 1 undecided" in (tmp_path / "report.md").read_text()
