"""The product's batch input search with the path of every start vector recorded (analysis 6).

:func:`recorded_search` runs the steps of :meth:`sbo.search.input_search.InputSearch.run` (Sobol start
vectors, SGD with momentum in normalised coordinates, the objective's soft bound penalty, the
clamp to the box, the feasibility penalty, each start keeping the best point it visited) and
keeps every iterate. With every input free it finds the same candidates as
:class:`~sbo.search.input_search.InputSearch` (a test checks this); with ``free`` a subset, the other inputs
stay at ``base`` -- the search of the paper's Fig. 7, over the two most important inputs with
the others frozen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from sbo.config import SearchConfig
from sbo.models.surrogate import torch_threads
from sbo.objective import Objective
from sbo.search.input_search import sobol

__all__ = ["RecordedSearch", "recorded_search"]


@dataclass(frozen=True)
class RecordedSearch:
    """Every iterate of a batch search.

    Attributes
    ----------
    free : tuple of int
        Indices of the inputs searched.
    paths : ndarray, shape (starts, steps + 1, len(free))
        Iterates of the free inputs, physical units (row 0: the Sobol start vectors).
    path_losses : ndarray, shape (starts, steps + 1)
        Search objective (surrogate loss + bound penalty + feasibility penalty) at each iterate.
    candidates : ndarray, shape (starts, d)
        Best point each start visited (full input vectors), in start order.
    losses : ndarray, shape (starts,)
        Their search objective without the bound penalty (as :class:`~sbo.search.input_search.InputSearch`
        re-scores its candidates).
    """

    free: tuple[int, ...]
    paths: np.ndarray
    path_losses: np.ndarray
    candidates: np.ndarray
    losses: np.ndarray

    @property
    def winner(self) -> int:
        """Index of the start whose best point has the lowest loss (ties: first)."""
        return int(np.argsort(self.losses, kind="stable")[0])


def recorded_search(
    surrogate: Any,
    objective: Objective,
    bounds: np.ndarray,
    seed: int,
    config: SearchConfig | None = None,
    *,
    free: Sequence[int] | None = None,
    base: np.ndarray | None = None,
    feasibility: Any = None,
    feasibility_weight: float = 1.0,
) -> RecordedSearch:
    """Search ``objective(surrogate(x))`` from ``config.starts`` Sobol starts, recording paths.

    Parameters
    ----------
    surrogate : object with ``forward(x: Tensor (..., d)) -> Tensor (..., n)``
        Trained, differentiable model in physical units.
    objective : Objective
        Loss to minimise.
    bounds : ndarray, shape (d, 2)
        Input box, physical units.
    seed : int
        Seeds the Sobol start vectors (drawn in the box of the free inputs).
    config : SearchConfig, optional
        The product's search settings (starts, steps, learning rate, momentum, clamp).
    free : sequence of int, optional
        Inputs searched (default: all, in order).
    base : ndarray, shape (d,), optional
        Values of the other inputs (default: the box centre).
    feasibility : object with ``penalty(x: Tensor (..., d)) -> Tensor (...)``, optional
        Adds ``feasibility_weight * penalty(x)``, as the product's search does.
    """
    cfg = config or SearchConfig()
    bounds = np.asarray(bounds, dtype=float)
    d = len(bounds)
    free_t = tuple(range(d)) if free is None else tuple(int(i) for i in free)
    fb = bounds[list(free_t)]
    lo, width = fb[:, 0], fb[:, 1] - fb[:, 0]
    u0 = (sobol(cfg.starts, fb, seed) - lo) / width
    base_v = bounds.mean(axis=1) if base is None else np.asarray(base, dtype=float)
    idx = torch.tensor(free_t, dtype=torch.long)

    def full(x: torch.Tensor) -> torch.Tensor:
        rows = torch.from_numpy(np.broadcast_to(base_v, (x.shape[0], d)).copy())
        return rows.index_copy(1, idx, x)

    def score(x: torch.Tensor, u: torch.Tensor | None, unit: torch.Tensor | None) -> torch.Tensor:
        xf = full(x)
        loss = objective.torch(surrogate.forward(xf), u, unit)
        if feasibility is not None:
            loss = loss + feasibility_weight * feasibility.penalty(xf)
        return loss

    with torch_threads(cfg.threads):
        lo_t, w_t = torch.from_numpy(lo), torch.from_numpy(width)
        unit = torch.tensor([[0.0, 1.0]], dtype=torch.float64).expand(len(lo), 2)
        u = torch.from_numpy(u0.copy()).requires_grad_(True)
        opt = torch.optim.SGD([u], lr=cfg.lr, momentum=cfg.momentum)
        best_u = u.detach().clone()
        best_loss = torch.full((cfg.starts,), float("inf"), dtype=torch.float64)
        us, path_losses = [u0.copy()], []
        for step in range(cfg.steps + 1):
            opt.zero_grad(set_to_none=True)
            loss = score(lo_t + u * w_t, u, unit)
            with torch.no_grad():
                path_losses.append(loss.detach().numpy().copy())
                better = loss < best_loss
                best_loss = torch.where(better, loss, best_loss)
                best_u = torch.where(better[:, None], u, best_u)
            if step == cfg.steps:
                break
            loss.sum().backward()
            opt.step()
            if cfg.clamp:
                with torch.no_grad():
                    u.clamp_(0.0, 1.0)
            us.append(u.detach().numpy().copy())
        u_best = np.clip(best_u.numpy(), 0.0, 1.0)
        with torch.no_grad():
            xc = full(torch.from_numpy(lo + u_best * width))
            losses = objective.torch(surrogate.forward(xc))
            if feasibility is not None:
                losses = losses + feasibility_weight * feasibility.penalty(xc)
    paths = lo + np.stack(us, axis=1) * width
    return RecordedSearch(
        free=free_t,
        paths=paths,
        path_losses=np.stack(path_losses, axis=1),
        candidates=xc.numpy(),
        losses=losses.numpy(),
    )
