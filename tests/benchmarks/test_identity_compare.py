"""The identity harness's comparison (benchmarks/identity/compare.py) on two tiny hand-made output
trees: what it must call DIFFERENT (a one-ulp float, a status) and what it must ignore (wall
time, completion order, the harness's own paths). No simulations."""

from __future__ import annotations

import importlib.util
import json
import math
import sqlite3
from pathlib import Path

import pytest

from sbo.store.sqlite import SCHEMA  # the tables as sbo.store writes them

COMPARE = Path(__file__).resolve().parents[2] / "benchmarks" / "identity" / "compare.py"


def _load():
    spec = importlib.util.spec_from_file_location("identity_compare", COMPARE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


cmp = _load()


Y = 1.3728466501248553  # a stored output
LOSS = 0.060000000000000005


def make_tree(
    root: Path,
    *,
    y: float = Y,
    loss: float = LOSS,
    status: str = "ok",
    wall: float = 0.00083,
    created: float = 1797737995.5,
    python: str = "/a/.venv/bin/python",
    harness: str = "/a/benchmarks/identity",
    reverse_seq: bool = False,
) -> Path:
    """A one-workload output tree: opt/store.sqlite, opt/results.json, opt/evaluations.csv."""
    run = root / "opt"
    run.mkdir(parents=True)
    rows = [
        ("initial/000000", [-0.30724196322262287, 0.5322457663714886], [y, 0.1]),
        ("nominal", [0.0, 0.0], [0.07, 0.0]),
    ]
    seqs = [1, 0] if reverse_seq else [0, 1]  # completion order of two parallel workers
    fingerprint = {"problem": f"command:{python} {harness}/bitid_userprob.py", "seed": 0}
    with sqlite3.connect(run / "store.sqlite") as conn:
        conn.executescript(SCHEMA)
        conn.execute(
            "INSERT INTO runs VALUES ('default', ?, ?, ?)",
            (json.dumps(fingerprint), created, created),
        )
        conn.execute(
            "INSERT INTO meta VALUES ('default', 'objective', ?)", (json.dumps({"alpha": 1.0}),)
        )
        for seq, (key, x, out) in zip(seqs, rows, strict=True):
            conn.execute(
                "INSERT INTO evaluations VALUES ('default', ?, ?, -1, 'initial', 0, ?, ?, ?, '', ?, ?)",
                (seq, key, json.dumps(x), json.dumps(out), status, wall, created + seq),
            )
    conn.close()
    results = {
        "best": {"outputs": {"y": 0.07}, "loss": loss, "status": "ok", "key": "nominal"},
        "n_evaluations": 2,
        "timing": {"wall_s": wall * 2, "train_s": 0.19},
    }
    (run / "results.json").write_text(json.dumps(results, indent=2))
    lines = ["seq,key,status,wall_s,y.y"]
    for seq, (key, _, out) in sorted(zip(seqs, rows, strict=True)):
        lines.append(f"{seq},{key},{status},{wall!r},{out[0]!r}")
    (run / "evaluations.csv").write_text("\n".join(lines) + "\n")
    logs = root / "_logs"
    logs.mkdir()
    (logs / "opt.rc").write_text("0\n")
    return root


def compare(tmp_path: Path, capsys, **after) -> tuple[int, str]:
    a = make_tree(tmp_path / "A")
    b = make_tree(tmp_path / "B", **after)
    capsys.readouterr()
    rc = cmp.main([str(a), str(b)])
    return rc, capsys.readouterr().out


def status_of(out: str, rel: str) -> str:
    line = next(line for line in out.splitlines() if line.split()[1:2] == [rel])
    return line.split()[0]


FILES = ["_logs/opt.rc", "opt/evaluations.csv", "opt/results.json", "opt/store.sqlite"]


def test_identical_trees_are_identical(tmp_path, capsys) -> None:
    rc, out = compare(tmp_path, capsys)
    assert rc == 0
    assert [status_of(out, f) for f in FILES] == ["IDENTICAL"] * 4
    assert "summary: 4 identical, 0 different, 0 missing" in out


def test_wall_time_timestamps_and_completion_order_are_ignored(tmp_path, capsys) -> None:
    rc, out = compare(tmp_path, capsys, wall=0.91, created=1800000000.0, reverse_seq=True)
    assert rc == 0, out
    assert "summary: 4 identical, 0 different, 0 missing" in out


def test_the_harness_paths_in_the_command_problem_are_ignored(tmp_path, capsys) -> None:
    rc, out = compare(tmp_path, capsys, python="/b/venv/bin/python", harness="/b/x/identity")
    assert rc == 0, out


def test_one_ulp_in_a_stored_output_is_different(tmp_path, capsys) -> None:
    y = math.nextafter(Y, math.inf)
    rc, out = compare(tmp_path, capsys, y=y)
    assert rc == 1
    assert status_of(out, "opt/store.sqlite") == "DIFFERENT"
    assert f"evaluations['default', 'initial/000000']: outputs[0]: {Y!r} -> {y!r}" in out
    assert status_of(out, "opt/evaluations.csv") == "DIFFERENT"  # the CSV holds it too
    assert status_of(out, "opt/results.json") == "IDENTICAL"


def test_one_ulp_in_results_json_is_different(tmp_path, capsys) -> None:
    loss = math.nextafter(LOSS, -math.inf)
    rc, out = compare(tmp_path, capsys, loss=loss)
    assert rc == 1
    assert status_of(out, "opt/results.json") == "DIFFERENT"
    assert f"$.best.loss: {LOSS!r} -> {loss!r}" in out
    assert "summary: 3 identical, 1 different, 0 missing" in out


def test_a_changed_status_is_different(tmp_path, capsys) -> None:
    rc, out = compare(tmp_path, capsys, status="error")
    assert rc == 1
    assert status_of(out, "opt/store.sqlite") == "DIFFERENT"
    assert "evaluations['default', 'nominal']: status: 'ok' -> 'error'" in out
    assert status_of(out, "opt/evaluations.csv") == "DIFFERENT"
    assert "status: 'ok' -> 'error'" in out.split("DIFFERENT  opt/evaluations.csv")[1]


@pytest.mark.parametrize(
    ("a", "b", "different"),
    [
        ({"x": 1.0, "wall_s": 1.0}, {"x": 1.0, "wall_s": 2.0}, False),
        ({"x": 0.0}, {"x": -0.0}, True),
        ({"x": 1}, {"x": 1.0}, True),
        ({"x": 1, "y": 2}, {"y": 2, "x": 1}, True),  # key order
        ({"s": {"commit": "abc", "n": 3}}, {"s": {"commit": "def", "n": 3}}, False),
    ],
)
def test_json_exactness(tmp_path, a, b, different) -> None:
    pa, pb = tmp_path / "a.json", tmp_path / "b.json"
    pa.write_text(json.dumps(a))
    pb.write_text(json.dumps(b))
    diffs = cmp.cmp_json(cmp.Ctx(tmp_path, tmp_path), pa, pb)
    assert bool(diffs) is different, diffs


def test_a_missing_file_fails(tmp_path, capsys) -> None:
    a = make_tree(tmp_path / "A")
    b = make_tree(tmp_path / "B")
    (b / "opt" / "results.json").unlink()
    capsys.readouterr()
    assert cmp.main([str(a), str(b)]) == 1
    assert "MISSING    opt/results.json  (only in BEFORE)" in capsys.readouterr().out
