"""Robust design: one statistic of the per-member losses of N random draws of a query.

A robust query evaluates the same inputs under N random draws, its **members** (common random
numbers: draws ``0 .. N-1`` of one seed for every query, so differences between queries come
from the inputs). Each member has the problem's ordinary loss (the objective of one
evaluation); the query's **robust loss** is one statistic of those N losses
(:data:`STATISTICS`):

* ``mean``: the mean loss;
* ``mean_std``: mean + ``k`` x the standard deviation (population, ``ddof = 0``, so N = 1 gives
  the mean);
* ``cvar`` (default): the conditional value at risk at level ``beta``, the mean of the worst
  ``(1 - beta)`` share of the members (Rockafellar-Uryasev; when ``(1 - beta) N`` is not an
  integer the boundary member counts with its fraction, so N = 1 gives that member's loss);
* ``exceedance``: the share of members that failed or left the goal tolerances.

**A failed member is the worst case.** Its loss is ``max(failure_loss, L_max + 1)``, where
``L_max`` is the largest loss of the query's own successful members and ``failure_loss`` is a
floor the application chooses (about the loss of its worst acceptable outcome). It depends
only on the query's own members, so it is deterministic and the same on resume, and it is never
below any successful member of that query. For ``exceedance`` a failure counts as one
exceedance. A query all of whose members fail is a failed query (status: the most frequent
failure of its members), handled by the loop's failure policy like any failure.

What the surrogate learns (:data:`TARGETS`): ``loss`` (default), the scalar robust loss; or
``stats``, the robust loss plus the mean and standard deviation of every output over the
successful members, as auxiliary outputs of the same network (their objective weight is 0, so
the search and the ranking of queries use the robust loss alone). docs/robust.md has the
measurement behind the default.

Pure functions of the members' outcomes; the settings of :func:`aggregate` are any object with
the attributes of :class:`RobustScoring` (an application's validated config). Nothing here knows
the application.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import Protocol

import numpy as np

from sbo.objective import Objective
from sbo.problems.protocol import Outcome

__all__ = [
    "ROBUST_LOSS",
    "STATISTICS",
    "TARGETS",
    "RobustScoring",
    "aggregate",
    "failure_loss_of",
    "flight_losses",
    "robust_objective",
    "robust_output_names",
    "statistic_of",
]

#: Statistics of the per-member losses a robust query can be scored by.
STATISTICS: tuple[str, ...] = ("mean", "mean_std", "cvar", "exceedance")
#: What the surrogate learns: the scalar robust loss, or it plus per-output statistics.
TARGETS: tuple[str, ...] = ("loss", "stats")
#: Name of the robust-loss output of a robust query.
ROBUST_LOSS = "robust_loss"


class RobustScoring(Protocol):
    """What :func:`aggregate` reads of a robust run's settings (duck-typed).

    Attributes
    ----------
    statistic : str
        One of :data:`STATISTICS`.
    beta : float
        CVaR level in (0, 1).
    k : float
        Sigma multiplier of ``mean_std`` (>= 0).
    failure_loss : float
        Floor of a failed member's loss (> 0; :func:`failure_loss_of`).
    surrogate : str
        One of :data:`TARGETS`.
    """

    statistic: str
    beta: float
    k: float
    failure_loss: float
    surrogate: str


# ------------------------------------------------------------------ per-member losses


def failure_loss_of(landed: np.ndarray, floor: float) -> float:
    """Loss of a failed member: ``max(floor, max(landed) + 1)``, ``landed`` the losses of the
    successful members (``floor`` if there are none)."""
    landed = np.asarray(landed, dtype=float)
    return float(floor) if landed.size == 0 else max(float(floor), float(landed.max()) + 1.0)


def flight_losses(
    outcomes: Sequence[Outcome],
    objective: Objective,
    tolerances: Sequence[float] | None,
    failure_loss: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-member ``(losses, failed, exceeded)``, each shape (N,), of a query's N members.

    ``losses`` has the failure loss (:func:`failure_loss_of`) for failed members; ``exceeded`` is
    true for a failed member or one with any ``|y - target| > tolerance``.
    """
    failed = np.array([not o.ok for o in outcomes], dtype=bool)
    raw = np.array([objective(np.asarray(o.y)) if o.ok else math.nan for o in outcomes], float)
    losses = np.where(failed, failure_loss_of(raw[~failed], failure_loss), raw)
    exceeded = failed.copy()
    if tolerances is not None:
        tol, t = np.asarray(tolerances, dtype=float), np.asarray(objective.targets)
        for i, o in enumerate(outcomes):
            if o.ok:
                exceeded[i] = bool(np.any(np.abs(np.asarray(o.y) - t) > tol))
    return losses, failed, exceeded


def _cvar(losses: np.ndarray, beta: float) -> float:
    worst = np.sort(losses)[::-1]
    m = round((1.0 - beta) * len(worst), 9)  # tail mass in members (rounded: 0.1 * 10 == 1)
    whole = int(math.floor(m))
    total = float(worst[:whole].sum())
    if m > whole:
        total += (m - whole) * float(worst[whole])
    return total / m


def statistic_of(
    losses: np.ndarray, exceeded: np.ndarray, statistic: str, beta: float = 0.9, k: float = 2.0
) -> float:
    """The robust loss of one query from its per-member ``losses`` and ``exceeded`` flags."""
    losses = np.asarray(losses, dtype=float)
    if losses.size == 0:
        raise ValueError("a robust statistic needs at least one flight")
    if statistic == "mean":
        return float(losses.mean())
    if statistic == "mean_std":
        return float(losses.mean() + k * losses.std())
    if statistic == "cvar":
        return _cvar(losses, beta)
    if statistic == "exceedance":
        return float(np.mean(np.asarray(exceeded, dtype=float)))
    raise ValueError(f"unknown robust statistic {statistic!r}; known: {STATISTICS}")


# ------------------------------------------------------------------ the query's outcome


def robust_output_names(target: str, output_names: Sequence[str]) -> tuple[str, ...]:
    """Outputs of a robust query: ``robust_loss`` (+ ``<name>_mean``, ``<name>_std``)."""
    if target == "loss":
        return (ROBUST_LOSS,)
    return (ROBUST_LOSS, *(f"{n}_{s}" for n in output_names for s in ("mean", "std")))


def robust_objective(output_names: Sequence[str]) -> Objective:
    """Objective whose value is exactly the robust loss (target 0; auxiliary weights 0)."""
    n = len(output_names)
    weights = [float(n)] + [0.0] * (n - 1)  # Objective.error averages over outputs
    return Objective(
        targets=(0.0,) * n,
        scales=(1.0,) * n,
        weights=tuple(weights),
        alpha=1.0,
        output_names=tuple(output_names),
    )


def aggregate(
    outcomes: Sequence[Outcome],
    objective: Objective,
    tolerances: Sequence[float] | None,
    config: RobustScoring,
) -> Outcome:
    """The outcome of a robust query from its members' outcomes (in draw order).

    ``config`` gives the statistic and the failure-loss floor (:class:`RobustScoring`).
    """
    outcomes = list(outcomes)
    wall = float(sum(o.wall_s for o in outcomes))
    losses, failed, exceeded = flight_losses(outcomes, objective, tolerances, config.failure_loss)
    counts = Counter(o.status for o in outcomes if not o.ok)
    tally = ", ".join(f"{s} {c}" for s, c in sorted(counts.items()))
    if failed.all():
        status = counts.most_common(1)[0][0]
        first = next(o.reason for o in outcomes if o.status == status)
        return Outcome.failure(
            status, f"all {len(outcomes)} flights failed ({tally}): {first}", wall
        )
    value = statistic_of(losses, exceeded, config.statistic, config.beta, config.k)
    y = [value]
    if config.surrogate == "stats":
        landed = np.array([o.y for o in outcomes if o.ok], dtype=float)
        for j in range(landed.shape[1]):
            y += [float(landed[:, j].mean()), float(landed[:, j].std())]
    reason = f"{int(failed.sum())} of {len(outcomes)} flights failed ({tally})" if tally else ""
    return Outcome(tuple(y), status="ok", reason=reason, wall_s=wall)
