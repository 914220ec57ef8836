"""What a method provides to propose asynchronously (``--async N``, :mod:`sbo.methods.asynchronous`).

:class:`LaneHooks` is a base of :class:`~sbo.methods.loop.MethodLoop`: the defaults here serve
a method whose proposal of query ``i`` is ``propose(i)`` on the records it holds; the ensemble
and the surrogate override what differs (their budget, the tuning a proposal waits for, the
constructor's arguments and the metadata a lane needs).
"""

from __future__ import annotations

from typing import Any

from sbo.config import LoopConfig
from sbo.methods.screening import SEARCHES_META
from sbo.methods.stopping import no_proposal_reason, stop_before

__all__ = ["LaneHooks"]


class LaneHooks:
    """The asynchronous hooks of a :class:`~sbo.methods.loop.MethodLoop` (see module docstring)."""

    #: whether the method's proposal of query ``i`` is a function of the records it sees and of
    #: ``i`` alone, so it can be computed from a lagged information set (``--async``)
    supports_async: bool = True

    def checked_lanes(self, lanes: Any) -> int:
        """``lanes`` (``--async``) when this method takes it (ValueError otherwise)."""
        if isinstance(lanes, bool) or not isinstance(lanes, int) or lanes < 1:
            raise ValueError(f"lanes (--async) must be an integer >= 1, got {lanes!r}")
        if lanes > 1 and not self.supports_async:
            raise ValueError(
                f"method {self.method!r} does not propose asynchronously (--async); "  # type: ignore[attr-defined]
                "surrogate and ensemble (batch 1) do"
            )
        return lanes

    def stop_config(self) -> LoopConfig:
        """The configuration the stopping rules read (a method may shorten the budget)."""
        return self.config

    def async_stop_before(self, i: int, visible: int) -> str | None:
        """Why the run stops before proposing query ``i`` from the queries ``< visible``."""
        best = self.best_record(before_iteration=visible)
        tol, targets = self._tolerances, self.objective.targets

        def best_loss(j: int) -> float:
            return self._best_loss(min(j, visible))

        return stop_before(i, self.stop_config(), best, targets, tol, best_loss)

    def async_dependencies(self, i: int) -> tuple[int, ...]:
        """Earlier queries whose proposal must be stored before query ``i``'s is computed (the
        surrogate's tuning); here none."""
        return ()

    def lane_kwargs(self) -> dict[str, Any]:
        """The constructor's method-specific arguments, to build this method in a lane."""
        return {}

    def lane_meta_keys(self, i: int) -> list[str]:
        """The metadata query ``i``'s proposal reads: its screened searches so far."""
        return [SEARCHES_META + self.query_key(i)]

    def async_tasks(self, i: int) -> tuple[list, str | None]:
        """Query ``i``'s task from the records this loop holds (no stopping rule: the caller's),
        or ``([], reason)``."""
        from sbo.evaluators import Task

        x, stats = self.propose(i)  # type: ignore[attr-defined]
        if x is None:
            return [], no_proposal_reason(stats)
        self._put_meta(f"proposal/{self.query_key(i)}", stats)
        return [Task(key=self.query_key(i), x=tuple(float(v) for v in x))], None
