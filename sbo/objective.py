"""The optimisation objective of Ruff et al.: weighted, scaled MAE to targets plus a bound penalty.

For outputs ``y`` (shape (..., n)) and inputs ``x`` (shape (..., d)) inside the box ``[lo, hi]``

.. math::

    g(x) = \\frac{1}{n} \\sum_i w_i \\frac{|y_i - t_i|}{s_i}
           + \\alpha \\sum_j \\frac{\\max(0, lo_j - x_j) + \\max(0, x_j - hi_j)}{hi_j - lo_j}

where ``t`` are the targets, ``s`` the scales (physical units -> dimensionless, e.g. one typical
tolerance) and ``w`` the weights. The penalty term is the paper's soft bound constraint, with the
violation normalised by the width of the box so that ``alpha`` is unit-free. The same formula is
available for NumPy arrays (:meth:`Objective.__call__`) and for torch tensors with autograd
(:meth:`Objective.torch`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    import torch

__all__ = ["Objective"]


def _floats(name: str, values: Sequence[float], n: int | None) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if n is not None and len(out) != n:
        raise ValueError(f"Objective.{name} has {len(out)} entries, expected {n}")
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"Objective.{name} must be finite, got {out}")
    return out


@dataclass(frozen=True)
class Objective:
    """Weighted mean absolute error of scaled outputs to targets, plus ``alpha`` x bound violation.

    Parameters
    ----------
    targets : sequence of float, length n
        Desired outputs, physical units.
    scales : sequence of float, length n, optional
        Positive divisors turning each output error into a dimensionless number (default 1).
    weights : sequence of float, length n, optional
        Non-negative importance of each output (default 1).
    alpha : float
        Weight of the normalised bound violation (paper: 1).
    output_names : sequence of str, optional
        Names of the outputs, for messages and reports.
    """

    targets: tuple[float, ...]
    scales: tuple[float, ...] | None = None
    weights: tuple[float, ...] | None = None
    alpha: float = 1.0
    output_names: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        targets = _floats("targets", self.targets, None)
        n = len(targets)
        if n == 0:
            raise ValueError("Objective needs at least one target")
        scales = _floats("scales", self.scales if self.scales is not None else [1.0] * n, n)
        weights = _floats("weights", self.weights if self.weights is not None else [1.0] * n, n)
        if any(s <= 0 for s in scales):
            raise ValueError(f"Objective.scales must be positive, got {scales}")
        if any(w < 0 for w in weights) or not any(w > 0 for w in weights):
            raise ValueError(f"Objective.weights must be >= 0 and not all 0, got {weights}")
        if not (math.isfinite(self.alpha) and self.alpha >= 0):
            raise ValueError(f"Objective.alpha must be finite and >= 0, got {self.alpha}")
        object.__setattr__(self, "targets", targets)
        object.__setattr__(self, "scales", scales)
        object.__setattr__(self, "weights", weights)
        object.__setattr__(self, "alpha", float(self.alpha))
        if self.output_names is not None:
            names = tuple(str(s) for s in self.output_names)
            if len(names) != n:
                raise ValueError(f"Objective.output_names has {len(names)} entries, expected {n}")
            object.__setattr__(self, "output_names", names)

    @property
    def n_outputs(self) -> int:
        """Number of outputs n."""
        return len(self.targets)

    @classmethod
    def from_mapping(
        cls,
        output_names: Sequence[str],
        targets: Mapping[str, float],
        scales: Mapping[str, float] | None = None,
        weights: Mapping[str, float] | None = None,
        alpha: float = 1.0,
    ) -> Objective:
        """Build from ``{output_name: value}`` mappings (missing scales/weights default to 1).

        Raises
        ------
        ValueError
            If a target is missing or a mapping names an unknown output.
        """
        names = tuple(output_names)
        for label, mapping in (("targets", targets), ("scales", scales), ("weights", weights)):
            unknown = sorted(set(mapping or {}) - set(names))
            if unknown:
                raise ValueError(
                    f"objective {label} name unknown outputs {unknown}; known: {names}"
                )
        missing = [n for n in names if n not in targets]
        if missing:
            raise ValueError(f"objective targets missing for outputs {missing}")
        return cls(
            targets=tuple(targets[n] for n in names),
            scales=tuple((scales or {}).get(n, 1.0) for n in names),
            weights=tuple((weights or {}).get(n, 1.0) for n in names),
            alpha=alpha,
            output_names=names,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description."""
        return {
            "targets": list(self.targets),
            "scales": list(self.scales or ()),
            "weights": list(self.weights or ()),
            "alpha": self.alpha,
            "output_names": list(self.output_names) if self.output_names else None,
        }

    # ------------------------------------------------------------------ NumPy
    def error(self, y: np.ndarray) -> np.ndarray:
        """Weighted mean absolute scaled error, shape (...) for ``y`` of shape (..., n)."""
        y = np.asarray(y, dtype=float)
        if y.shape[-1] != self.n_outputs:
            raise ValueError(f"y has {y.shape[-1]} outputs, objective expects {self.n_outputs}")
        t, s, w = (np.asarray(v) for v in (self.targets, self.scales, self.weights))
        return np.mean(w * np.abs(y - t) / s, axis=-1)

    def penalty(self, x: np.ndarray, bounds: np.ndarray) -> np.ndarray:
        """``alpha`` x normalised bound violation, shape (...) for ``x`` of shape (..., d)."""
        x = np.asarray(x, dtype=float)
        lo, hi = np.asarray(bounds, dtype=float).T
        width = hi - lo
        viol = np.maximum(0.0, lo - x) + np.maximum(0.0, x - hi)
        return self.alpha * np.sum(viol / width, axis=-1)

    def __call__(
        self, y: np.ndarray, x: np.ndarray | None = None, bounds: np.ndarray | None = None
    ) -> np.ndarray | float:
        """Objective value. Without ``x``/``bounds`` the bound penalty is omitted.

        Returns a float for a single output vector (shape (n,)), else an array of shape (...).
        """
        g = self.error(y)
        if x is not None and bounds is not None:
            g = g + self.penalty(x, bounds)
        return float(g) if np.ndim(g) == 0 else g

    # ------------------------------------------------------------------ torch
    def torch(
        self, y: torch.Tensor, x: torch.Tensor | None = None, bounds: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Differentiable objective for tensors ``y`` (..., n) and ``x`` (..., d); shape (...).

        ``bounds`` is a (d, 2) tensor in the units of ``x``. The gradient of ``|e|`` at 0 is 0
        (torch convention), the gradient of the penalty outside the box is ``+-alpha/width``.
        """
        import torch

        t = torch.as_tensor(self.targets, dtype=y.dtype, device=y.device)
        s = torch.as_tensor(self.scales, dtype=y.dtype, device=y.device)
        w = torch.as_tensor(self.weights, dtype=y.dtype, device=y.device)
        g = torch.mean(w * torch.abs(y - t) / s, dim=-1)
        if x is not None and bounds is not None:
            lo, hi = bounds[:, 0], bounds[:, 1]
            viol = torch.clamp(lo - x, min=0.0) + torch.clamp(x - hi, min=0.0)
            g = g + self.alpha * torch.sum(viol / (hi - lo), dim=-1)
        return g
