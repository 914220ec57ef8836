"""python -m alip: output and bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from alip.cli import main


def test_json_output(capsys):
    assert main(["--iloads", "nominal", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "ok"
    assert out["touchdown"]["v_keas"] == pytest.approx(out["iloads"]["v_land_keas"], abs=1e-3)
    assert set(out["geometry"]) >= {"x_center_ft", "h_center_ft", "x_exp_ft", "h_decay_ft"}


def test_table_and_plot(tmp_path, capsys):
    png = tmp_path / "ref.png"
    assert main(["--iloads", "nominal", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "predicted touchdown" in out and "r_flare_ft" in out
    assert png.stat().st_size > 10_000
    csv_lines = png.with_suffix(".csv").read_text().splitlines()
    assert csv_lines[0].startswith("x_ft,h_ft")
    assert len(csv_lines) > 100


@pytest.mark.parametrize(
    "content, needle",
    [
        ('{"v_land_keas": 999}', "v_land_keas"),
        ('{"warp": 1}', "unknown i-load name"),
        ("{oops", "not valid JSON"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, content, needle):
    path = tmp_path / "il.json"
    path.write_text(content)
    proc = subprocess.run(
        [sys.executable, "-m", "alip", "--iloads", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert needle in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert proc.stdout == ""


def test_unknown_flag_and_missing_file_exit_2(capsys):
    with pytest.raises(SystemExit) as err:
        main(["--bogus"])
    assert err.value.code == 2
    assert main(["--iloads", "/nonexistent/x.json"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_plot_into_missing_directory_is_refused(capsys):
    assert main(["--iloads", "nominal", "--plot", "/nonexistent/dir/p.png"]) == 2
    assert "does not exist" in capsys.readouterr().err
