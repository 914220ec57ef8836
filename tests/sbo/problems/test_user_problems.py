"""User problems: ``module:function`` and external commands."""

from __future__ import annotations

import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REL = Path(__file__).resolve().parents[2] / "reliability"
sys.path.insert(0, str(REL))

import faults  # noqa: E402

from sbo.evaluators import ProcessEvaluator, SerialEvaluator, Task  # noqa: E402
from sbo.problems import (  # noqa: E402
    CallableProblem,
    Problem,
    ProblemSpecError,
    load_problem,
    to_outcome,
)
from sbo.store.store import fingerprint_of  # noqa: E402

SPACE = dict(inputs={"a": [0.0, 1.0], "b": [-1.0, 1.0]}, outputs=["f", "g"])
CMD = [sys.executable, str(REL / "sim_cmd.py")]


def expected(a, b):
    return ((a - 0.25) ** 2 + b**2, a * b)


def test_callable_problem_from_spec_mapping_and_sequence():
    for fn in ("faults:quad", "faults:quad_list"):
        p = load_problem(fn, **SPACE)
        assert isinstance(p, CallableProblem) and isinstance(p, Problem)
        assert p.input_names == ("a", "b") and p.output_names == ("f", "g")
        np.testing.assert_array_equal(p.bounds, [[0, 1], [-1, 1]])
        out = p.evaluate(np.array([0.5, -0.5]))
        assert out.ok and out.y == expected(0.5, -0.5)
    assert fingerprint_of(p)["problem"] == "callable:faults:quad_list"


def test_callable_problem_pickles_by_reference_and_runs_in_workers():
    p = load_problem(
        "faults:quad", input_names=["a", "b"], bounds=[[0, 1], [-1, 1]], outputs=["f", "g"]
    )
    blob = pickle.dumps(p)
    assert b"quad" in blob and len(blob) < 2000
    tasks = [Task(f"k{i}", (i / 10, 0.1 * i - 0.5)) for i in range(6)]
    with ProcessEvaluator(2) as pool:
        got = {t.key: o.y for t, o in pool.run(p, tasks)}
    assert got == {t.key: expected(*t.x) for t in tasks}


def test_callable_failures_become_outcomes():
    p = CallableProblem(faults.user_fails, **SPACE, failure_statuses=["crashed"])
    assert p.target == "faults:user_fails"
    outs = {a: p.evaluate(np.array([a, 0.0])) for a in (0.6, 0.45, 0.35, 0.25, 0.1)}
    assert outs[0.6].status == "error" and "ArithmeticError: user model blew up" in outs[0.6].reason
    assert (outs[0.45].status, outs[0.45].reason) == ("crashed", "tail strike")
    assert outs[0.35].status == "error" and "lacks outputs ['g']" in outs[0.35].reason
    assert outs[0.25].status == "error" and "returned str" in outs[0.25].reason
    assert outs[0.1].status == "diverged"
    assert p.evaluate(np.array([0.1])).status == "error"  # wrong dimension


def test_an_undeclared_failure_kind_is_an_error_that_says_so():
    p = CallableProblem(faults.user_fails, **SPACE)  # "crashed" not in failure_statuses
    out = p.evaluate(np.array([0.45, 0.0]))
    assert out.status == "error" and "unknown status 'crashed'" in out.reason
    assert "failure_statuses" in out.reason


def test_to_outcome_edge_cases():
    assert to_outcome(3.5, ["f"]).y == (3.5,)
    assert to_outcome({"f": 1, "status": "bogus"}, ["f"]).status == "error"
    declared = to_outcome({"f": 1, "status": "bogus"}, ["f"], statuses=("ok", "bogus"))
    assert (declared.status, declared.y) == ("bogus", (1.0,))
    assert to_outcome([1, 2, 3], ["f", "g"]).reason.startswith("simulation returned 3 values")
    assert to_outcome(["x", 1], ["f", "g"]).status == "error"
    assert to_outcome([True, 1], ["f", "g"]).status == "error"
    assert to_outcome({"f": 1, "g": math.inf}, ["f", "g"]).status == "diverged"


@pytest.mark.parametrize(
    ("spec", "config", "match"),
    [
        ("faults", SPACE, "neither 'module:function' nor 'cmd:"),
        ("no_such_module_xyz:f", SPACE, "cannot import module 'no_such_module_xyz'"),
        ("faults:nope", SPACE, "has no attribute 'nope'"),
        ("faults:MODES", SPACE, "is not callable"),
        ("faults:quad", {**SPACE, "colour": "red"}, r"unknown problem setting\(s\) colour"),
        ("faults:quad", {"outputs": ["f"], "bounds": [[0, 1]]}, "needs its inputs"),
        ("faults:quad", {**SPACE, "inputs": {"a": [1, 0]}}, "need low < high"),
        ("faults:quad", {**SPACE, "inputs": {"a": [0, math.nan]}}, "must be finite"),
        ("faults:quad", {**SPACE, "inputs": {"a": "01"}}, r"must be \[low, high\] numbers"),
        ("faults:quad", {**SPACE, "inputs": {"a": [0, True]}}, r"must be \[low, high\] numbers"),
        ("faults:quad", {**SPACE, "inputs": {}}, "must map every input name"),
        ("faults:quad", {**SPACE, "outputs": []}, "outputs must be a non-empty list"),
        ("faults:quad", {**SPACE, "outputs": ["f", "f"]}, "duplicate names: f"),
        ("faults:quad", {**SPACE, "nominal": {"a": 5}}, "outside the bounds for: a"),
        ("faults:quad", {**SPACE, "nominal": {"z": 0}}, "unknown inputs"),
        ("faults:quad", {**SPACE, "failure_statuses": "crashed"}, "must be a list"),
        ("faults:quad", {**SPACE, "failure_statuses": ["Crashed"]}, "lowercase identifiers"),
        ("faults:quad", {**SPACE, "failure_statuses": ["ok"]}, "other than 'ok'"),
        (
            "faults:quad",
            {"input_names": ["a", "b"], "bounds": [[0, 1]], "outputs": ["f"]},
            "must be 2 ",
        ),
        ("cmd:", SPACE, "command is empty"),
        ("cmd:echo 'unbalanced", SPACE, "cannot parse command"),
        ("cmd:echo", {**SPACE, "input_mode": "pipe"}, "input_mode must be"),
        ("cmd:echo", {**SPACE, "timeout_s": -1}, "timeout_s must be a positive"),
        (42, SPACE, "must be a string or an argv list"),
    ],
)
def test_bad_specs_are_refused_clearly(spec, config, match):
    with pytest.raises(ProblemSpecError, match=match):
        load_problem(spec, **config)


def test_spec_naming_a_problem_class_or_instance():
    p = load_problem("faults:Sphere")
    assert isinstance(p, faults.Sphere) and p.d == 2
    with pytest.raises(ProblemSpecError, match="is a function: give its inputs"):
        load_problem("faults:quad")
    with pytest.raises(ProblemSpecError, match="is a function"):
        load_problem("faults:quad", outputs=["f"])


def test_nominal_from_mapping_fills_centre():
    p = load_problem("faults:quad", **SPACE, nominal={"a": 0.1})
    np.testing.assert_array_equal(p.nominal, [0.1, 0.0])


@pytest.mark.parametrize("mode", ["stdin", "file"])
def test_command_problem_roundtrip(mode):
    p = load_problem(CMD, **SPACE, input_mode=mode)
    out = p.evaluate(np.array([0.75, 0.5]))
    assert out.ok, out.reason
    assert out.y == expected(0.75, 0.5)


def test_command_problem_from_cmd_string_with_logs_and_list():
    p = load_problem(f"cmd:{sys.executable} {REL / 'sim_cmd.py'} --mode logs", **SPACE)
    assert p.evaluate(np.array([0.5, 0.5])).y == expected(0.5, 0.5)
    p = load_problem([*CMD, "--mode", "list"], **SPACE)
    assert p.evaluate(np.array([0.5, 0.5])).y == expected(0.5, 0.5)
    assert p.problem_id.startswith("command:")


def test_command_failures_become_outcomes():
    x = np.array([0.5, 0.5])
    fail = load_problem([*CMD, "--mode", "fail"], **SPACE).evaluate(x)
    assert fail.status == "error" and "exited with code 4" in fail.reason
    assert "matrix singular at step 17" in fail.reason
    bad = load_problem([*CMD, "--mode", "badjson"], **SPACE).evaluate(x)
    assert bad.status == "error" and "no valid JSON" in bad.reason and "{not json" in bad.reason
    status = load_problem([*CMD, "--mode", "status"], **SPACE, failure_statuses=["no_touchdown"])
    out = status.evaluate(x)
    assert (out.status, out.reason) == ("no_touchdown", "floated past the runway")
    undeclared = load_problem([*CMD, "--mode", "status"], **SPACE).evaluate(x)
    assert undeclared.status == "error" and "unknown status 'no_touchdown'" in undeclared.reason
    sig = load_problem([*CMD, "--mode", "signal"], **SPACE).evaluate(x)
    assert sig.status == "error" and "killed by signal 9" in sig.reason
    missing = load_problem(["/no/such/program"], **SPACE).evaluate(x)
    assert missing.status == "error" and "cannot start" in missing.reason


def test_command_timeout_kills_the_command():
    p = load_problem([*CMD, "--mode", "hang"], **SPACE, timeout_s=0.5)
    t0 = time.monotonic()
    out = p.evaluate(np.array([0.5, 0.5]))
    assert out.status == "timeout" and "timed out after 0.5 s" in out.reason
    assert time.monotonic() - t0 < 10


def test_command_problem_same_results_serial_and_pool():
    p = load_problem(CMD, **SPACE)
    tasks = [Task(f"k{i}", (i / 5, -0.2 * i)) for i in range(4)]
    serial = {t.key: o.y for t, o in SerialEvaluator().run(p, tasks)}
    with ProcessEvaluator(2, timeout_s=30) as pool:
        assert {t.key: o.y for t, o in pool.run(p, tasks)} == serial
