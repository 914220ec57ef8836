"""Refresh the run report while the run goes on: :class:`LiveReport`, :class:`RefreshingEvaluator`.

:class:`RefreshingEvaluator` wraps any evaluator: its ``run()`` yields what the wrapped one
yields and, once the loop has told each result, calls a callback. ``python -m sbo.optimize``
points the callback at :meth:`LiveReport.maybe_refresh` with the loop's ``result``, so
``report.md`` and ``report.html`` are rewritten during the run (throttled to one refresh every
``min_interval_s``) and once more at the end. The loop itself is not changed.

What a refresh costs the run: :meth:`LiveReport.maybe_refresh` runs on the loop's thread and
only takes ``loop.result()`` and, when the nominal or best point changed, flies its trajectory
(the problem's ``trajectory(x)``, e.g. one plan and one flight of a simulation, once per input
vector); the figures, ``report.md`` and ``report.html`` are drawn and written by one background
thread (matplotlib's object API, no pyplot state), which always draws the latest state and skips
the ones it did not get to. Figures whose numbers did not change are not drawn again. The final
report (:meth:`LiveReport.refresh`) waits for the thread and is written on the caller's thread.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from sbo.report.run_report import CaseSection, write_report
from sbo.report.text import ReportContext
from sbo.result import Result

__all__ = [
    "COST_FACTOR",
    "MIN_INTERVAL_S",
    "LiveReport",
    "RefreshingEvaluator",
    "trajectory_source",
]

#: Least time between two refreshes during a run, s (the page reloads every
#: :data:`sbo.report.html.REFRESH_S`).
MIN_INTERVAL_S = 5.0
#: A refresh during the run waits at least this many times the median time of drawing a page, so
#: the drawing thread is busy at most about 1/10 of the time (one core).
COST_FACTOR = 10.0
#: Draw and write the pages of :meth:`LiveReport.maybe_refresh` on a background thread.
BACKGROUND = True


def trajectory_source(problem: Any) -> Callable[[Any], Any] | None:
    """The function that flies one input vector for the report, or None for other problems.

    The problem's ``trajectory`` method; for a problem built on another one (``problem.base``,
    e.g. a robust problem over its nominal one) that one's.
    """
    for candidate in (problem, getattr(problem, "base", None)):
        fly = getattr(candidate, "trajectory", None)
        if callable(fly):
            return fly
    return None


class RefreshingEvaluator:
    """An evaluator that calls ``callback()`` after each of its results has been told.

    Parameters
    ----------
    inner : Evaluator
        The evaluator that runs the tasks (closed by :meth:`close`).
    callback : callable, optional
        Called with no arguments after each yielded result is handled by the consumer (and
        once more when a batch ends); may be set later through the attribute.
    """

    def __init__(self, inner: Any, callback: Callable[[], Any] | None = None) -> None:
        self.inner = inner
        self.callback = callback

    def run(self, problem: Any, tasks: Sequence[Any]) -> Iterator[tuple[Any, Any]]:
        """Yield ``(task, outcome)`` from the inner evaluator; refresh after each one."""
        for item in self.inner.run(problem, tasks):
            yield item
            if self.callback is not None:  # the consumer has told ``item`` by now
                self.callback()

    def close(self) -> None:
        """Close the inner evaluator."""
        self.inner.close()

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (e.g. while unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)


class LiveReport:
    """Writes the run report, during the run (throttled, drawn in the background) and at its end.

    Parameters
    ----------
    out_dir : Path
        The run's output directory.
    title : str
        The report's heading.
    context : ReportContext
        Bounds, tolerances and stopping settings.
    fly : callable, optional
        ``fly(x) -> Trajectory`` (:func:`trajectory_source`); None: no trajectory figure.
    case_section : CaseSection, optional
        Draws the flown cases into the report (:data:`sbo.report.run_report.CaseSection`).
    min_interval_s : float, optional
        Least time between two refreshes during the run, s (default :data:`MIN_INTERVAL_S`).
    cost_factor : float, optional
        The next refresh during the run waits at least this many times the median time of
        drawing a page (the first page, which also imports matplotlib, left out; default
        :data:`COST_FACTOR`).
    background : bool, optional
        Draw the pages of :meth:`maybe_refresh` on a background thread (default
        :data:`BACKGROUND`).
    """

    def __init__(
        self,
        out_dir: Path,
        title: str,
        context: ReportContext,
        fly: Callable[[Any], Any] | None = None,
        min_interval_s: float | None = None,
        cost_factor: float | None = None,
        background: bool | None = None,
        case_section: CaseSection | None = None,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.title = title
        self.context = context
        self.fly = fly
        self.case_section = case_section
        self.min_interval_s = float(MIN_INTERVAL_S if min_interval_s is None else min_interval_s)
        self.cost_factor = float(COST_FACTOR if cost_factor is None else cost_factor)
        self.background = BACKGROUND if background is None else bool(background)
        self.cache: dict[str, Any] = {}
        self._flights: dict[tuple[float, ...], Any] = {}
        self._next = -math.inf  # time.monotonic() of the earliest next refresh during the run
        self._warned = False
        self._cond = threading.Condition()
        self._job: tuple[Result, dict[str, Any]] | None = None
        self._busy = False
        self._closed = False
        self._thread: threading.Thread | None = None
        #: trajectories flown and their wall time, s
        self.n_flown, self.fly_s = 0, 0.0
        #: wall time of each refresh on the loop's thread (result, flights, hand-over), s
        self.on_path: list[float] = []
        #: wall time of the ``result_of()`` call of each refresh, s
        self.result_s: list[float] = []
        #: wall time of each page drawn and written (figures, report.md, report.html), s
        self.drawing: list[float] = []
        self._t_start = time.perf_counter()

    def trajectories(self, result: Result, fly_new: bool = True) -> dict[str, Any]:
        """The nominal and optimised flights of ``result`` (each flown once, then kept).

        With ``fly_new`` False only flights already flown are returned.
        """
        if self.fly is None:
            return {}
        out = {}
        for label, point in (("nominal", result.nominal), ("optimised", result.best)):
            if point is None:
                continue
            x = tuple(point.inputs.values())
            if x not in self._flights and fly_new:
                t0 = time.perf_counter()
                self._flights[x] = self.fly(x)
                self.n_flown += 1
                self.fly_s += time.perf_counter() - t0
            if x in self._flights:
                out[label] = self._flights[x]
        keep = {tuple(p.inputs.values()) for p in (result.nominal, result.best) if p is not None}
        for x in set(self._flights) - keep:  # a former best: not needed again
            del self._flights[x]
        return out

    def cost_line(self) -> str:
        """One line on what the refreshes so far cost (for the report's end)."""
        if not self.drawing:
            return ""
        res, draw = sorted(self.result_s) or [0.0], sorted(self.drawing)
        wall = max(time.perf_counter() - self._t_start, 1e-9)
        path = sum(self.on_path)
        where = "in the background" if self.background else "on the run's path"
        return (
            f"Live report refreshes: {len(self.on_path)}, {path:.2f} s on the run's path in all "
            f"({100 * path / wall:.1f} % of the {wall:.0f} s so far): `loop.result()` median "
            f"{res[len(res) // 2]:.3f} s, {self.n_flown} trajectory flights so far "
            f"(once per new nominal or best point; this page's included) {self.fly_s:.2f} s. Pages drawn and written {where}: "
            f"{len(draw)}, median {draw[len(draw) // 2]:.3f} s, {sum(draw):.2f} s in all "
            f"({100 * sum(draw) / wall:.1f} % of the time)."
        )

    def _write(self, result: Result, trajectories: dict[str, Any], running: bool) -> Path:
        t0 = time.perf_counter()
        path = write_report(
            result,
            self.out_dir,
            self.title,
            context=self.context,
            trajectories=trajectories,
            case_section=self.case_section,
            running=running,
            cache=self.cache,
            footer=self.cost_line(),
        )
        self.drawing.append(time.perf_counter() - t0)
        later = sorted(self.drawing[1:])  # the first page also pays matplotlib's import
        typical = later[len(later) // 2] if later else 0.0
        wait = max(self.min_interval_s, self.cost_factor * typical)
        self._next = max(self._next, time.monotonic() + wait)
        return path

    def refresh(self, result: Result, running: bool, fly_new: bool = True) -> Path:
        """Write the report of ``result`` now, on this thread; the ``report.md`` path.

        Waits for a page the background thread is drawing. ``fly_new`` False: no new trajectory
        is flown (e.g. after an interrupt).
        """
        self.wait()
        return self._write(result, self.trajectories(result, fly_new), running)

    def maybe_refresh(self, result_of: Callable[[], Result]) -> bool:
        """Refresh (running state) unless the last one was too recent (``min_interval_s``,
        ``cost_factor``); True when it refreshed (or handed the page to the background thread).

        A failure (e.g. a full disk) is reported once on stderr and does not stop the run; the
        final report is written by the caller.
        """
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.min_interval_s
        t0 = time.perf_counter()
        try:
            result = result_of()
            self.result_s.append(time.perf_counter() - t0)
            trajectories = self.trajectories(result)
            if self.background:
                self._submit(result, trajectories)
            else:
                self._write(result, trajectories, running=True)
        except Exception as exc:  # noqa: BLE001 - a report refresh never stops the run
            self._warn(exc)
            return False
        finally:
            self.on_path.append(time.perf_counter() - t0)
        return True

    # ------------------------------------------------------------------ background thread
    def _submit(self, result: Result, trajectories: dict[str, Any]) -> None:
        with self._cond:
            self._job = (result, trajectories)  # a page not drawn yet is replaced: latest wins
            self._cond.notify_all()
        if self._thread is None and not self._closed:
            self._thread = threading.Thread(target=self._drain, name="sbo-report", daemon=True)
            self._thread.start()

    def _drain(self) -> None:
        while True:
            with self._cond:
                while self._job is None and not self._closed:
                    self._cond.wait()
                if self._job is None:  # closed and nothing left to draw
                    return
                (result, trajectories), self._job = self._job, None
                self._busy = True
            try:
                self._write(result, trajectories, running=True)
            except Exception as exc:  # noqa: BLE001 - reported, the run goes on
                self._warn(exc)
            finally:
                del result, trajectories
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()

    def close(self) -> None:
        """Let the background thread end once it has drawn what it was handed (idempotent)."""
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def wait(self, timeout_s: float | None = None) -> bool:
        """Wait until the background thread has drawn every page handed to it; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: self._job is None and not self._busy, timeout_s)

    def _warn(self, exc: BaseException) -> None:
        if not self._warned:
            print(f"sbo.optimize: warning: report refresh failed: {exc}", file=sys.stderr)
            self._warned = True
