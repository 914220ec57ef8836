"""Fuzzed bad input to ``python -m alip``, ``python -m twin`` and ``python -m sbo.optimize``.

Property: every case (one guaranteed defect, see :mod:`fuzzcases`) ends in exit code 2 with a
message naming what is wrong, no traceback, nothing on stdout, and none of the outputs the
command line would have written. In-process runs call each ``main(argv)`` (many examples, fast);
subprocess runs prove the real command lines (few examples by default, more in ``-m slow``).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import tempfile
import traceback

import pytest
from clirun import env
from fuzzcases import (
    Case,
    alip_case,
    optimize_config_case,
    optimize_flag_case,
    twin_case,
)
from hypothesis import HealthCheck, given, settings

pytestmark = pytest.mark.timeout(900)

MAINS = {
    "alip": ("alip.cli", "python -m alip"),
    "twin": ("twin.cli", "python -m twin"),
    "sbo.optimize": ("sbo.optimize", "python -m sbo.optimize"),
}
STRATEGIES = {
    "alip": alip_case(),
    "twin": twin_case(),
    "sbo.optimize-flags": optimize_flag_case(),
    "sbo.optimize-config": optimize_config_case(),
}


def _prog(name: str) -> str:
    return "sbo.optimize" if name.startswith("sbo.optimize") else name


def check(case: Case, code: int | None, stdout: str, stderr: str, directory: str) -> None:
    text = stdout + stderr
    context = f"argv={case.resolve(directory)}\nexit={code}\nstderr={stderr[-2000:]}"
    assert "Traceback" not in text, context
    assert code == 2, context
    assert any(n.lower() in stderr.lower() for n in case.needles), (
        f"message does not name any of {case.needles}\n{context}"
    )
    assert stdout.strip() == "", f"partial output on stdout\n{context}"
    for rel in case.outputs:
        assert not os.path.exists(os.path.join(directory, rel)), f"wrote {rel}\n{context}"


def _materialise(case: Case, directory: str) -> None:
    for name, content in case.files.items():
        with open(os.path.join(directory, name), "wb") as fh:
            fh.write(content)


def run_in_process(name: str, case: Case) -> None:
    import importlib

    module = importlib.import_module(MAINS[_prog(name)][0])
    with tempfile.TemporaryDirectory() as d:
        _materialise(case, d)
        out, err = io.StringIO(), io.StringIO()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = module.main(case.resolve(d))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception:  # a traceback would have reached the user
            err.write(traceback.format_exc())
            code = None
        check(case, code, out.getvalue(), err.getvalue(), d)


def run_subprocess(name: str, case: Case) -> None:
    with tempfile.TemporaryDirectory() as d:
        _materialise(case, d)
        res = subprocess.run(
            [sys.executable, "-m", _prog(name), *case.resolve(d)],
            capture_output=True,
            text=True,
            timeout=120,
            env=env(),
            cwd=d,
        )
        check(case, res.returncode, res.stdout, res.stderr, d)


def _test(name: str, runner, examples: int):
    @settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )
    @given(case=STRATEGIES[name])
    def test(case: Case) -> None:
        runner(name, case)

    return test


for _name in STRATEGIES:
    _key = _name.replace(".", "_").replace("-", "_")
    globals()[f"test_in_process_{_key}"] = _test(_name, run_in_process, 100)
    globals()[f"test_subprocess_{_key}"] = _test(_name, run_subprocess, 6)
    globals()[f"test_in_process_{_key}_slow"] = pytest.mark.slow(_test(_name, run_in_process, 400))
    globals()[f"test_subprocess_{_key}_slow"] = pytest.mark.slow(_test(_name, run_subprocess, 40))
