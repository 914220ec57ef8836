"""python -m sbo.optimize: outputs, exit code 2 for every bad flag/config, kill -9 + --resume."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sbo.optimize import main
from tests.sbo.landing.store_rows import strip_times

ROOT = Path(__file__).resolve().parents[3]
FAST = [
    "--problem",
    "quadratic",
    "--initial",
    "16",
    "--iterations",
    "3",
    "--trials",
    "0",
    "--starts",
    "16",
    "--steps",
    "60",
    "--quiet",
]


def test_writes_results_report_plots(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*FAST, "--out", str(out)]) == 0
    for name in (
        "store.sqlite",
        "results.json",
        "report.md",
        "best_loss.png",
        "best_loss.csv",
        "history.csv",
        "evaluations.csv",
    ):
        assert (out / name).exists(), name
    res = json.loads((out / "results.json").read_text())
    assert {
        "nominal",
        "best",
        "n_evaluations",
        "n_initial",
        "iterations",
        "stop_reason",
        "history",
    } <= set(res)
    assert set(res["best"]) >= {"inputs", "outputs", "loss"}
    env = res["environment"]  # provenance: the code and the numerical stack that computed it
    assert env["packages"]["torch"].startswith("2.13.0") and env["packages"]["numpy"]
    assert {"commit", "clean", "simulation_version", "python"} <= set(env)
    assert env["kernels"]["kernels"] == "portable" and env["kernels"]["mkl_cbwr"] == "COMPATIBLE"
    assert res["n_initial"] == 16 and res["best"]["loss"] <= res["nominal"]["loss"]
    report = (out / "report.md").read_text()
    assert "| target |" in report and "| nominal |" in report and "| optimised |" in report
    assert "best_loss.png" in report
    assert "report:" in capsys.readouterr().out


def test_existing_store_needs_resume_or_overwrite(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*FAST, "--out", str(out)]) == 0
    assert main([*FAST, "--out", str(out)]) == 2
    assert "--resume" in capsys.readouterr().err
    assert main([*FAST, "--out", str(out), "--resume"]) == 0  # nothing left to do: same result
    assert main([*FAST, "--out", str(out), "--overwrite"]) == 0


def write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize(
    "extra, toml, message",
    [
        (["--problem", "nope"], None, "unknown problem"),
        (["--aero", "drag=1.1"], None, "--aero applies to --problem landing"),
        (["--resume"], None, "does not exist"),
        (["--resume", "--overwrite"], None, "exclude each other"),
        ([], "[loop]\nbogus = 1\n", "loop.bogus"),
        ([], "[nosuch]\n", "unknown config section"),
        ([], "[search]\nlr = 'x'\n", "search.lr must be a number"),
        ([], "[loop]\nfailure_policy = 'ignore'\n", "failure_policy"),
        ([], "[objective]\ntargets = {zz = 1.0}\n", "unknown outputs"),
        ([], "[stop]\ntolerances = {zz = 1.0}\n", "unknown outputs"),
        ([], "[loop]\nseed = 3\n", "seed in [run]"),
        ([], "not toml [", "not valid TOML"),
        (["--workers", "2", "--timeout", "-1"], None, "timeout"),
    ],
)
def test_bad_config_exits_2_with_message(tmp_path, capsys, extra, toml, message):
    argv = [*FAST, "--out", str(tmp_path / "o"), *extra]
    if toml is not None:
        argv += ["--config", write(tmp_path, toml)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def _exit_code(argv):
    """The exit code of ``main(argv)``: argparse's SystemExit or the returned code."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize(
    "argv",
    [
        ["--initial", "x"],
        ["--bogus"],
        ["--seed", "-1"],  # a range: checked by RunSettings (a returned 2, not argparse's exit)
        ["--seed", str(2**31)],
        ["--workers", "0"],
        ["--workers", "-2"],  # was argparse's '>= 0' rule, now the one '>= 1' rule
        ["--method", "ensemble", "--batch", "0"],
        ["--method", "ensemble", "--batch", "-1"],
    ],
)
def test_bad_flags_exit_2(argv, capsys):
    assert _exit_code(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--workers", "0"], "--workers must be >= 1, got 0"),
        (["--workers", "-2"], "--workers must be >= 1, got -2"),
        (["--workers", "two"], "argument --workers: 'two' is not an integer"),
        (["--seed", "-1"], "--seed must be an integer in [0, 2**31), got -1"),
        (["--seed", str(2**31)], "--seed must be an integer in [0, 2**31), got 2147483648"),
        (["--method", "ensemble", "--batch", "-1"], "--batch / method.batch must be in 1..256"),
        (["--initial", "-1"], "loop.n_initial must be >= 2, got -1"),
        (["--starts", "0"], "search.starts must be >= 1, got 0"),
        (["--steps", "-1"], "search.steps must be >= 0, got -1"),
        (["--trials", "-1"], "tuning.n_trials must be >= 0, got -1"),
    ],
)
def test_each_flag_is_checked_once_with_one_rule(tmp_path, capsys, argv, message):
    assert _exit_code([*FAST, "--out", str(tmp_path / "o"), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o").exists()


def test_config_file_sets_values(tmp_path):
    cfg = write(
        tmp_path,
        '[run]\nproblem = "quadratic"\nseed = 4\n[loop]\nn_initial = 12\n'
        "max_iterations = 2\n[tuning]\nn_trials = 0\n[search]\nstarts = 8\n"
        "steps = 40\n[objective]\ntargets = {y = 0.01}\n",
    )
    out = tmp_path / "o"
    assert main(["--config", cfg, "--out", str(out), "--quiet", "--iterations", "1"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["n_initial"] == 12 and res["iterations"] == 1  # flag beats file
    assert res["targets"] == {"y": 0.01}


def test_batch_flag_sets_the_ensemble_batch_option(tmp_path):
    from sbo.landing.optimize_cli import parse

    cfg = write(tmp_path, "[method]\nbatch = 2\nkappa = 0.5\n")
    plan = parse(["--method", "ensemble", "--config", cfg, "--batch", "4", "--initial", "27"])
    assert plan.method_options == {"batch": 4, "kappa": 0.5}  # the flag beats the file
    assert plan.loop.n_initial == 27
    assert parse(["--method", "ensemble", "--config", cfg]).method_options["batch"] == 2
    assert "batch" not in parse(["--method", "ensemble"]).method_options


def test_kill_9_then_resume_equals_uninterrupted(tmp_path):
    args = [
        "--problem",
        "landing-like",
        "--initial",
        "40",
        "--iterations",
        "6",
        "--trials",
        "2",
        "--starts",
        "16",
        "--steps",
        "80",
        "--quiet",
    ]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "sbo.optimize", *args]
    ref = tmp_path / "ref"
    subprocess.run([*cmd, "--out", str(ref)], check=True, env=env, cwd=ROOT, capture_output=True)
    out = tmp_path / "cut"
    proc = subprocess.Popen(
        [*cmd, "--out", str(out)],
        env=env,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    import sqlite3

    deadline = time.time() + 120
    n = 0
    while time.time() < deadline and proc.poll() is None:  # kill during the iterations
        try:
            con = sqlite3.connect(f"file:{out / 'store.sqlite'}?mode=ro", uri=True)
            n = con.execute("select count(*) from evaluations where key like 'iter/%'").fetchone()[
                0
            ]
            con.close()
        except sqlite3.Error:
            n = 0
        if n >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run finished before it was killed"
    assert n >= 2
    assert not (out / "results.json").exists()

    def count(path):
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            return con.execute("select count(*) from evaluations").fetchone()[0]
        finally:
            con.close()

    n_ref = count(ref / "store.sqlite")
    assert count(out / "store.sqlite") < n_ref, "killed run holds every evaluation already"
    subprocess.run(
        [*cmd, "--out", str(out), "--resume"], check=True, env=env, cwd=ROOT, capture_output=True
    )
    a = strip_times(json.loads((ref / "results.json").read_text()))
    b = strip_times(json.loads((out / "results.json").read_text()))
    assert a == b
    assert count(out / "store.sqlite") == n_ref


def test_user_callable_problem_from_config(tmp_path, monkeypatch):
    (tmp_path / "usersim.py").write_text(
        "def sim(x):\n    return {'y': (x['a'] - 0.2) ** 2 + (x['b'] + 0.1) ** 2}\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    cfg = write(
        tmp_path,
        '[run]\nproblem = "usersim:sim"\n[problem]\ninputs = {a = [-1.0, 1.0], b = [-1.0, 1.0]}\n'
        'outputs = ["y"]\n[objective]\ntargets = {y = 0.0}\n',
    )
    out = tmp_path / "o"
    argv = ["--config", cfg, "--initial", "24", "--iterations", "4", "--trials", "0"]
    assert main([*argv, "--starts", "16", "--steps", "100", "--quiet", "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["best"]["loss"] < res["nominal"]["loss"]
    assert set(res["best"]["inputs"]) == {"a", "b"}


def test_user_problem_needs_targets(tmp_path, monkeypatch, capsys):
    (tmp_path / "usersim2.py").write_text("def sim(x):\n    return {'y': x['a']}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    cfg = write(tmp_path, '[problem]\ninputs = {a = [0.0, 1.0]}\noutputs = ["y"]\n')
    argv = ["--problem", "usersim2:sim", "--config", cfg, "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "targets missing" in capsys.readouterr().err
