"""python -m sbo.montecarlo: outputs, resume, kill -9, bad input, and equality with twin.fly."""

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
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import alip
import twin
from sbo.evaluators import SerialEvaluator
from sbo.landing.dispersed import DispersedFlight
from sbo.landing.montecarlo.cli import main
from sbo.landing.montecarlo.run import RUN_ID, MonteCarloConfig, run_montecarlo
from sbo.landing.montecarlo.summary import OUTPUTS
from sbo.store.store import MEMORY, Store
from twin.dispersions import Dispersions

ROOT = Path(__file__).resolve().parents[4]


def test_no_dispersion_monte_carlo_equals_twin_fly():
    ref = alip.solve(alip.ILoads.nominal())
    config = MonteCarloConfig(iloads=alip.ILoads.nominal(), dispersions=Dispersions.none(), n=2)
    problem = DispersedFlight.montecarlo(
        ref, config.vehicle, config.dispersions, 0, 2, config.runway
    )
    with Store(MEMORY, run_id=RUN_ID, fingerprint=config.fingerprint(problem)) as store:
        flights = run_montecarlo(config, ref, store, SerialEvaluator())
    td = twin.fly(ref)
    assert [f.status for f in flights] == ["ok", "ok"]
    for f in flights:
        assert f.outputs == {name: float(getattr(td, name)) for name in OUTPUTS}


def test_small_run_writes_summary_report_and_figures(tmp_path, capsys):
    out = tmp_path / "mc"
    assert main(["--n", "6", "--workers", "2", "--out", str(out), "--quiet", "--seed", "3"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["n"] == 6 and sum(summary["statuses"].values()) == 6
    assert set(summary["outputs"]) == set(OUTPUTS)
    for name in OUTPUTS:
        assert set(summary["outputs"][name]) == {"mean", "std", "p01", "p50", "p99", "p99865"}
    landed = summary["outputs"]["sink_rate_fps"]
    assert landed["mean"] is None or 0.0 < landed["mean"] < 30.0
    assert set(summary["exceedance"]) >= {
        "sink_above_structural_limit",
        "keas_outside_window",
        "outside_touchdown_zone",
        "tail_strike",
        "any_failure",
    }
    assert summary["dispersions"]["turbulence"] == "moderate"
    assert len(summary["source"]["commit"]) == 40 and summary["source"]["clean"] in (True, False)
    for stem in ("footprint", "histograms", "statuses", "drivers"):
        assert (out / f"{stem}.png").stat().st_size > 1000
        assert (out / f"{stem}.csv").read_text().count("\n") >= 1
    assert "footprint.png" in (out / "report.md").read_text()
    assert "6 flights" in capsys.readouterr().out


def test_resume_flies_only_the_missing_flights(tmp_path, store_rows):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["--n", "3", "--out", str(a), "--quiet", "--dispersions", _no_turb(tmp_path)]) == 0
    assert (
        main(
            [
                "--n",
                "5",
                "--out",
                str(a),
                "--quiet",
                "--resume",
                "--dispersions",
                _no_turb(tmp_path),
            ]
        )
        == 0
    )
    assert main(["--n", "5", "--out", str(b), "--quiet", "--dispersions", _no_turb(tmp_path)]) == 0
    assert store_rows(a / "store.sqlite") == store_rows(b / "store.sqlite")
    assert main(["--n", "5", "--out", str(a), "--quiet"]) == 2  # exists, no --resume
    assert main(["--n", "5", "--out", str(a), "--quiet", "--resume", "--seed", "9"]) == 2


def _no_turb(tmp_path: Path) -> str:
    p = tmp_path / "calm.toml"
    p.write_text('[dispersions]\nturbulence = "none"\n')
    return str(p)


def test_kill_9_then_resume_equals_uninterrupted(tmp_path, store_rows):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.montecarlo", "--n", "24", "--quiet", "--workers", "2"]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    cut = tmp_path / "cut"
    proc = subprocess.Popen(
        [*cmd, "--out", str(cut)],
        env=env,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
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
    assert 4 <= len(store_rows(cut / "store.sqlite")) < 24
    assert not (cut / "summary.json").exists()
    subprocess.run(
        [*cmd, "--out", str(cut), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    assert store_rows(cut / "store.sqlite") == store_rows(ref / "store.sqlite")
    strip = lambda d: {k: v for k, v in d.items() if k not in ("wall_s", "source")}  # noqa: E731
    assert strip(json.loads((cut / "summary.json").read_text())) == strip(
        json.loads((ref / "summary.json").read_text())
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["--n", "0"], "--n: must be >= 1"),
        (["--seed", "-1"], "--seed"),
        (["--workers", "0"], "--workers"),
        (["--iloads", "missing.toml"], "missing.toml"),
        (["--aero", "drag=x"], "drag"),
        (["--turbulence", "hurricane"], "--turbulence"),
        (["--resume"], "does not exist"),
    ],
)
def test_bad_flags_exit_2(tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        code = main([*args, "--out", str(tmp_path / "o"), "--quiet"])
        raise SystemExit(code)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "toml, message",
    [
        ("[dispersions]\ngusty = 1\n", "unknown dispersion key 'gusty'"),
        ("[dispersions]\ncd_scale = { sigma = -0.1 }\n", "sigma=-0.1 must be >= 0"),
        ("[dispersions]\nheadwind_kt = { hi = 40 }\n", "beyond the allowed [-10, 25] kt"),
        ("[dispersions]\ncrosswind_kt = 30\n", "crosswind_kt"),
        ("[dispersions\n", "not valid TOML"),
    ],
)
def test_bad_dispersion_files_exit_2(tmp_path, capsys, toml, message):
    p = tmp_path / "d.toml"
    p.write_text(toml)
    assert main(["--dispersions", str(p), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "store.sqlite").exists()


_KEYS = st.sampled_from(
    ["headwind_kt", "cd_scale", "weight_lb", "turbulence", "nonsense", "q_noise_dps"]
)
_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.booleans(),
    st.dictionaries(
        st.sampled_from(["mean", "sigma", "lo", "hi", "distribution", "x"]),
        st.one_of(
            st.floats(allow_nan=False, allow_infinity=False, width=32),
            st.sampled_from(["normal", "fixed", "lognormal"]),
        ),
        max_size=3,
    ),
)


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(table=st.dictionaries(_KEYS, _VALUES, max_size=3))
def test_fuzzed_dispersion_tables_are_accepted_or_refused_cleanly(table):
    from twin.dispersions import DispersionsError

    try:
        d = Dispersions.from_mapping(table)
    except DispersionsError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    draw = d.draw(0, 0)
    assert all(v == v for v in draw.values.values())
