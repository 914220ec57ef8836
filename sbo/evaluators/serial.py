"""In-process evaluation, one task after the other: :class:`SerialEvaluator`."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from sbo.evaluators.base import Task, check_tasks, evaluate_once
from sbo.problems.protocol import Outcome, Problem

__all__ = ["SerialEvaluator"]


class SerialEvaluator:
    """Evaluate in this process, one task after the other (no timeout, no isolation)."""

    workers = 1

    def run(self, problem: Problem, tasks: Sequence[Task]) -> Iterator[tuple[Task, Outcome]]:
        for task in check_tasks(tasks):
            yield task, evaluate_once(problem, task.x)

    def close(self) -> None:
        pass

    def __enter__(self) -> SerialEvaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return "SerialEvaluator()"
