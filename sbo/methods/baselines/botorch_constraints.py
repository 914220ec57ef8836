"""Output constraints in the composite BoTorch baseline (``botorch-composite``).

When the problem declares ``constraint_outputs`` (:mod:`sbo.search.constraints`), the composite
GP models them with the other outputs and its acquisition treats them as BoTorch outcome
constraints: ``qLogExpectedImprovement(..., constraints=[c_1, ...])`` with ``c_j(Z) = -Z_j``
(BoTorch's convention: feasible where ``c_j <= 0``, i.e. ``Z_j >= 0``), which weighs the
improvement by the posterior probability of feasibility (a sigmoid of each constraint, over the
MC samples). Its incumbent ``best_f`` is the best objective among the feasible observations.
With no feasible observation yet (mode ``max-margin``) the MC objective is the smallest
constraint output instead and there are no constraints: the search goes for the feasible set
first. The driver passes the constraint indices (``constraint_indices``) for problems that
declare them; without them the baseline is unchanged.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sbo.search.constraints import feasible, mode_of

__all__ = ["constrained_acquisition"]


def constrained_acquisition(
    model: Any, Y: Any, objective: Any, indices: tuple[int, ...], sampler: Any
) -> tuple[Any, str]:
    """The constrained qLogEI (or the max-margin one) and its mode (module docstring).

    Parameters
    ----------
    model : botorch Model
        The multi-output GP on the successful outputs ``Y`` (N, n), float64 tensor.
    objective : Objective
        The run's objective of the outputs.
    indices : tuple of int
        Constraint outputs (>= 0 feasible).
    sampler : MCSampler
        The posterior sampler.
    """
    import torch
    from botorch.acquisition import qLogExpectedImprovement
    from botorch.acquisition.objective import GenericMCObjective

    idx = list(indices)
    rows = Y.detach().cpu().numpy()
    mode = mode_of(rows, indices)
    if mode == "max-margin":

        def min_margin(samples: torch.Tensor, X: torch.Tensor | None = None) -> torch.Tensor:
            return torch.amin(samples[..., idx], dim=-1)

        best = min_margin(Y).max()
        return qLogExpectedImprovement(
            model, best_f=best, sampler=sampler, objective=GenericMCObjective(min_margin)
        ), mode

    def neg_loss(samples: torch.Tensor, X: torch.Tensor | None = None) -> torch.Tensor:
        return -objective.torch(samples)

    ok = torch.as_tensor(np.array([feasible(r, indices) for r in rows]))
    best = neg_loss(Y)[ok].max()
    constraints = [lambda Z, j=j: -Z[..., j] for j in idx]
    acq = qLogExpectedImprovement(
        model,
        best_f=best,
        sampler=sampler,
        objective=GenericMCObjective(neg_loss),
        constraints=constraints,
    )
    return acq, mode
