"""The feasibility GP: a Gaussian process on the signed feasibility of every evaluated point.

A failed simulation returns no constraint value, so the constraint ``c(x) <= 0`` of ``scbo``
and the log probability of feasibility (qLogPoF) of the BoTorch baselines model the **signed
label** ``c = -1`` (ok) / ``+1`` (failed, or rejected by the problem's screen) with a
``SingleTaskGP`` (BoTorch's default RBF ARD kernel with its dimension-scaled length-scale prior,
noise inferred) whose prior mean is fixed at **zero**: far from every evaluated point ``c`` is
``N(0, 1)``, i.e. feasible with probability 1/2, and it moves towards -1 / +1 near the points
that simulated / failed. The zero mean (instead of BoTorch's learned constant mean and
``Standardize``) keeps the model meaningful when every label is the same, which is exactly when
qLogPoF is used: before a first feasible point exists, maximising ``P(c(x) <= 0)`` moves away
from the failures. This is GP regression on class labels (a "label regression" GP classifier,
Rasmussen & Williams 2006, sec. 6.5), chosen over a 0/1 label so that the sign is the constraint.

Inputs are unit-cube coordinates (N, d); everything float64 on the CPU; the caller seeds torch.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["feasibility_gp", "signed_labels", "violations"]


def signed_labels(ok: np.ndarray) -> np.ndarray:
    """``-1.0`` where ``ok``, ``+1.0`` elsewhere: the constraint value ``c`` (<= 0 feasible)."""
    return np.where(np.asarray(ok, dtype=bool), -1.0, 1.0)


def violations(losses: np.ndarray) -> np.ndarray:
    """Total violation of each told point, (N,): 0 when it simulated (finite loss), 1 when it
    failed (``max(c, 0)`` of :func:`signed_labels`)."""
    return np.where(np.isfinite(np.asarray(losses, dtype=float)), 0.0, 1.0)


def feasibility_gp(U: np.ndarray, ok: np.ndarray) -> Any:
    """A fitted zero-mean ``SingleTaskGP`` on :func:`signed_labels` of ``ok`` at ``U`` (N, d).

    Raises
    ------
    ValueError
        When there is no point.
    """
    import torch
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from gpytorch.means import ZeroMean
    from gpytorch.mlls import ExactMarginalLogLikelihood

    U = np.asarray(U, dtype=float)
    if len(U) == 0:
        raise ValueError("feasibility_gp needs at least one point")
    X = torch.as_tensor(U, dtype=torch.float64)
    C = torch.as_tensor(signed_labels(ok), dtype=torch.float64).unsqueeze(-1)
    model = SingleTaskGP(X, C, mean_module=ZeroMean())
    fit_gpytorch_mll(ExactMarginalLogLikelihood(model.likelihood, model))
    return model
