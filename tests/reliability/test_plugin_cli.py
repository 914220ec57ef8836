"""User simulations (``module:function``, ``cmd:...``) driven by ``python -m sbo.optimize``."""

from __future__ import annotations

import contextlib
import io
import json
import sys

import pytest
from clirun import FAST, HERE, OPTIMIZE, assert_clean_usage_error, records, run

pytestmark = pytest.mark.timeout(600)

SIM = f"{sys.executable} {HERE / 'sim_cmd.py'}"


def config(spec: str, extra: str = "") -> str:
    return (
        f"[run]\nproblem = {json.dumps(spec)}\n"
        '[problem]\ninputs = { a = [0.0, 1.0], b = [-1.0, 1.0] }\noutputs = ["f", "g"]\n'
        f"{extra}"
        "[objective]\ntargets = { f = 0.0, g = 0.0 }\n"
    )


@pytest.mark.parametrize(
    "spec",
    [
        pytest.param(f"cmd:{SIM}", marks=pytest.mark.slow),
        pytest.param("faults:quad", marks=pytest.mark.slow),
        pytest.param(f"cmd:{SIM} --mode fail", marks=pytest.mark.slow),
    ],
)
def test_user_problem_runs_end_to_end(tmp_path, spec):
    (tmp_path / "c.toml").write_text(config(spec))
    out = tmp_path / "out"
    res = run(
        [
            *OPTIMIZE,
            "--config",
            str(tmp_path / "c.toml"),
            "--out",
            str(out),
            *FAST,
            "--initial",
            "6",
            "--iterations",
            "2",
        ]
    )
    assert res.returncode == 0, res.stderr[-3000:]
    recs = records(out / "store.sqlite")
    if "fail" in spec:  # every simulation fails: stored with stderr tail, the run still ends
        assert recs and all(r[7] == "error" for r in recs)
        assert all("exited with code 4" in r[8] and "matrix singular" in r[8] for r in recs)
    else:
        assert len(recs) == 1 + 6 + 2 and all(r[7] == "ok" for r in recs)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ('colour = "red"\n', "colour"),
        ("nominal = { a = 5.0 }\n", "outside the bounds"),
        ('input_mode = "pipe"\n', "input_mode"),
    ],
)
def test_bad_problem_settings_are_exit_2(tmp_path, extra, needle):
    from sbo.optimize import main

    (tmp_path / "c.toml").write_text(config(f"cmd:{SIM}", extra))
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(["--config", str(tmp_path / "c.toml"), "--out", str(tmp_path / "o"), "--quiet"])
    assert code == 2 and needle in err.getvalue(), err.getvalue()
    assert not (tmp_path / "o").exists()


def test_bad_problem_bounds_subprocess(tmp_path):
    (tmp_path / "c.toml").write_text(config("faults:quad").replace("[0.0, 1.0]", "[1.0, 0.0]"))
    res = run([*OPTIMIZE, "--config", str(tmp_path / "c.toml"), "--out", str(tmp_path / "o")])
    assert_clean_usage_error(res, "low < high", "'a'")
