"""A Python function as a :class:`~sbo.problems.protocol.Problem`: :class:`CallableProblem`.

What the function may return, and how failures become outcomes, is described in
:mod:`sbo.problems`. The problem pickles by *reference* (the ``"module:function"`` string), so it
ships to process and Dask workers cheaply.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from sbo.problems.protocol import Outcome, statuses_of
from sbo.problems.spec import ProblemSpecError, Space, resolve_target, to_outcome

__all__ = ["CallableProblem"]


class CallableProblem(Space):
    """A Python function ``f(x: dict[str, float]) -> dict | sequence | Outcome`` as a Problem.

    Parameters
    ----------
    target : str or callable
        ``"module:function"`` (resolved now, and again in each worker), or a module-level callable.
    inputs : mapping name -> [low, high], optional
        Input names in vector order with their bounds (or ``input_names`` + ``bounds``).
    outputs : sequence of str
        Output names (alias ``output_names``).
    nominal : mapping or sequence, optional
        Starting design (default: box centre).
    problem_id : str, optional
        Identity for store fingerprints (default ``"callable:<target>"``).
    failure_statuses : sequence of str, optional
        The function's own failure kinds (statuses beyond ``ok``, ``infeasible``, ``diverged``,
        ``timeout``, ``error``) it may return, e.g. ``["crashed"]``.
    """

    def __init__(
        self,
        target: str | Callable[..., Any],
        *,
        inputs: Mapping[str, Sequence[float]] | None = None,
        input_names: Sequence[str] | None = None,
        bounds: Any = None,
        outputs: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        nominal: Any = None,
        problem_id: str | None = None,
        failure_statuses: Sequence[str] | None = None,
    ) -> None:
        self._init_space(
            inputs, input_names, bounds, outputs, output_names, nominal, failure_statuses
        )
        if isinstance(target, str):
            self.target = target.strip()
            self._fn: Callable[..., Any] | None = resolve_target(self.target)
        elif callable(target):
            mod, qual = getattr(target, "__module__", None), getattr(target, "__qualname__", "")
            self.target = f"{mod}:{qual}" if mod and "<" not in qual else repr(target)
            self._fn = target
        else:
            raise ProblemSpecError(
                f"target must be 'module:function' or a callable, got {target!r}"
            )
        self.problem_id = problem_id or f"callable:{self.target}"

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if ":" in self.target and "<" not in self.target and " " not in self.target:
            state["_fn"] = None  # re-imported in the worker
        return state

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Call the function with ``{name: value}``; never raises."""
        t0 = time.perf_counter()
        try:
            if self._fn is None:
                self._fn = resolve_target(self.target)
            result = self._fn(self._inputs(x))
        except Exception as exc:
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        return to_outcome(result, self.output_names, time.perf_counter() - t0, statuses_of(self))

    def __repr__(self) -> str:
        return f"CallableProblem({self.target!r}, inputs={list(self.input_names)})"
