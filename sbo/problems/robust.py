"""Robust design: one statistic of the per-flight losses of N dispersed flights of a query.

A robust query flies the same inputs through N dispersion draws (common random numbers: draws
``0 .. N-1`` of one seed for every query, so differences between queries come from the inputs).
Each flight has the problem's ordinary loss (the landing objective of one flight); the query's
**robust loss** is one statistic of those N losses (:data:`STATISTICS`):

* ``mean``: the mean loss;
* ``mean_std``: mean + ``k`` x the standard deviation (population, ``ddof = 0``, so N = 1 gives
  the mean);
* ``cvar`` (default): the conditional value at risk at level ``beta``, the mean of the worst
  ``(1 - beta)`` share of the flights (Rockafellar-Uryasev; when ``(1 - beta) N`` is not an
  integer the boundary flight counts with its fraction, so N = 1 gives that flight's loss);
* ``exceedance``: the share of flights that failed or left the goal tolerances.

**A failed flight is the worst case.** Its loss is ``max(failure_loss, L_max + 1)``, where
``L_max`` is the largest loss of the query's own landed flights and ``failure_loss`` (default 10)
is about the loss of a landing at the structural sink-rate limit (9.6 ft/s: 2 x 7.6 / 0.5 / 3 =
10.1). It depends only on the query's own flights, so it is deterministic and the same on
resume, and it is never below any landed flight of that query. For ``exceedance`` a failure
counts as one exceedance. A query all of whose flights fail is a failed query (status: the most
frequent failure of its flights), handled by the loop's failure policy like any failure.

What the surrogate learns (:data:`TARGETS`): ``loss`` (default), the scalar robust loss; or
``stats``, the robust loss plus the mean and standard deviation of every output over the landed
flights, as auxiliary outputs of the same network (their objective weight is 0, so the search
and the ranking of queries use the robust loss alone). docs/robust.md has the measurement behind
the default.

Pure functions and a validated :class:`RobustConfig`; nothing here knows the landing problem.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from sbo.config import ConfigError
from sbo.objective import Objective
from sbo.problems.protocol import Outcome

__all__ = [
    "ROBUST_LOSS",
    "ROBUST_N_INITIAL",
    "STATISTICS",
    "TARGETS",
    "RobustConfig",
    "aggregate",
    "failure_loss_of",
    "flight_losses",
    "robust_objective",
    "robust_output_names",
    "statistic_of",
]

#: Statistics of the per-flight losses a robust query can be scored by.
STATISTICS: tuple[str, ...] = ("mean", "mean_std", "cvar", "exceedance")
#: What the surrogate learns: the scalar robust loss, or it plus per-output statistics.
TARGETS: tuple[str, ...] = ("loss", "stats")
#: Initial-design size of a robust run unless set (each point costs N flights; the still-air
#: default is 400).
ROBUST_N_INITIAL = 100
#: Name of the robust-loss output of a robust query.
ROBUST_LOSS = "robust_loss"
_TURBULENCE = ("none", "light", "moderate", "severe")


@dataclass(frozen=True)
class RobustConfig:
    """The ``[robust]`` table (and ``--robust N``).

    Attributes
    ----------
    n : int
        Dispersed flights per query (>= 1).
    seed : int
        Seed of the draws: every query flies draws ``(seed, 0) .. (seed, n - 1)``.
    statistic : str
        One of :data:`STATISTICS` (default ``"cvar"``).
    beta : float
        CVaR level in (0, 1): the mean of the worst ``1 - beta`` share (default 0.9).
    k : float
        Sigma multiplier of ``mean_std`` (>= 0, default 2).
    failure_loss : float
        Floor of a failed flight's loss (> 0, default 10; module docstring).
    surrogate : str
        One of :data:`TARGETS` (default ``"loss"``).
    turbulence : str
        Turbulence level of the default dispersion set (``none``/``light``/``moderate``/
        ``severe``; a dispersion table's own ``turbulence`` wins).
    dispersions : str or dict
        A dispersion TOML file, or an inline ``[robust.dispersions]`` table (empty: the default
        set at ``turbulence``).
    """

    n: int = 16
    seed: int = 0
    statistic: str = "cvar"
    beta: float = 0.9
    k: float = 2.0
    failure_loss: float = 10.0
    surrogate: str = "loss"
    turbulence: str = "moderate"
    dispersions: Any = field(default_factory=dict)

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ConfigError:
            return ConfigError(f"robust.{name} {why}, got {getattr(self, name)!r}")

        for name in ("n", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer):
                raise bad(name, "must be an integer")
        if self.n < 1:
            raise bad("n", "must be >= 1 (flights per query)")
        if self.seed < 0:
            raise bad("seed", "must be >= 0")
        if self.statistic not in STATISTICS:
            raise bad("statistic", f"must be one of {', '.join(STATISTICS)}")
        if not (0.0 < float(self.beta) < 1.0):
            raise bad("beta", "must be in (0, 1)")
        if not (math.isfinite(self.k) and self.k >= 0):
            raise bad("k", "must be a finite number >= 0")
        if not (math.isfinite(self.failure_loss) and self.failure_loss > 0):
            raise bad("failure_loss", "must be a finite number > 0")
        if self.surrogate not in TARGETS:
            raise bad("surrogate", f"must be one of {', '.join(TARGETS)}")
        if self.turbulence not in _TURBULENCE:
            raise bad("turbulence", f"must be one of {', '.join(_TURBULENCE)}")
        if not isinstance(self.dispersions, str | Mapping):
            raise bad("dispersions", "must be a file name or a table")
        for name in ("beta", "k", "failure_loss"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "seed", int(self.seed))
        if isinstance(self.dispersions, Mapping):
            object.__setattr__(self, "dispersions", dict(self.dispersions))

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any]) -> RobustConfig:
        """From a ``[robust]`` table; unknown keys are a :class:`ConfigError` naming them."""
        names = list(cls.__dataclass_fields__)
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise ConfigError(
                f"unknown config key(s) {', '.join('robust.' + k for k in unknown)}; "
                f"known: {', '.join(names)}"
            )
        try:
            return cls(**dict(table))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError(f"robust: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (store fingerprints, results)."""
        return asdict(self)


# ------------------------------------------------------------------ per-flight losses


def failure_loss_of(landed: np.ndarray, floor: float) -> float:
    """Loss of a failed flight: ``max(floor, max(landed) + 1)`` (``floor`` with none landed)."""
    landed = np.asarray(landed, dtype=float)
    return float(floor) if landed.size == 0 else max(float(floor), float(landed.max()) + 1.0)


def flight_losses(
    outcomes: Sequence[Outcome],
    objective: Objective,
    tolerances: Sequence[float] | None,
    failure_loss: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-flight ``(losses, failed, exceeded)``, each shape (N,).

    ``losses`` has the failure loss (:func:`failure_loss_of`) for failed flights; ``exceeded`` is
    true for a failed flight or one with any ``|y - target| > tolerance``.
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
    m = round((1.0 - beta) * len(worst), 9)  # tail mass in flights (rounded: 0.1 * 10 == 1)
    whole = int(math.floor(m))
    total = float(worst[:whole].sum())
    if m > whole:
        total += (m - whole) * float(worst[whole])
    return total / m


def statistic_of(
    losses: np.ndarray, exceeded: np.ndarray, statistic: str, beta: float = 0.9, k: float = 2.0
) -> float:
    """The robust loss of one query from its per-flight ``losses`` and ``exceeded`` flags."""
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
    config: RobustConfig,
) -> Outcome:
    """The outcome of a robust query from its flights' outcomes (in draw order)."""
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
