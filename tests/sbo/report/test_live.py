"""The run report while the run goes on: report.html rewritten after told results with a reload
tag while running and none at the end, the background drawing thread, the evaluator wrapper,
atomic writes, failures that must not stop the run, and the page after an interrupt."""

from __future__ import annotations

import base64
import json
import re
import threading
import time

import pytest

import sbo.report.html as html_module
import sbo.report.live as live_module
import sbo.report.run_report as report_module
from sbo.optimize import main
from sbo.problems.analytic import Quadratic
from sbo.report.html import write_atomic
from sbo.report.live import LiveReport, RefreshingEvaluator
from sbo.report.text import ReportContext
from sbo.result import Point, Result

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
CTX = ReportContext(tolerances={"y": 1e-3}, max_iterations=30, patience=10)


def result(stop_reason: str = "running", iterations: int = 4) -> Result:
    nominal = Point({"x0": 0.0, "x1": 0.0}, {"y": 0.13}, 0.13, key="nominal")
    best = Point({"x0": 0.3, "x1": -0.2}, {"y": 0.002}, 0.002, key="iter/000001")
    return Result(nominal, best, 20, 16, iterations, stop_reason, targets={"y": 0.0})


def check_self_contained(page: str) -> None:
    assert "http://" not in page and "https://" not in page and "<script" not in page
    for src in re.findall(r"<img[^>]*\ssrc=\"([^\"]+)\"", page):
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(b"\x89PNG")


def test_live_refresh_during_the_run(tmp_path, monkeypatch):
    """With no throttle the page is rewritten after every told result, with a reload meta tag
    while running and without it at the end; the result is the run without refreshes."""
    pages: list[tuple[bool, str]] = []
    real = report_module.write_html

    def spy(markdown, out_dir, title, running, state, *a, **k):
        path = real(markdown, out_dir, title, running, state, *a, **k)
        pages.append((running, path.read_text()))
        return path

    monkeypatch.setattr(report_module, "write_html", spy)
    monkeypatch.setattr(live_module, "BACKGROUND", False)  # every page, in order
    monkeypatch.setattr(live_module, "MIN_INTERVAL_S", 0.0)
    monkeypatch.setattr(live_module, "COST_FACTOR", 0.0)
    out = tmp_path / "live"
    assert main([*FAST, "--out", str(out)]) == 0
    res = json.loads((out / "results.json").read_text())
    running = [p for r, p in pages if r]
    # one page before the first simulation, one after each of the 20 evaluations
    assert len(running) == res["n_evaluations"] + 1
    assert all('<meta http-equiv="refresh" content="5">' in p for p in running)
    assert "Running: 0 of at most 3 iterations done" in running[-4]
    assert pages[-1][0] is False and 'http-equiv="refresh"' not in pages[-1][1]
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    monkeypatch.undo()
    plain = tmp_path / "plain"
    assert main([*FAST, "--out", str(plain)]) == 0
    assert (
        Result.load_json(plain / "results.json").decisions()
        == Result.load_json(out / "results.json").decisions()
    )


def test_interrupt_writes_a_final_page_marked_interrupted(tmp_path, monkeypatch):
    calls = []
    real = Quadratic.evaluate

    def evaluate(self, x):
        calls.append(1)
        if len(calls) == 10:
            raise KeyboardInterrupt
        return real(self, x)

    monkeypatch.setattr(Quadratic, "evaluate", evaluate)
    out = tmp_path / "intr"
    assert main([*FAST, "--out", str(out)]) == 130
    page = (out / "report.html").read_text()
    assert "http-equiv" not in page and "Stopped." in page
    assert "Interrupted during the initial design (9 evaluations stored" in page
    assert not (out / "results.json").exists()  # as before: results.json only for a full run


# ------------------------------------------------------------------ page and refresh
def test_meta_refresh_only_while_running(tmp_path):
    live = LiveReport(tmp_path, "t", CTX, min_interval_s=3600)
    live.refresh(result("running"), running=True)
    page = (tmp_path / "report.html").read_text()
    assert '<meta http-equiv="refresh" content="5">' in page and "Running:" in page
    assert live.maybe_refresh(lambda: result("running")) is False  # throttled
    live.refresh(result("goal"), running=False)
    page = (tmp_path / "report.html").read_text()
    assert "http-equiv" not in page and "Stopped." in page
    check_self_contained(page)
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_background_drawing_keeps_the_run_going(tmp_path, monkeypatch):
    """maybe_refresh hands the page to the drawing thread and returns at once; pages not yet
    drawn are replaced by newer ones; the final refresh waits and is the last page written."""
    drawn = []
    real = live_module.write_report

    def slow(result, *a, **k):
        time.sleep(0.3)
        drawn.append((result.iterations, k["running"]))
        return real(result, *a, **k)

    monkeypatch.setattr(live_module, "write_report", slow)
    live = LiveReport(tmp_path, "t", CTX, min_interval_s=0.0, cost_factor=0.0, background=True)
    for i in range(5):
        assert live.maybe_refresh(lambda i=i: result("running", iterations=i)) is True
    assert max(live.on_path) < 0.25  # none waited for a drawing
    live.refresh(result("goal", iterations=9), running=False)
    assert drawn[0][1] is True and drawn[-1] == (9, False)
    assert len(drawn) < 6  # some running pages were superseded before being drawn
    assert [it for it, _ in drawn] == sorted(it for it, _ in drawn)
    assert "http-equiv" not in (tmp_path / "report.html").read_text()
    assert live.wait(0.1) is True
    live.close()
    live._thread.join(5.0)
    assert not live._thread.is_alive()  # no drawing thread outlives its report


def test_no_drawing_thread_outlives_a_run(tmp_path):
    assert main([*FAST, "--out", str(tmp_path / "o")]) == 0
    for t in [t for t in threading.enumerate() if t.name == "sbo-report"]:
        t.join(5.0)
    assert not [t for t in threading.enumerate() if t.name == "sbo-report"]


def test_refreshing_evaluator_calls_back_after_each_told_result():
    told, seen = [], []

    class Inner:
        closed = False

        def run(self, problem, tasks):
            yield from ((t, f"out-{t}") for t in tasks)

        def close(self):
            self.closed = True

    inner = Inner()
    ev = RefreshingEvaluator(inner, callback=lambda: seen.append(list(told)))
    for task, outcome in ev.run(None, ["a", "b", "c"]):
        told.append((task, outcome))
    assert seen == [told[:1], told[:2], told[:3]]  # each callback sees its result told
    ev.close()
    assert inner.closed and ev.closed  # attributes pass through


def test_atomic_write_leaves_no_temp_file(tmp_path, monkeypatch):
    target = tmp_path / "report.html"
    write_atomic(target, "old")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(html_module.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, "new")
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_refresh_failure_warns_once_and_goes_on(tmp_path, capsys):
    live = LiveReport(tmp_path / "f", "t", CTX, min_interval_s=0.0, background=False)
    (tmp_path / "f").write_text("a file where the directory should be")
    assert live.maybe_refresh(lambda: result("running")) is False
    assert live.maybe_refresh(lambda: result("running")) is False
    assert capsys.readouterr().err.count("report refresh failed") == 1
