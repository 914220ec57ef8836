"""TuRBO-1 / SCBO trust region of the ``turbo`` and ``scbo`` baselines, as pure functions.

After Eriksson et al. (2019), "Scalable Global Optimization via Local Bayesian Optimization"
(NeurIPS; TuRBO-1) and Eriksson & Poloczek (2021), "Scalable Constrained Bayesian Optimization"
(AISTATS; SCBO), in the unit cube, one query per iteration (q = 1):

* the region is a hyper-rectangle centred on the incumbent whose sides are the base ``length``
  times the GP's ARD length-scales normalised to geometric mean 1 (:func:`region`), clipped to
  [0, 1]^d; ``length`` starts at 0.8, is capped at 1.6 and doubles after ``success_tol`` (3)
  consecutive successes, halves after ``fail_tol = ceil(max(4 / q, d / q))`` consecutive failures
  (:func:`resize`);
* a query is a **success** (:func:`turbo_success`) when its loss improves the region's best loss
  by more than ``1e-3 * |best|``; SCBO's rule (:func:`scbo_success`) compares feasible points by
  loss and, while the incumbent violates, any point by its total violation;
* when ``length`` falls below ``length_min`` (0.5**7) the region **restarts**: a fresh scrambled
  Sobol design of ``restart_points`` points is evaluated and the new region (length 0.8, counts 0)
  is centred on its best point; as in TuRBO-1, the objective GP of the new region sees only the
  data evaluated since the restart (:attr:`LocalState.start`).

The state is a pure function of the told history (:func:`replay` folds the losses and
violations of every told point after the initial data), so a run killed and resumed re-derives
it from the store exactly: nothing about the region is kept outside the store.

The rules follow the BoTorch TuRBO-1 and SCBO tutorials (``update_state``), except
``success_tol`` 3 (the paper's; the tutorials use 10) and the restart, which the tutorials leave
to the user (they stop when it triggers).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from sbo.search.trust_region import TrustRegionConfig, fail_tolerance

__all__ = [
    "LocalState",
    "TURBO_REGION",
    "candidates",
    "initial_state",
    "region",
    "replay",
    "resize",
    "scbo_success",
    "told",
    "turbo_success",
]

#: TuRBO-1's constants (the paper's): length 0.8 in [0.5**7, 1.6], 3 successes, 1e-3 improvement
TURBO_REGION = TrustRegionConfig(length_init=0.8, length_min=0.5**7, length_max=1.6)


@dataclass(frozen=True)
class LocalState:
    """The trust region after some told points (see module docstring).

    Attributes
    ----------
    length : float
        Base side length, unit coordinates.
    successes, failures : int
        Current consecutive counts.
    restarts : int
        Restarts so far.
    best : float
        The incumbent's loss in the current region (inf: no feasible point in it yet).
    best_violation : float
        The incumbent's total constraint violation (0: feasible; inf: the region has no data).
    start : int
        Index, in the told data (initial data first), of the current region's first point.
    design_left : int
        Points of the restart's Sobol design still to be proposed (0: the region is running).
    told : int
        Points told after the initial data.
    """

    length: float
    successes: int = 0
    failures: int = 0
    restarts: int = 0
    best: float = math.inf
    best_violation: float = math.inf
    start: int = 0
    design_left: int = 0
    told: int = 0

    def to_dict(self) -> dict:
        """JSON-friendly form (inf as None)."""
        d = asdict(self)
        for k in ("best", "best_violation"):
            d[k] = d[k] if math.isfinite(d[k]) else None
        return d


def turbo_success(best: float, loss: float, improvement: float = 1e-3) -> bool:
    """TuRBO's success test: ``loss < best - improvement * |best|`` (any finite loss when the
    region has no finite best; a failure, ``inf``, never)."""
    if not math.isfinite(loss):
        return False
    if not math.isfinite(best):
        return True
    return loss < best - improvement * abs(best)


def scbo_success(
    best: float, best_violation: float, loss: float, violation: float, improvement: float = 1e-3
) -> bool:
    """SCBO's success test (its tutorial's ``update_state``, q = 1): a feasible point
    (``violation == 0``) succeeds when it improves the loss as in TuRBO or the incumbent violates;
    an infeasible one when its total violation is below the incumbent's."""
    if violation <= 0:
        return best_violation > 0 or turbo_success(best, loss, improvement)
    return violation < best_violation


def resize(
    state: LocalState, success: bool, config: TrustRegionConfig, fail_tol: int
) -> LocalState:
    """Counts and length after one more query (expand x2 after ``success_tol`` successes, capped
    at ``length_max``; shrink /2 after ``fail_tol`` failures); no restart here."""
    succ, fail = (state.successes + 1, 0) if success else (0, state.failures + 1)
    length = state.length
    if succ >= config.success_tol:
        length, succ = min(2.0 * length, config.length_max), 0
    elif fail >= fail_tol:
        length, fail = length / 2.0, 0
    return replace(state, length=length, successes=succ, failures=fail)


def _better(loss: float, violation: float, best: float, best_violation: float) -> bool:
    """Incumbent order: less violation first, then lower loss."""
    return (violation, loss) < (best_violation, best)


def initial_state(
    losses: Sequence[float], violations: Sequence[float], config: TrustRegionConfig
) -> LocalState:
    """The state after the initial data (``losses``, ``violations`` per point, in key order)."""
    state = LocalState(length=config.length_init)
    for loss, v in zip(losses, violations, strict=True):
        if _better(float(loss), float(v), state.best, state.best_violation):
            state = replace(state, best=float(loss), best_violation=float(v))
    return state


def told(
    state: LocalState,
    loss: float,
    violation: float,
    config: TrustRegionConfig,
    fail_tol: int,
    *,
    n_before: int,
    restart_points: int,
    constrained: bool = False,
) -> LocalState:
    """The state after one more told point (index ``n_before`` in the told data).

    Parameters
    ----------
    state : LocalState
        Before the point.
    loss : float
        Its loss (inf: failed).
    violation : float
        Its total constraint violation (0: feasible).
    config : TrustRegionConfig
        The region's constants.
    fail_tol : int
        Consecutive failures that halve the length.
    n_before : int
        Points told before it, initial data included (its index in the data).
    restart_points : int
        Size of a restart's Sobol design.
    constrained : bool
        SCBO's success rule and incumbent (:func:`scbo_success`) instead of TuRBO's.
    """
    loss, violation = float(loss), float(violation)
    state = replace(state, told=state.told + 1)
    if state.design_left > 0:  # a restart design point: it only competes for the incumbent
        if _better(loss, violation, state.best, state.best_violation):
            state = replace(state, best=loss, best_violation=violation)
        return replace(state, design_left=state.design_left - 1)
    if constrained:
        success = scbo_success(
            state.best, state.best_violation, loss, violation, config.improvement
        )
        if success:
            state = replace(state, best=loss, best_violation=violation)
    else:
        success = turbo_success(state.best, loss, config.improvement)
        if _better(loss, violation, state.best, state.best_violation):
            state = replace(state, best=loss, best_violation=violation)
    state = resize(state, success, config, fail_tol)
    if state.length < config.length_min:  # restart: a fresh design, a fresh region after it
        state = replace(
            state,
            length=config.length_init,
            successes=0,
            failures=0,
            restarts=state.restarts + 1,
            best=math.inf,
            best_violation=math.inf,
            start=n_before + 1,
            design_left=restart_points,
        )
    return state


def replay(
    losses: Sequence[float],
    violations: Sequence[float],
    n_initial: int,
    d: int,
    *,
    config: TrustRegionConfig = TURBO_REGION,
    restart_points: int,
    constrained: bool = False,
) -> LocalState:
    """The state after every told point: ``losses`` / ``violations`` of the whole told data
    (the ``n_initial`` initial points first), folded by :func:`told` (q = 1)."""
    state = initial_state(losses[:n_initial], violations[:n_initial], config)
    tol = fail_tolerance(config, d, 1)
    for k in range(n_initial, len(losses)):
        state = told(
            state,
            losses[k],
            violations[k],
            config,
            tol,
            n_before=k,
            restart_points=restart_points,
            constrained=constrained,
        )
    return state


def region(
    center: np.ndarray, length: float, lengthscales: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The trust region ``(lo, hi)`` in the unit cube: sides ``length * w`` about ``center``,
    ``w`` the ARD ``lengthscales`` over their geometric mean (TuRBO-1; all 1 when None), clipped
    to [0, 1]^d."""
    c = np.asarray(center, dtype=float)
    if lengthscales is None:
        w = np.ones_like(c)
    else:
        ls = np.asarray(lengthscales, dtype=float).reshape(-1)
        w = ls / ls.mean()
        w = w / np.prod(w) ** (1.0 / len(w))
    half = w * length / 2.0
    return np.clip(c - half, 0.0, 1.0), np.clip(c + half, 0.0, 1.0)


def candidates(center: np.ndarray, lo: np.ndarray, hi: np.ndarray, n: int, seed: int) -> np.ndarray:
    """``n`` Thompson-sampling candidates (n, d) in ``[lo, hi]``: a scrambled Sobol sample of the
    region of which each dimension replaces the centre's coordinate with probability
    ``min(20 / d, 1)`` (at least one dimension per candidate; TuRBO's perturbation mask)."""
    import warnings

    from scipy.stats import qmc

    c = np.asarray(center, dtype=float)
    d = len(c)
    rng = np.random.default_rng(seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "balance properties" for n != 2**m
        pert = qmc.Sobol(d=d, scramble=True, seed=rng).random(n)
    pert = lo + (hi - lo) * pert
    mask = rng.random((n, d)) <= min(20.0 / d, 1.0)
    none = np.flatnonzero(~mask.any(axis=1))
    mask[none, rng.integers(0, d, size=len(none))] = True
    return np.where(mask, pert, c[None, :])
