"""The black-box problem interface every simulation implements.

A :class:`Problem` maps an input vector (in physical units, inside its box) to an :class:`Outcome`.
Implementations must be picklable so that process-pool and Dask evaluators can ship them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["STATUSES", "Outcome", "Problem", "bounds_array"]

#: Every evaluation ends in exactly one of these (see DESIGN.md, failure taxonomy).
STATUSES: tuple[str, ...] = (
    "ok",
    "infeasible",
    "no_touchdown",
    "crashed",
    "diverged",
    "timeout",
    "error",
)


@dataclass(frozen=True)
class Outcome:
    """Result of one simulation.

    Attributes
    ----------
    y : tuple of float or None
        Outputs in the order of ``Problem.output_names`` (physical units); ``None`` when the
        simulation produced none.
    status : str
        One of :data:`STATUSES`. Only ``"ok"`` outcomes carry trustworthy outputs.
    reason : str
        Human-readable explanation (empty for ``ok``).
    wall_s : float
        Wall-clock time of the evaluation, s.
    """

    y: tuple[float, ...] | None
    status: str = "ok"
    reason: str = ""
    wall_s: float = 0.0

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"Outcome.status must be one of {STATUSES}, got {self.status!r}")
        if self.y is not None:
            object.__setattr__(self, "y", tuple(float(v) for v in self.y))
            if self.status == "ok" and not all(math.isfinite(v) for v in self.y):
                object.__setattr__(self, "status", "diverged")
                object.__setattr__(self, "reason", "non-finite output " + repr(self.y))

    @property
    def ok(self) -> bool:
        """True when the outputs can be trusted."""
        return self.status == "ok"

    @classmethod
    def failure(cls, status: str, reason: str, wall_s: float = 0.0) -> Outcome:
        """An outcome with no outputs."""
        return cls(y=None, status=status, reason=reason, wall_s=wall_s)


@runtime_checkable
class Problem(Protocol):
    """A black-box simulation with a box-bounded input space.

    Attributes
    ----------
    input_names : tuple of str
        Names of the inputs, in vector order.
    bounds : numpy.ndarray, shape (d, 2)
        Lower and upper bound of every input, physical units.
    output_names : tuple of str
        Names of the outputs, in the order of ``Outcome.y``.
    """

    input_names: tuple[str, ...]
    bounds: np.ndarray
    output_names: tuple[str, ...]

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Run the simulation at ``x`` (shape (d,), physical units). Never raises for in-box x."""
        ...


def bounds_array(bounds: dict[str, tuple[float, float]], names: tuple[str, ...]) -> np.ndarray:
    """Turn a ``{name: (lo, hi)}`` mapping into a (d, 2) array in ``names`` order."""
    return np.array([[float(bounds[n][0]), float(bounds[n][1])] for n in names], dtype=float)
