"""Refresh the run report while the run goes on: :class:`LiveReport`, :class:`RefreshingEvaluator`.

:class:`RefreshingEvaluator` wraps any evaluator: its ``run()`` yields what the wrapped one
yields and, once the loop has told each result, calls a callback. ``python -m sbo.optimize``
points the callback at :meth:`LiveReport.maybe_refresh` with the loop's ``result``, so
``report.md`` and ``report.html`` are rewritten during the run (throttled to one refresh every
``min_interval_s``) and once more at the end. The loop itself is not changed.

The report's trajectories (:meth:`sbo.landing.LandingProblem.trajectory`, one ALIP plan and one
twin flight each) are flown once per input vector and kept, so a refresh flies only when the
best point changed; figures whose numbers did not change are not drawn again.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from sbo.report import write_report
from sbo.report_text import ReportContext
from sbo.result import Result

__all__ = ["LiveReport", "RefreshingEvaluator", "trajectory_source"]


def trajectory_source(problem: Any) -> Callable[[Any], Any] | None:
    """The function that flies one input vector for the report, or None for other problems.

    The landing problem's :meth:`~sbo.landing.LandingProblem.trajectory`; for a problem built on
    one (e.g. the robust landing problem, ``problem.base``) that one's, in still air.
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
        return getattr(self.inner, name)


class LiveReport:
    """Writes the run report, during the run (throttled) and at its end.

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
    min_interval_s : float
        Least time between two refreshes during the run, s.
    cost_factor : float
        The next refresh during the run waits at least this many times the last refresh's wall
        time, so refreshes take at most about ``1 / cost_factor`` of the run.
    """

    def __init__(
        self,
        out_dir: Path,
        title: str,
        context: ReportContext,
        fly: Callable[[Any], Any] | None = None,
        min_interval_s: float = 5.0,
        cost_factor: float = 20.0,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.title = title
        self.context = context
        self.fly = fly
        self.min_interval_s = float(min_interval_s)
        self.cost_factor = float(cost_factor)
        self.cache: dict[str, Any] = {}
        self._flights: dict[tuple[float, ...], Any] = {}
        self._next = -math.inf  # time.monotonic() of the earliest next refresh during the run
        self._warned = False
        #: trajectories flown and their wall time, s
        self.n_flown, self.fly_s = 0, 0.0
        #: wall time of every refresh, s, including the trajectories flown in it
        self.timings: list[float] = []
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
        if not self.timings:
            return ""
        t = sorted(self.timings)
        wall = time.perf_counter() - self._t_start
        share = f", {100 * sum(t) / wall:.1f} % of the {wall:.0f} s so far" if wall > 0 else ""
        return (
            f"Report refreshes before this one: {len(t)}, median {t[len(t) // 2]:.3f} s, "
            f"largest {t[-1]:.2f} s, {sum(t):.2f} s in all{share}; of that "
            f"{self.n_flown} trajectory flights (ALIP + twin) took {self.fly_s:.2f} s."
        )

    def refresh(self, result: Result, running: bool, fly_new: bool = True) -> Path:
        """Write the report of ``result`` now; the ``report.md`` path.

        ``fly_new`` False: no new trajectory is flown (e.g. after an interrupt).
        """
        t0 = time.perf_counter()
        trajectories = self.trajectories(result, fly_new)
        path = write_report(
            result,
            self.out_dir,
            self.title,
            context=self.context,
            trajectories=trajectories,
            running=running,
            cache=self.cache,
            footer=self.cost_line(),
        )
        cost = time.perf_counter() - t0
        self.timings.append(cost)
        self._next = time.monotonic() + max(self.min_interval_s, self.cost_factor * cost)
        return path

    def maybe_refresh(self, result_of: Callable[[], Result]) -> bool:
        """Refresh (running state) unless the last one was too recent (``min_interval_s``,
        ``cost_factor``); True when it refreshed.

        A failure to write (e.g. a full disk) is reported once on stderr and does not stop the
        run; the final report is written by the caller.
        """
        if time.monotonic() < self._next:
            return False
        try:
            self.refresh(result_of(), running=True)
        except Exception as exc:  # noqa: BLE001 - a report refresh never stops the run
            self._next = time.monotonic() + self.min_interval_s
            if not self._warned:
                print(f"sbo.optimize: warning: report refresh failed: {exc}", file=sys.stderr)
                self._warned = True
            return False
        return True
