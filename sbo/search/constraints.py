"""Output constraints in the surrogate search: outputs that must be >= 0, as a soft penalty.

A problem may declare ``constraint_outputs``: names of outputs that must be >= 0 (for example
normalised chance-constraint margins, :mod:`sbo.problems.chance`). The engine knows nothing more
about them. :func:`constraints_of` finds their indices; a run then searches in one of two
:data:`MODES`, chosen from the records told so far (:func:`mode_of`):

* ``"constrained"`` (some successful record meets every constraint): the search minimises
  ``objective(y) + weight * sum_c max(-y_c, 0)`` (the soft penalty of the bounds, applied to the
  predicted constraint outputs; ``weight`` = :data:`CONSTRAINT_WEIGHT` loss units per unit of
  violation, so a violation of 0.1 outweighs a loss gain of 1);
* ``"max-margin"`` (no record is feasible yet): the search maximises the smallest predicted
  constraint output, ``-min_c y_c`` is minimised (the objective is not used), to reach the
  feasible set first.

Records are ranked alike (:func:`rank_key`): feasible ones first by loss, then the others by
their smallest constraint output, largest first. Failed records (no outputs) stay the
feasibility classifier's business (``failure_policy = "classifier"``), as without constraints.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "CONSTRAINT_WEIGHT",
    "MODES",
    "Constraints",
    "constraint_indices",
    "constraints_of",
    "feasible",
    "min_margin",
    "mode_of",
    "rank_key",
]

#: Search modes with output constraints.
MODES: tuple[str, ...] = ("constrained", "max-margin")
#: Loss units per unit of constraint violation in the ``constrained`` search.
CONSTRAINT_WEIGHT = 10.0


def constraint_indices(problem: Any) -> tuple[int, ...]:
    """Indices into ``problem.output_names`` of its ``constraint_outputs`` (empty: none).

    Raises
    ------
    ValueError
        A constraint output that is not an output.
    """
    names = tuple(problem.output_names)
    wanted = tuple(getattr(problem, "constraint_outputs", ()) or ())
    unknown = [c for c in wanted if c not in names]
    if unknown:
        raise ValueError(f"constraint_outputs {unknown} are not outputs of the problem {names}")
    return tuple(names.index(c) for c in wanted)


def min_margin(y: Sequence[float], indices: Sequence[int]) -> float:
    """Smallest constraint output of ``y``."""
    return float(min(y[i] for i in indices))


def feasible(y: Sequence[float] | None, indices: Sequence[int]) -> bool:
    """``y`` exists and meets every constraint (each output >= 0)."""
    return y is not None and len(y) > 0 and all(y[i] >= 0.0 for i in indices)


def mode_of(outputs: Iterable[Sequence[float] | None], indices: Sequence[int]) -> str:
    """``"constrained"`` if some successful output vector is feasible, else ``"max-margin"``."""
    return "constrained" if any(feasible(y, indices) for y in outputs) else "max-margin"


def rank_key(y: Sequence[float] | None, loss: float, indices: Sequence[int]) -> tuple:
    """Sort key: feasible by loss, then infeasible by smallest margin (largest first), then
    failed."""
    if y is None or len(y) == 0 or not np.isfinite(loss):
        return (2, 0.0)
    if feasible(y, indices):
        return (0, float(loss))
    return (1, -min_margin(y, indices))


@dataclass(frozen=True)
class Constraints:
    """The constraint outputs of one search and its mode.

    Attributes
    ----------
    indices : tuple of int
        Constraint outputs (indices into the outputs).
    mode : str
        One of :data:`MODES`.
    weight : float
        Penalty weight of the ``constrained`` mode.
    """

    indices: tuple[int, ...]
    mode: str = "constrained"
    weight: float = CONSTRAINT_WEIGHT

    def __post_init__(self) -> None:
        if not self.indices:
            raise ValueError("Constraints need at least one constraint output")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")

    @classmethod
    def of(cls, indices: Sequence[int], outputs: Iterable[Sequence[float] | None]) -> Constraints:
        """The constraints with the mode of the told ``outputs`` (:func:`mode_of`)."""
        return cls(tuple(indices), mode_of(outputs, indices))

    def loss(self, objective: Any, y: Any) -> Any:
        """The value searched for predictions ``y`` (torch, (..., n)) -> (...): the objective
        plus the violation penalty, or minus the smallest constraint output (module docstring)."""
        import torch

        c = y[..., list(self.indices)]
        if self.mode == "max-margin":
            return -torch.amin(c, dim=-1)
        return objective.torch(y) + self.weight * torch.clamp(-c, min=0.0).sum(dim=-1)

    def value(self, objective: Any, y: Sequence[float], loss: float) -> float:
        """:meth:`loss` of one observed output vector (its objective ``loss`` given)."""
        if self.mode == "max-margin":
            return -min_margin(y, self.indices)
        viol = sum(max(-float(y[i]), 0.0) for i in self.indices)
        return float(loss) + self.weight * viol


def constraints_of(problem: Any, outputs: Iterable[Sequence[float] | None]) -> Constraints | None:
    """:class:`Constraints` of ``problem`` in the mode of the told ``outputs`` (None: it
    declares none)."""
    idx = constraint_indices(problem)
    return Constraints.of(idx, outputs) if idx else None
