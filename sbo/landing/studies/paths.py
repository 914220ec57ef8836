"""The product's batch input search with the path of every start vector recorded (analysis 6).

:func:`recorded_search` runs :meth:`sbo.search.input_search.InputSearch.run` itself (Sobol start
vectors, SGD with momentum in normalised coordinates, the objective's soft bound penalty, the
clamp to the box, the feasibility penalty, each start keeping the best point it visited) with its
``recorder`` hook keeping every iterate. With every input free it is that search; with ``free`` a
subset, the search runs over those inputs of a model whose other inputs stay at ``base``
(:class:`FrozenInputs`) -- the search of the paper's Fig. 7, over the two most important inputs
with the others frozen.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from sbo.config import SearchConfig
from sbo.objective import Objective
from sbo.search.input_search import InputSearch

__all__ = ["FrozenInputs", "RecordedSearch", "recorded_search"]


class FrozenInputs:
    """A model of the ``free`` inputs only: the others are held at ``base``.

    Parameters
    ----------
    model : object with ``forward`` and/or ``penalty`` (Tensor (..., d) -> Tensor)
        The surrogate or the feasibility classifier, on full input vectors.
    free : tuple of int
        Indices of the inputs the wrapped model takes, in order.
    base : ndarray, shape (d,)
        Values of every input (those in ``free`` are overwritten), physical units.
    """

    def __init__(self, model: Any, free: tuple[int, ...], base: np.ndarray) -> None:
        self.model = model
        self.base = np.asarray(base, dtype=float)
        self.idx = torch.tensor(free, dtype=torch.long)

    def full(self, x: torch.Tensor) -> torch.Tensor:
        """Full input vectors (n, d) from the free inputs ``x`` (n, len(free))."""
        rows = torch.from_numpy(np.broadcast_to(self.base, (x.shape[0], len(self.base))).copy())
        return rows.index_copy(1, self.idx, x)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """The surrogate's prediction at the full vectors."""
        return self.model.forward(self.full(x))

    def penalty(self, x: torch.Tensor) -> torch.Tensor:
        """The classifier's penalty at the full vectors."""
        return self.model.penalty(self.full(x))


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
    bounds = np.asarray(bounds, dtype=float)
    d = len(bounds)
    free_t = tuple(range(d)) if free is None else tuple(int(i) for i in free)
    base_v = bounds.mean(axis=1) if base is None else np.asarray(base, dtype=float)
    frozen = FrozenInputs(surrogate, free_t, base_v)
    xs: list[np.ndarray] = []
    path_losses: list[np.ndarray] = []

    def record(x: np.ndarray, loss: np.ndarray) -> None:
        xs.append(x)
        path_losses.append(loss)

    found = InputSearch(config).run(
        frozen,
        objective,
        bounds[list(free_t)],
        seed,
        feasibility=None if feasibility is None else FrozenInputs(feasibility, free_t, base_v),
        feasibility_weight=feasibility_weight,
        recorder=record,
    )
    candidates = np.broadcast_to(base_v, (len(found.candidates), d)).copy()
    candidates[found.start_index[:, None], list(free_t)] = found.candidates
    losses = np.empty_like(found.losses)
    losses[found.start_index] = found.losses
    return RecordedSearch(
        free=free_t,
        paths=np.stack(xs, axis=1),
        path_losses=np.stack(path_losses, axis=1),
        candidates=candidates,
        losses=losses,
    )
