"""Chance-constraint estimates: is P(violate) <= 1 - level, judged from N random members?

A chance constraint asks that a share ``level`` of random members meet a bound (one-sided
3 sigma: ``level = 0.99865``, allowed ``1 - level = 0.135 %``). A query has only N members
(N = 16: none of them is expected to violate), so the probability must be estimated. Each
member gives one **margin** per side of the bound (>= 0: met; NaN: the member failed and lacks
the quantity, which counts as a violation). Two estimators (:data:`ESTIMATORS`):

* ``normal`` (normal tail, first-order reliability): over the successful members, each side's
  margins are taken as normal with the sample mean ``mu`` and standard deviation ``s``
  (``ddof = 1``), so ``P(side violated) = Phi(-mu / s)`` (with ``s = 0``: 0 if ``mu >= 0``,
  else 1); the sides of a window add. Failed members are handled apart, by their count:
  ``P(violate) = k_f / N + (1 - k_f / N) * P(violate | ok)``, so a query with ``k_f`` failures
  among N has ``P(violate) >= k_f / N``. A *count* constraint (a 0/1 or integer quantity, where
  a normal tail means nothing) uses the share of violating members instead of the normal tail.
  Its margin in the quantity's unit is ``mu - z_p s`` (``z_p = Phi^-1(level)``, 3.0 at
  99.865 %), the smallest over the sides (:attr:`ChanceEstimate.unit_margin`).
* ``beta`` (count, Beta posterior): ``k`` violating members (failures included) of N; with the
  Jeffreys prior Beta(1/2, 1/2) the posterior of P is Beta(k + 1/2, N - k + 1/2) and the
  estimate is its mean ``(k + 1/2) / (N + 1)``. It needs no model of the margins, but it
  cannot tell 3 sigma apart below about N = 370 (at k = 0 the estimate is above 0.135 %).

The **normalised margin** of an estimate ``p`` is ``Phi^-1(1 - p) - z_p`` (the reliability
index of ``p`` minus the one required), clipped to [-:data:`Z_CLIP`, :data:`Z_CLIP`]: >= 0 exactly
when ``p <= 1 - level``, dimensionless, so the constraints of every requirement weigh alike in a
search (:mod:`sbo.search.constraints`). docs/robust.md measures the estimators against a
brute-force Monte Carlo of an analytic problem.

Pure functions of arrays; nothing here knows the application.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import beta as beta_dist
from scipy.stats import norm

__all__ = [
    "ESTIMATORS",
    "Z_CLIP",
    "ChanceEstimate",
    "beta_estimate",
    "estimate",
    "normal_tail",
    "normalised_margin",
    "z_of",
]

#: Estimators of P(violate) from N members.
ESTIMATORS: tuple[str, ...] = ("normal", "beta")
#: Largest |normalised margin| (z units; Phi(-8) = 6e-16, below what any N can resolve).
Z_CLIP = 8.0


def z_of(level: float) -> float:
    """``Phi^-1(level)``: 3.0 at 0.99865 (the one-sided 3-sigma level)."""
    return float(norm.ppf(level))


def normalised_margin(p: float, level: float) -> float:
    """``Phi^-1(1 - p) - Phi^-1(level)`` clipped to +-:data:`Z_CLIP`: >= 0 iff ``p <= 1 - level``."""
    z = math.inf if p <= 0.0 else (-math.inf if p >= 1.0 else float(norm.isf(p)))
    return float(np.clip(z - z_of(level), -Z_CLIP, Z_CLIP))


@dataclass(frozen=True)
class ChanceEstimate:
    """One constraint's estimate over N members.

    Attributes
    ----------
    estimator : str
        One of :data:`ESTIMATORS`.
    p_violate : float
        Estimated probability that a member violates the constraint (failures included).
    margin : float
        :func:`normalised_margin` of ``p_violate`` (z units; >= 0: the constraint holds).
    unit_margin : float
        ``normal``: the smallest ``mu - z_p s`` over the sides, in the margin's unit (NaN for a
        count constraint, for ``beta`` or with fewer than 2 successful members).
    p_upper : float
        ``beta``: the 95 % quantile of the posterior; ``normal``: NaN.
    n, k_failed, k_violated : int
        Members, failed members, members violating (failed ones included).
    """

    estimator: str
    p_violate: float
    margin: float
    unit_margin: float
    p_upper: float
    n: int
    k_failed: int
    k_violated: int


def _counts(sides: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(margins (S, N), failed (N,), violated (N,))`` of the sides' member margins."""
    m = np.atleast_2d(np.asarray([np.asarray(s, dtype=float) for s in sides]))
    if m.size == 0 or m.shape[1] == 0:
        raise ValueError("a chance estimate needs at least one member")
    failed = np.isnan(m).any(axis=0)
    violated = failed | np.any(np.where(np.isnan(m), 0.0, m) < 0.0, axis=0)
    return m, failed, violated


def normal_tail(sides: Sequence[np.ndarray], level: float, count: bool = False) -> ChanceEstimate:
    """The ``normal`` estimate (module docstring) from the members' margins of each side.

    Parameters
    ----------
    sides : sequence of arrays, each shape (N,)
        Per side of the bound, the N members' margins (>= 0 met; NaN: failed member).
    level : float
        Required share of members meeting it, in (0, 1).
    count : bool
        A count constraint: the share of violating successful members replaces the normal tail.
    """
    m, failed, violated = _counts(sides)
    n, k_f = m.shape[1], int(failed.sum())
    ok = m[:, ~failed]
    unit = math.nan
    if ok.shape[1] == 0:
        p_ok = 1.0
    elif count or ok.shape[1] < 2:
        p_ok = float(np.mean(np.any(ok < 0.0, axis=0)))
    else:
        mu, s = ok.mean(axis=1), ok.std(axis=1, ddof=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            tail = np.where(s > 0, norm.cdf(-mu / np.where(s > 0, s, 1.0)), (mu < 0).astype(float))
        p_ok = float(min(1.0, tail.sum()))
        unit = float(np.min(mu - z_of(level) * s))
    p = k_f / n + (1.0 - k_f / n) * p_ok
    return ChanceEstimate(
        "normal", p, normalised_margin(p, level), unit, math.nan, n, k_f, int(violated.sum())
    )


def beta_estimate(
    sides: Sequence[np.ndarray], level: float, upper_quantile: float = 0.95
) -> ChanceEstimate:
    """The ``beta`` estimate (module docstring): Jeffreys posterior of P from the count."""
    m, failed, violated = _counts(sides)
    n, k = m.shape[1], int(violated.sum())
    p = (k + 0.5) / (n + 1.0)
    upper = float(beta_dist.ppf(upper_quantile, k + 0.5, n - k + 0.5))
    return ChanceEstimate(
        "beta", p, normalised_margin(p, level), math.nan, upper, n, int(failed.sum()), k
    )


def estimate(
    estimator: str, sides: Sequence[np.ndarray], level: float, count: bool = False
) -> ChanceEstimate:
    """The estimate of ``estimator`` (one of :data:`ESTIMATORS`)."""
    if estimator == "normal":
        return normal_tail(sides, level, count)
    if estimator == "beta":
        return beta_estimate(sides, level)
    raise ValueError(f"unknown chance estimator {estimator!r}; known: {ESTIMATORS}")
