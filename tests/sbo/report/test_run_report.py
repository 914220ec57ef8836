"""The run report: report.md numbers against results.json, inputs against their bounds, the
surrogate's held-out accuracy, stop reasons in words, the self-contained report.html, the landing
trajectories (the live refresh: test_report_live.py)."""

from __future__ import annotations

import base64
import csv
import dataclasses
import json
import math
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sbo.optimize import main
from sbo.problems.analytic import Quadratic
from sbo.report.live import LiveReport
from sbo.report.run_report import write_report
from sbo.report.text import ReportContext, fmt, input_rows, stop_sentence
from sbo.result import IterationStats, Point, Result

FAST = "--problem quadratic --initial 16 --iterations 3 --trials 0 --starts 16 --steps 60 --quiet"
FAST = FAST.split()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
NAMES = ("sink_rate_fps", "horizontal_velocity_kt", "downrange_ft")
TARGETS = dict(zip(NAMES, (2.0, 195.0, 2500.0), strict=True))
TOL = dict(zip(NAMES, (0.25, 2.0, 250.0), strict=True))


def md_table(text: str, first_header: str) -> list[list[str]]:
    """Rows (cells) of the Markdown table whose header starts with ``| first_header``."""
    lines = text.splitlines()
    start = next(i for i, x in enumerate(lines) if x.startswith(f"| {first_header}"))
    rows = []
    for line in lines[start + 2 :]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def check_self_contained(page: str) -> list[bytes]:
    """Asserts report.html needs nothing outside itself; the decoded PNGs of its images."""
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", page, re.I)
    assert "http://" not in page and "https://" not in page
    assert "<script" not in page.lower() and "<link" not in page.lower()
    srcs = re.findall(r"<img[^>]*\ssrc=\"([^\"]+)\"", page)
    pngs = []
    for src in srcs:
        assert src.startswith("data:image/png;base64,"), src[:40]
        data = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert data.startswith(PNG_MAGIC) and len(data) > 1000
        pngs.append(data)
    return pngs


# ------------------------------------------------------------------ end to end (analytic)
@pytest.fixture(scope="module")
def quadratic_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "out"
    assert main([*FAST, "--out", str(out)]) == 0
    return out, json.loads((out / "results.json").read_text())


def test_table_one_matches_results_json(quadratic_run):
    out, res = quadratic_run
    text = (out / "report.md").read_text()
    rows = {r[0]: r[1:] for r in md_table(text, "|")}
    assert rows["target"] == [fmt(res["targets"]["y"]), "0"]
    for label, key in (("nominal", "nominal"), ("optimised", "best")):
        assert rows[label] == [fmt(res[key]["outputs"]["y"]), fmt(res[key]["loss"])]


def test_inputs_normalised_against_bounds(quadratic_run):
    out, res = quadratic_run
    bounds = Quadratic.bounds
    with open(out / "inputs.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["input"] for r in rows] == ["x0", "x1"]
    for r, (lo, hi) in zip(rows, bounds, strict=True):
        x = res["best"]["inputs"][r["input"]]
        assert float(r["lower"]) == lo and float(r["upper"]) == hi
        assert float(r["optimised_u"]) == pytest.approx((x - lo) / (hi - lo), rel=1e-5)
        assert float(r["nominal_u"]) == pytest.approx(0.5)
    table = md_table((out / "report.md").read_text(), "input | unit")
    for row, r in zip(table, rows, strict=True):
        assert row[0] == r["input"] and float(row[7]) == pytest.approx(
            float(r["optimised_u"]), abs=6e-4
        )
    assert (out / "inputs.png").read_bytes().startswith(PNG_MAGIC)


def test_accuracy_table_is_the_history_val_mae(quadratic_run):
    out, res = quadratic_run
    maes = [h["val_mae"][0] for h in res["history"]]
    (row,) = md_table((out / "report.md").read_text(), "output | unit")
    assert row[0] == "y"
    assert row[2:5] == [fmt(maes[0]), fmt(min(maes)), fmt(maes[-1])]
    assert row[5] == fmt(maes[-1] / 1e-3, 3)  # the quadratic's goal tolerance
    with open(out / "accuracy.csv") as fh:
        series = [float(r["val_mae_y"]) for r in csv.DictReader(fh)]
    assert series == pytest.approx(maes, rel=1e-5)


def test_non_landing_report_has_no_trajectories_and_a_clean_page(quadratic_run):
    out, res = quadratic_run
    text = (out / "report.md").read_text()
    assert "Trajectories" not in text and not (out / "trajectories.png").exists()
    assert "Stopped because the iteration budget was spent: 3 of at most 3 iterations ran" in text
    page = (out / "report.html").read_text()
    assert 'http-equiv="refresh"' not in page  # finished: no reload
    pngs = check_self_contained(page)
    assert len(pngs) == 3  # best loss, inputs, accuracy
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]


def test_baseline_method_has_no_surrogate(tmp_path):
    out = tmp_path / "sobol"
    assert main([*FAST, "--method", "sobol", "--out", str(out)]) == 0
    text = (out / "report.md").read_text()
    assert "The method `sobol` has no neural-network surrogate" in text
    assert not (out / "accuracy.png").exists()
    check_self_contained((out / "report.html").read_text())


# ------------------------------------------------------------------ unit: results by hand
def point(inputs, outputs, loss, key="iter/000001"):
    return Point(inputs=inputs, outputs=outputs, loss=loss, key=key)


def result(stop_reason="goal", best=None, iterations=4, history=(), method=None, **kw):
    best = best or point({"a": 1.0}, {"sink_rate_fps": 1.93, "horizontal_velocity_kt": 195.4,
                                      "downrange_ft": 2611.0}, 0.15)  # fmt: skip
    return Result(
        nominal=point({"a": 0.0}, dict(TARGETS), 2.2, key="nominal"),
        best=best,
        n_evaluations=60,
        n_initial=50,
        iterations=iterations,
        stop_reason=stop_reason,
        history=tuple(history),
        n_failed=7,
        targets=dict(TARGETS),
        method=method or {"name": "surrogate", "settings": {}},
        extra={"initial_best_loss": 0.9},
        **kw,
    )


def stats(i, best_loss, val_mae=(0.1, 1.0, 100.0)):
    return IterationStats(i, f"iter/{i:06d}", best_loss, best_loss, 0.1, val_mae, 1.0, 1.0, 0.2)


CTX = ReportContext(
    tolerances=TOL, max_iterations=30, patience=10, min_improvement=1e-4, repeat_tol=1e-3
)


def test_goal_sentence_names_every_output_with_target_and_tolerance():
    s = stop_sentence(result("goal"), CTX)
    assert s.startswith("Stopped after 4 iterations because the best point met every goal")
    assert "sink_rate_fps 1.93 ft/s (target 2 ± 0.25)" in s
    assert "horizontal_velocity_kt 195.4 kt (target 195 ± 2)" in s
    assert "downrange_ft 2611 ft (target 2500 ± 250)" in s
    assert "after the initial design" in stop_sentence(result("goal", iterations=0), CTX)


def test_budget_sentence_names_the_missed_outputs():
    miss = point({"a": 1.0}, {"sink_rate_fps": 2.6, "horizontal_velocity_kt": 195.5,
                              "downrange_ft": 2000.0}, 0.9)  # fmt: skip
    s = stop_sentence(result("max_iterations", best=miss, iterations=30), CTX)
    assert "iteration budget was spent: 30 of at most 30 iterations ran" in s
    assert "best loss 0.9, 60 evaluations" in s
    assert "not met: sink_rate_fps 2.6 ft/s (target 2 ± 0.25), downrange_ft 2000 ft" in s
    assert "horizontal_velocity_kt" not in s  # within its tolerance


def test_converged_sentences():
    hist = [stats(i, 0.5 if i < 2 else 0.15) for i in range(12)]
    s = stop_sentence(result("converged: no improvement in 10 iterations", iterations=12,
                             history=hist), CTX)  # fmt: skip
    # best before iteration 2 (after iterations 0 and 1) was 0.5; now 0.15
    assert "over the last 10 iterations the best loss improved by no more than 0.0001" in s
    assert "(from 0.5 to 0.15)" in s and s.startswith("Stopped as converged after 12 iterations")
    s = stop_sentence(result("converged: no improvement in 3 iterations", iterations=3),
                      ReportContext())  # fmt: skip
    assert "last 3 iterations" in s and "from 0.9 to 0.15" in s  # the initial design's best
    s = stop_sentence(result("converged: proposal repeats"), CTX)
    assert "proposed the previous iteration's point again (within 0.001 of the box width" in s
    s = stop_sentence(
        result("converged: proposal repeats (every candidate already evaluated)"), CTX
    )
    assert "every candidate the search found had already been evaluated" in s


def test_other_reason_sentences():
    s = stop_sentence(
        result("no_data: fewer than 2 successful evaluations to train on", iterations=0), CTX
    )
    assert "Stopped without a proposal after the initial design: fewer than 2 successful" in s
    assert "53 of 60 evaluations succeeded" in s
    assert stop_sentence(result("running", iterations=3), CTX).startswith(
        "Running: 3 of at most 30 iterations done, 60 evaluations, best loss 0.15"
    )
    assert "continue with --resume" in stop_sentence(result("interrupted"), CTX)
    early = dataclasses.replace(result("interrupted", iterations=0), n_evaluations=20)
    assert stop_sentence(early, CTX).startswith("Interrupted during the initial design (20 ")
    assert "with reason 'budget: 100 s'" in stop_sentence(result("budget: 100 s"), CTX)


@pytest.mark.parametrize(
    "code",
    [
        "goal",
        "max_iterations",
        "converged: no improvement in 10 iterations",
        "converged: proposal repeats",
        "converged: proposal repeats (every candidate already evaluated)",
        "no_data: fewer than 2 successful evaluations to train on",
        "running",
        "interrupted",
    ],
)
def test_every_reason_code_is_explained_in_report_md(tmp_path, code):
    res = result(code, history=[stats(i, 0.15) for i in range(4)])
    text = (write_report(res, tmp_path, context=CTX)).read_text()
    sentence = stop_sentence(res, CTX)
    assert sentence in text and "with reason" not in sentence  # a known code, not the fallback


def test_accuracy_for_runs_without_a_surrogate(tmp_path):
    base = result(method={"name": "cmaes", "settings": {}})
    text = write_report(base, tmp_path / "a", context=CTX).read_text()
    assert "The method `cmaes` has no neural-network surrogate" in text
    text = write_report(result(iterations=0), tmp_path / "b", context=CTX).read_text()
    assert "No surrogate was trained: the run stopped before its first iteration." in text
    hist = [stats(i, 0.2, (0.4 - 0.05 * i, 2.0, 300.0 + 10 * i)) for i in range(6)]
    text = write_report(result(history=hist), tmp_path / "c", context=CTX).read_text()
    rows = {r[0]: r for r in md_table(text, "output | unit")}
    # trend: mean of the last third against the first: (0.2 + 0.15) / (0.4 + 0.35) - 1
    assert rows["sink_rate_fps"][2:7] == ["0.4", "0.15", "0.15", "0.6", "falling (-53 %)"]
    assert rows["horizontal_velocity_kt"][6] == "flat (+0 %)"
    assert rows["downrange_ft"][6] == "rising (+13 %)" and rows["downrange_ft"][5] == "1.4"


def test_at_bound_flags(tmp_path):
    bounds = {"a": (0.0, 10.0), "b": (-5.0, 5.0), "c": (100.0, 200.0), "d": (1.0, 2.0)}
    best = point({"a": 0.1, "b": 4.85, "c": 150.0, "d": 1.03},
                 {"sink_rate_fps": 2.0, "horizontal_velocity_kt": 195.0, "downrange_ft": 2500.0},
                 0.0)  # fmt: skip
    res = result(best=best)
    ctx = ReportContext(bounds=bounds, tolerances=TOL)
    rows = {r.name: r for r in input_rows(res, ctx)}
    assert rows["a"].at_bound == "lower" and rows["b"].at_bound == "upper"
    assert rows["c"].at_bound == "" and rows["d"].at_bound == ""  # 3 % from the lower bound
    assert rows["b"].best_u == pytest.approx(0.985)
    text = write_report(res, tmp_path, context=ctx).read_text()
    assert (
        "2 of 4 inputs are within 2 % of the box width of a bound: `a` (lower), `b` (upper)" in text
    )
    table = {r[0]: r for r in md_table(text, "input | unit")}
    assert table["a"][8] == "lower" and table["c"][8] == "" and table["b"][7] == "0.985"
    loose = ReportContext(bounds=bounds, at_bound=0.05)
    assert input_rows(res, loose)[3].at_bound == "lower"


@settings(max_examples=60, deadline=None)
@given(
    lo=st.floats(-1e4, 1e4),
    width=st.floats(1e-3, 1e4),
    u=st.floats(0.0, 1.0),
    margin=st.floats(0.0, 0.49),
)
def test_normalisation_and_flag_invariants(lo, width, u, margin):
    hi = lo + width
    x = min(max(lo + u * width, lo), hi)
    res = result(best=point({"a": x}, {n: 0.0 for n in NAMES}, 1.0))
    (row,) = input_rows(res, ReportContext(bounds={"a": (lo, hi)}, at_bound=margin))
    assert row.best_u == pytest.approx((x - lo) / (hi - lo))
    assert -1e-9 <= row.best_u <= 1 + 1e-9
    expect = "lower" if row.best_u <= margin else "upper" if row.best_u >= 1 - margin else ""
    assert row.at_bound == expect


@pytest.mark.parametrize("bad", [{"a": (1.0, 1.0)}, {"a": (2.0, 1.0)}, {"a": (0.0, math.inf)}])
def test_context_rejects_bad_bounds(bad):
    with pytest.raises(ValueError, match="bounds"):
        ReportContext(bounds=bad)


# ------------------------------------------------------------------ landing trajectories
def test_landing_trajectory_and_its_figure(tmp_path):
    """One plan + one flight of the nominal i-loads: the flight is the one the problem scores,
    the figure's CSV holds its arrays, the report's touchdown table its outputs."""
    pytest.importorskip("jsbsim")
    from sbo.landing import TRAJECTORY_COLUMNS, LandingProblem

    problem = LandingProblem()
    traj = problem.trajectory(problem.nominal)
    out = problem.evaluate(problem.nominal)
    assert traj.status == "ok" and tuple(traj.outputs.values()) == pytest.approx(out.y)
    for part in (traj.reference, traj.flight):
        assert tuple(part) == TRAJECTORY_COLUMNS
        assert np.all(np.diff(part["x_ft"]) > 0) and part["h_ft"][0] == pytest.approx(
            10000, rel=1e-6
        )
    assert traj.flight["x_ft"][-1] >= traj.outputs["downrange_ft"] > traj.flight["x_ft"][-2]
    # the last row is the first one past the contact (the gear is already taking the sink out);
    # the one before it is the last airborne sample, within 0.04 s of the touchdown
    assert traj.flight["sink_fps"][-2] == pytest.approx(traj.outputs["sink_rate_fps"], abs=0.5)
    names = problem.input_names
    p = Point(dict(zip(names, problem.nominal, strict=True)),
              dict(zip(NAMES, out.y, strict=True)), 2.0, key="nominal")  # fmt: skip
    res = Result(p, p, 1, 0, 0, "goal", targets=dict(TARGETS))
    from sbo.landing.report import trajectory_section

    live = LiveReport(
        tmp_path,
        "landing",
        ReportContext.of(problem),
        fly=problem.trajectory,
        case_section=trajectory_section,
    )
    live.refresh(res, running=False)
    assert live.n_flown == 1  # nominal and optimised are the same vector: flown once
    text = (tmp_path / "report.md").read_text()
    rows = {r[0]: r for r in md_table(text, "flight | status")}
    assert rows["nominal"][1] == "ok"
    assert rows["optimised"][2:] == [fmt(v) for v in out.y]
    with open(tmp_path / "trajectories.csv") as fh:
        data = list(csv.DictReader(fh))
    twin = [r for r in data if r["case"] == "nominal" and r["source"] == "twin"]
    assert len(twin) == len(traj.flight["x_ft"])
    assert float(twin[-1]["sink_fps"]) == pytest.approx(traj.flight["sink_fps"][-1], rel=1e-5)
    pngs = check_self_contained((tmp_path / "report.html").read_text())
    assert len(pngs) == 3  # trajectories, best loss, inputs
    live.refresh(res, running=False)
    assert live.n_flown == 1  # cached by input vector


def test_infeasible_trajectory_is_reported_not_raised(monkeypatch):
    pytest.importorskip("jsbsim")
    from alip import InfeasibleILoads
    from sbo.landing import LandingProblem

    problem = LandingProblem()

    def no_reference(x):
        raise InfeasibleILoads("no_junction", "the glides do not meet")

    monkeypatch.setattr(problem, "plan", no_reference)
    traj = problem.trajectory(problem.nominal)
    assert (traj.status, traj.reference, traj.flight) == ("infeasible", {}, {})
    assert "no_junction" in traj.reason and all(math.isnan(v) for v in traj.outputs.values())


def fake_trajectory(sink: float, shift: float = 0.0):
    """A Trajectory-like record with short synthetic series (no ALIP or twin needed)."""
    from types import SimpleNamespace

    x = np.linspace(-30000.0, 2500.0 + shift, 50)
    h = np.maximum(0.0, -x * 0.3 + 750.0)
    series = {
        "x_ft": x,
        "t_s": np.linspace(0.0, 70.0, 50),
        "h_ft": h,
        "keas": np.linspace(300.0, 195.0, 50),
        "sink_fps": np.linspace(150.0, sink, 50),
        "speedbrake_deg": np.full(50, 20.0),
    }
    outputs = {"sink_rate_fps": sink, "horizontal_velocity_kt": 195.5, "downrange_ft": 2500 + shift}
    return SimpleNamespace(status="ok", reason="", outputs=outputs, reference=series, flight=series)


def test_trajectory_section_of_a_robust_run_uses_the_flight_targets(tmp_path):
    """A robust run's objective has other outputs than a flight: the touchdown table takes the
    flights' own outputs and their targets (ReportContext.flight_targets)."""
    from sbo.landing.report import trajectory_section

    best = point({"a": 1.0}, {"robust_loss": 0.7}, 0.7)
    res = dataclasses.replace(result(best=best), targets={"robust_loss": 0.0})
    ctx = ReportContext(flight_targets=TARGETS, note="Still-air flights.")
    trajs = {"nominal": fake_trajectory(3.5), "optimised": fake_trajectory(2.1, 200.0)}
    text = write_report(
        res, tmp_path, context=ctx, trajectories=trajs, case_section=trajectory_section
    ).read_text()
    rows = {r[0]: r[2:] for r in md_table(text, "flight | status")}
    assert rows["target"] == ["2", "195", "2500"]
    assert rows["optimised"] == ["2.1", "195.5", "2700"]
    assert "Still-air flights." in text
    with open(tmp_path / "trajectories.csv") as fh:
        data = list(csv.DictReader(fh))
    assert len(data) == 4 * 50  # two cases x (alip, twin)
    assert {(r["case"], r["source"]) for r in data} == {
        (c, s) for c in ("nominal", "optimised") for s in ("alip", "twin")
    }
    assert (tmp_path / "trajectories.png").read_bytes().startswith(PNG_MAGIC)
    cache: dict = {}
    write_report(
        res, tmp_path, context=ctx, trajectories=trajs, case_section=trajectory_section, cache=cache
    )
    stamp = (tmp_path / "trajectories.png").stat().st_mtime_ns
    write_report(
        res, tmp_path, context=ctx, trajectories=trajs, case_section=trajectory_section, cache=cache
    )
    assert (tmp_path / "trajectories.png").stat().st_mtime_ns == stamp  # unchanged: not redrawn
