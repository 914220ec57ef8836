"""TuRBO-style trust region: a box around the best point that grows on success, shrinks on failure.

After Eriksson et al. (2019), "Scalable Global Optimization via Local Bayesian Optimization"
(TuRBO-1), in unit coordinates (the input box mapped to [0, 1]^d). The region is the hypercube of
side ``length`` centred on the best evaluated point, intersected with [0, 1]^d. After every
iteration (a batch of q queries):

* the batch is a **success** when its best loss improves the best loss so far by more than
  ``improvement * |best|`` (TuRBO: 1e-3), else a **failure**; a success resets the failure
  count and a failure the success count;
* after ``success_tol`` consecutive successes (TuRBO: 3) the length doubles, capped at
  ``length_max`` (1.6: the whole box from any centre);
* after ``fail_tol`` consecutive failures it halves; TuRBO's ``fail_tol = ceil(max(4 / q, d / q))``
  is the default (``fail_tol = 0``);
* when it falls below ``length_min`` (TuRBO: 0.5**7) the region restarts at ``length_init``
  (TuRBO: 0.8; here 0.4, measured in docs/ensemble.md) with both counts reset. TuRBO restarts with a fresh design; here the data is kept,
  and the centre stays the best point, so a restart widens the search around it again.

The state is a pure function of the told history (:func:`replay`: the initial data's best loss
and every batch's losses, in order), so a resumed run re-derives it exactly.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from sbo.config import ConfigError

__all__ = [
    "TrustRegionConfig",
    "TrustRegionState",
    "fail_tolerance",
    "region",
    "replay",
    "start",
    "update",
]


@dataclass(frozen=True)
class TrustRegionConfig:
    """The trust region's constants (TuRBO's, but ``length_init`` 0.4 instead of 0.8: measured in
    docs/ensemble.md; ``[method]`` keys ``tr_<name>``).

    Attributes
    ----------
    enabled : bool
        False: the region is the whole box (no guard).
    length_init, length_min, length_max : float
        Initial, restart-threshold and largest side length, unit coordinates.
    success_tol : int
        Consecutive successes that double the length.
    fail_tol : int
        Consecutive failures that halve it (0: ``ceil(max(4 / q, d / q))``).
    improvement : float
        Relative improvement of the best loss that counts as a success.
    """

    enabled: bool = True
    length_init: float = 0.4
    length_min: float = 0.5**7
    length_max: float = 1.6
    success_tol: int = 3
    fail_tol: int = 0
    improvement: float = 1e-3

    def __post_init__(self) -> None:
        if not (0 < self.length_min <= self.length_init <= self.length_max <= 2.0):
            raise ConfigError(
                "method.tr_length_min, tr_length_init, tr_length_max must satisfy "
                f"0 < min <= init <= max <= 2, got {self.length_min}, {self.length_init}, "
                f"{self.length_max}"
            )
        if self.success_tol < 1 or self.fail_tol < 0:
            raise ConfigError(
                f"method.tr_success_tol must be >= 1 and tr_fail_tol >= 0, got "
                f"{self.success_tol}, {self.fail_tol}"
            )
        if not (0 <= self.improvement < 1):
            raise ConfigError(f"method.tr_improvement must be in [0, 1), got {self.improvement}")

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class TrustRegionState:
    """Where the trust region is after some iterations.

    Attributes
    ----------
    length : float
        Side length, unit coordinates.
    successes, failures : int
        Current consecutive counts.
    restarts : int
        Restarts so far.
    best : float
        Best loss so far (inf: none finite yet).
    iterations : int
        Iterations (batches) replayed.
    """

    length: float
    successes: int = 0
    failures: int = 0
    restarts: int = 0
    best: float = math.inf
    iterations: int = 0

    def to_dict(self) -> dict:
        d = asdict(self)
        d["best"] = self.best if math.isfinite(self.best) else None
        return d


def fail_tolerance(config: TrustRegionConfig, d: int, q: int) -> int:
    """Consecutive failures that halve the length: ``config.fail_tol`` or TuRBO's rule."""
    if config.fail_tol > 0:
        return config.fail_tol
    return math.ceil(max(4.0 / q, d / q))


def start(config: TrustRegionConfig, initial_best: float) -> TrustRegionState:
    """The state before the first iteration."""
    return TrustRegionState(length=config.length_init, best=float(initial_best))


def update(
    state: TrustRegionState, losses: Iterable[float], config: TrustRegionConfig, fail_tol: int
) -> TrustRegionState:
    """The state after one more iteration whose queries had ``losses`` (inf: failed)."""
    new = min((float(v) for v in losses), default=math.inf)
    if math.isfinite(state.best):
        success = new < state.best - config.improvement * abs(state.best)
    else:
        success = math.isfinite(new)
    succ, fail = (state.successes + 1, 0) if success else (0, state.failures + 1)
    length = state.length
    if succ >= config.success_tol:
        length, succ = min(2.0 * length, config.length_max), 0
    elif fail >= fail_tol:
        length, fail = length / 2.0, 0
    restarts = state.restarts
    if length < config.length_min:
        length, succ, fail, restarts = config.length_init, 0, 0, restarts + 1
    return replace(
        state,
        length=length,
        successes=succ,
        failures=fail,
        restarts=restarts,
        best=min(state.best, new),
        iterations=state.iterations + 1,
    )


def replay(
    config: TrustRegionConfig,
    d: int,
    q: int,
    initial_best: float,
    batches: Sequence[Sequence[float]],
) -> TrustRegionState:
    """The state after ``batches`` (each the losses of one iteration's queries, in order)."""
    state, tol = start(config, initial_best), fail_tolerance(config, d, q)
    for losses in batches:
        state = update(state, losses, config, tol)
    return state


def region(
    center: np.ndarray, length: float, enabled: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The trust region ``[lo, hi]`` (unit coordinates): the cube of side ``length`` about
    ``center``, intersected with [0, 1]^d (the whole cube when not ``enabled``)."""
    c = np.asarray(center, dtype=float)
    if not enabled:
        return np.zeros_like(c), np.ones_like(c)
    return np.clip(c - length / 2.0, 0.0, 1.0), np.clip(c + length / 2.0, 0.0, 1.0)
