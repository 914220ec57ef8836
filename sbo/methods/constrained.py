"""What the method framework does with a problem's output constraints (``constraint_outputs``).

The ranking of the told records (:func:`constrained_best`, by
:func:`sbo.search.constraints.rank_key`: the lowest-loss feasible record, else the one with the
largest smallest constraint output) and the ``results.json`` summary
(:func:`constraint_summary`). The search side is :mod:`sbo.search.constraints`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from sbo.search.constraints import Constraints, constraint_indices, feasible, rank_key

__all__ = [
    "best_by_rank",
    "constrained_best",
    "constraint_extra",
    "constraint_indices",
    "constraint_summary",
    "loop_constraints",
]


def best_by_rank(
    records: Sequence[Any], loss: Callable[[Any], float], indices: Sequence[int]
) -> Any:
    """The first successful record by the constrained rank (ties: first in ``records``)."""
    best, best_key = None, None
    for rec in records:
        key = rank_key(rec.outputs if rec.ok else None, loss(rec), indices)
        if key[0] < 2 and (best_key is None or key < best_key):
            best, best_key = rec, key
    return best


def constrained_best(loop: Any, before_iteration: int | None = None) -> Any:
    """:meth:`MethodLoop.best_record` with constraints: :func:`best_by_rank` of the loop's
    records (those of its queries before ``before_iteration`` only, if given)."""
    recs = [
        r
        for r in loop.records
        if before_iteration is None
        or not r.key.startswith(loop.query_prefix)
        or r.iteration < before_iteration
    ]
    return best_by_rank(recs, loop.loss, constraint_indices(loop.problem))


def loop_constraints(loop: Any) -> Constraints | None:
    """The loop's output constraints in the mode of its successful records (None: none)."""
    idx = constraint_indices(loop.problem)
    return Constraints.of(idx, (r.outputs for r in loop.records if r.ok)) if idx else None


def constraint_extra(loop: Any) -> dict[str, Any]:
    """``{"constraints": constraint_summary(loop)}``, or ``{}`` without constraints."""
    summary = constraint_summary(loop)
    return {} if summary is None else {"constraints": summary}


def constraint_summary(loop: Any) -> dict[str, Any] | None:
    """``results.json`` ``extra.constraints`` of a :class:`~sbo.methods.loop.MethodLoop`: the
    constraint outputs, the mode now, the feasible simulations and each query's search mode
    (key order; None for a query whose proposal recorded none). None without constraints."""
    c = loop_constraints(loop)
    if c is None:
        return None
    names = [loop.problem.output_names[i] for i in c.indices]
    modes = []
    for rec in loop.simulated():
        if rec.key.startswith(loop.query_prefix):
            stats = loop._get_meta(f"proposal/{rec.key}") or {}
            modes.append(stats.get("constraint_mode"))
    n_ok = sum(1 for r in loop.simulated() if r.ok and feasible(r.outputs, c.indices))
    return {"outputs": names, "mode": c.mode, "n_feasible": n_ok, "modes": modes}
