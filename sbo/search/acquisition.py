"""Acquisition through an ensemble on the objective, its multi-start optimisation, batch picking.

The ensemble (:class:`sbo.models.ensemble.Ensemble`) predicts the outputs; the objective turns each
member's prediction into a loss, so at an input ``x`` there are K member losses
``l_k(x) = objective(f_k(x))`` (shape (K, ...)). The acquisitions (all minimised):

* ``"lcb"``: lower confidence bound ``mean_k l_k - kappa * std_k l_k`` (population standard
  deviation over the members); ``kappa = 0`` is the members' mean loss;
* ``"thompson"``: ensemble Thompson sampling, ``l_m(x)`` of one member ``m`` per start (a batch
  slot takes the best start of its own member, so the q slots follow q different members);
* ``"ei"``: minus the expected improvement under the ensemble, ``-mean_k max(best - l_k, 0)``.

:func:`minimise` runs projected Adam from many starts at once inside a box of unit coordinates
(the trust region), :func:`select_batch` picks q of the resulting local minima greedily by value
with a minimum separation from each other and from the evaluated points (so the batch holds no
near-duplicates). docs/ensemble.md has the measurements that chose the default.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import torch

__all__ = [
    "ACQUISITIONS",
    "Acquisition",
    "expected_improvement",
    "lcb",
    "member_losses",
    "minimise",
    "select_batch",
]

#: The acquisitions :class:`Acquisition` knows.
ACQUISITIONS: tuple[str, ...] = ("lcb", "thompson", "ei")


def member_losses(ensemble, objective, x: torch.Tensor, constraints=None) -> torch.Tensor:
    """Objective loss of every member's prediction: ``x`` (..., d) physical -> (K, ...); with
    ``constraints`` (:class:`sbo.search.constraints.Constraints`) their value instead."""
    y = ensemble.forward(x)
    return objective.torch(y) if constraints is None else constraints.loss(objective, y)


def lcb(losses: torch.Tensor, kappa: float) -> torch.Tensor:
    """``mean - kappa * std`` over the members (axis 0); ``kappa = 0``: the mean loss."""
    mean = losses.mean(dim=0)
    if kappa == 0:
        return mean
    var = losses.var(dim=0, unbiased=False)
    return mean - kappa * torch.sqrt(var + 1e-18)  # (the gradient of sqrt at 0 is infinite)


def expected_improvement(losses: torch.Tensor, best: float) -> torch.Tensor:
    """``mean_k max(best - l_k, 0)``: the expected improvement on ``best`` under the ensemble."""
    return torch.clamp(best - losses, min=0.0).mean(dim=0)


@dataclass(frozen=True)
class Acquisition:
    """One acquisition of :data:`ACQUISITIONS` (smaller is better).

    Parameters
    ----------
    name : str
        ``"lcb"``, ``"thompson"`` or ``"ei"``.
    kappa : float
        LCB exploration weight (>= 0), in units of the members' loss spread.
    """

    name: str = "lcb"
    kappa: float = 1.0

    def __post_init__(self) -> None:
        if self.name not in ACQUISITIONS:
            raise ValueError(f"acquisition must be one of {ACQUISITIONS}, got {self.name!r}")
        if not (self.kappa >= 0):
            raise ValueError(f"kappa must be >= 0, got {self.kappa}")

    def __call__(
        self, losses: torch.Tensor, best: float = np.inf, member: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Value for member losses (K, S): shape (S,).

        ``best`` is the best loss observed (``"ei"``); ``member`` (S,) the member of each start
        (``"thompson"``).
        """
        if self.name == "lcb":
            return lcb(losses, self.kappa)
        if self.name == "ei":
            return -expected_improvement(losses, best)
        if member is None:
            raise ValueError("thompson needs the member of every start")
        return losses.gather(0, member[None, :])[0]


def minimise(
    fn: Callable[[torch.Tensor], torch.Tensor],
    starts: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    steps: int,
    lr: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Projected Adam from every start at once, inside the box ``[lo, hi]`` (unit coordinates).

    Parameters
    ----------
    fn : callable
        ``fn(u)`` for ``u`` (S, d) -> (S,) values to minimise (differentiable).
    starts : ndarray, shape (S, d)
        Start points inside the box.
    lo, hi : ndarray, shape (d,)
        The box.
    steps : int
        Adam steps.
    lr : float
        Adam learning rate (unit coordinates).

    Returns
    -------
    u, values : ndarray, shapes (S, d) and (S,)
        The best point each start visited and its value.
    """
    lo_t, hi_t = torch.from_numpy(lo), torch.from_numpy(hi)
    u = torch.from_numpy(np.clip(starts, lo, hi)).clone().requires_grad_(True)
    opt = torch.optim.Adam([u], lr=lr)
    best_u = u.detach().clone()
    best_v = torch.full((len(starts),), np.inf, dtype=torch.float64)
    for step in range(steps + 1):
        opt.zero_grad(set_to_none=True)
        v = fn(u)
        with torch.no_grad():
            better = v < best_v
            best_v = torch.where(better, v, best_v)
            best_u = torch.where(better[:, None], u, best_u)
        if step == steps:
            break
        v.sum().backward()
        opt.step()
        with torch.no_grad():
            u.copy_(torch.maximum(torch.minimum(u, hi_t), lo_t))
    return best_u.numpy(), best_v.numpy()


def select_batch(
    candidates: np.ndarray,
    values: np.ndarray,
    q: int,
    evaluated: np.ndarray,
    min_sep: float,
    groups: Sequence[np.ndarray] | None = None,
) -> list[int]:
    """Greedy batch of up to ``q`` candidate indices, best value first, none near another.

    A candidate is taken when its max-norm distance (unit coordinates) to every evaluated point
    and to every candidate already taken is more than ``min_sep``. With ``groups`` (one boolean
    mask over the candidates per slot, e.g. Thompson sampling's starts of one member) slot ``j``
    takes the best admissible candidate of ``groups[j]``.

    Returns
    -------
    list of int
        Indices into ``candidates`` (fewer than ``q`` when too few are admissible).
    """
    order = np.argsort(values, kind="stable")
    taken: list[int] = []
    ref = np.asarray(evaluated, dtype=float).reshape(-1, candidates.shape[1])

    def admissible(i: int) -> bool:
        pts = np.vstack([ref, candidates[taken]]) if taken else ref
        return len(pts) == 0 or np.max(np.abs(pts - candidates[i]), axis=1).min() > min_sep

    for j in range(q):
        mask = None if groups is None else groups[j % len(groups)]
        for i in order:
            if i in taken or (mask is not None and not mask[i]):
                continue
            if admissible(int(i)):
                taken.append(int(i))
                break
        else:
            if mask is None:
                break  # no admissible candidate left for any slot
    return taken
