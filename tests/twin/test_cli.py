"""``python -m twin``: JSON output, files, exit codes, error messages."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import alip
from twin.cli import main


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_fresh_process_json_is_quiet_and_lands():
    proc = subprocess.run(
        [sys.executable, "-m", "twin", "--iloads", "nominal", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # no JSBSim banner or messages
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    d = json.loads(lines[0])
    assert d["status"] == "ok"
    assert 1.0 <= d["sink_rate_fps"] <= 4.0
    assert 1500 <= d["downrange_ft"] <= 3500
    assert 170 <= d["horizontal_velocity_kt"] <= 210


def test_options_reach_the_flight(capsys, tmp_path):
    log = tmp_path / "flight.csv"
    png = tmp_path / "flight.png"
    rc, out, _ = _run(
        capsys,
        "--json",
        "--no-flex",
        "--no-slosh",
        "--wind",
        "10",
        "--aero",
        "drag=1.05",
        "--log",
        str(log),
        "--plot",
        str(png),
    )
    assert rc == 0
    d = json.loads(out)
    assert d["status"] == "ok"
    assert log.stat().st_size > 10_000
    assert png.stat().st_size > 10_000
    assert png.with_suffix(".csv").exists()
    header = log.read_text().splitlines()[0].split(",")
    assert "h_ref_ft" in header and "slosh_xi_ft" in header


def test_table_output(capsys):
    rc, out, _ = _run(capsys, "--no-flex")
    assert rc == 0
    assert "sink rate" in out and "ALIP prediction" in out


@pytest.mark.parametrize(
    "content, needle",
    [
        ('{"qbar_ref_psf": 9999}', "qbar_ref_psf"),
        ('{"no_such_iload": 1.0}', "no_such_iload"),
        ("this is not json", ""),
    ],
)
def test_bad_iloads_exit_2(capsys, tmp_path, content, needle):
    f = tmp_path / "iloads.json"
    f.write_text(content)
    rc, out, err = _run(capsys, "--iloads", str(f), "--json")
    assert rc == 2
    assert out == ""
    assert "Traceback" not in err and err.strip()
    assert needle in err


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--aero", "drag=abc"], "drag"),
        (["--aero", "drag=3"], "drag"),
        (["--wind", "99"], "headwind_kt"),
        (["--iloads", "/no/such/file.json"], "no such file"),
        (["--log", "/no/such/dir/x.csv"], "--log"),
    ],
)
def test_bad_options_exit_2(capsys, argv, needle):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    assert needle in err and "Traceback" not in err


def test_infeasible_reference_is_a_status(capsys, tmp_path):
    bad = {"v_land_keas": 200.0, "qbar_ref_psf": 290.0}
    try:
        alip.solve(alip.ILoads.from_dict(bad))
        pytest.skip("ALIP finds this combination feasible now")
    except alip.InfeasibleILoads:
        pass
    f = tmp_path / "iloads.json"
    f.write_text(json.dumps(bad))
    rc, out, _ = _run(capsys, "--iloads", str(f), "--json")
    assert rc == 1
    d = json.loads(out)
    assert d["status"] == "infeasible" and d["reason"]
    assert d["sink_rate_fps"] is None
