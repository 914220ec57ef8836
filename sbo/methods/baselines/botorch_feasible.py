"""Failure-aware BoTorch baselines: a feasibility model beside the objective model.

Both continue from the same data as :class:`~sbo.methods.baselines.botorch_gp.BoTorchGP` and share its
fitting (fresh GP per proposal, warm-started hyper-parameters, seeded ``optimize_acqf``):

* :class:`BoTorchConstrained` (``botorch-constrained``): failed points are **left out** of the
  objective GP (``-log loss`` of the successful points, LogEI); the probability that a point
  simulates, ``p(ok | x)``, is modelled by the product's own feasibility classifier
  (:class:`sbo.models.feasibility.FeasibilityModel`, the model the surrogate loop's ``"classifier"``
  policy uses) trained on every evaluated point (label ok / failed), in the unit cube; the
  acquisition is ``log EI(x) + log p(ok | x)``, i.e. EI x p(ok | x), the classic constrained
  EI (Gardner et al. 2014; Gelbart et al. 2014) with a classifier instead of a GP on constraint
  values (a failed simulation returns no constraint value to regress on). Until a failure has
  been seen the classifier is not used: plain LogEI. Since issue 23 the default objective
  acquisition is ``qLogNoisyExpectedImprovement`` (``acquisition = "qlognei"``; ``"qlogei"``
  keeps the LogEI above) and, while no point is feasible, ``qLogProbabilityOfFeasibility`` of
  the feasibility GP (:class:`~sbo.methods.baselines.botorch_gp.BoTorchGP`).
* :class:`BoTorchComposite` (``botorch-composite``): the same feasibility treatment, but the
  objective model is a multi-output GP on the simulated **outputs** (``SingleTaskGP`` with one
  independent Matern-5/2 ARD GP per output, ``Standardize(m=n)``) and the known objective
  (:class:`sbo.Objective`: weighted scaled MAE to the targets; its bound penalty is 0 inside the
  box, where every proposal lies) is applied to posterior samples through a
  ``GenericMCObjective``; acquisition ``qLogNoisyExpectedImprovement`` (default; baseline: the
  successful points) or, with ``acquisition = "qlogei"``, ``qLogExpectedImprovement`` (q = 1,
  quasi-MC with ``mc_samples`` Sobol base samples, seeded) of ``-loss``, times ``p(ok | x)``. It sees what the
  surrogate loop sees: the outputs, the objective and which points failed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sbo.methods.baselines.botorch_gp import BoTorchGP
from sbo.objective import Objective

__all__ = ["BoTorchComposite", "BoTorchConstrained", "feasibility_classifier"]


def feasibility_classifier(U: np.ndarray, ok: np.ndarray, seed: int, threads: int = 1) -> Any:
    """The product's :class:`~sbo.models.feasibility.FeasibilityModel` on unit-cube inputs, or None
    when the labels have one class only (nothing to classify)."""
    ok = np.asarray(ok, dtype=bool)
    if ok.all() or not ok.any():
        return None
    from sbo.models.feasibility import FeasibilityModel

    return FeasibilityModel(threads=threads).fit(np.asarray(U, dtype=float), ok, seed=seed)


def _times_feasibility(acq: Any, feasibility: Any, weight: float = 1.0) -> Any:
    """An acquisition ``log acq(x) + weight * log p(ok | x)`` (``acq`` returns log values,
    q = 1): ``acq x p(ok | x)^weight``."""
    import torch
    from botorch.acquisition import AcquisitionFunction

    class LogAcqTimesFeasibility(AcquisitionFunction):
        def __init__(self) -> None:
            super().__init__(model=acq.model)
            self.acq = acq

        def forward(self, X: torch.Tensor) -> torch.Tensor:  # X: (b, 1, d)
            log_p = torch.nn.functional.logsigmoid(feasibility.logit(X[..., 0, :]))
            return self.acq(X) + weight * log_p

    return LogAcqTimesFeasibility()


class BoTorchConstrained(BoTorchGP):
    """LogEI x p(ok | x) with failures out of the objective GP (see module docstring).

    Parameters are those of :class:`BoTorchGP` except ``failure_policy`` (always ``exclude``
    for the objective model) and ``feasibility_weight`` (exponent of p(ok | x), default 1).
    """

    name = "botorch-constrained"

    def __init__(self, d: int, seed: int, *, feasibility_weight: float = 1.0, **options) -> None:
        if "failure_policy" in options:
            raise ValueError(f"{type(self).__name__}: failure_policy is fixed (exclude)")
        super().__init__(d, seed, failure_policy="exclude", **options)
        if not (feasibility_weight >= 0):
            raise ValueError(f"feasibility_weight must be >= 0, got {feasibility_weight}")
        self.feasibility_weight = float(feasibility_weight)

    def settings(self) -> dict:
        s = super().settings()
        s.update(
            failure_policy="exclude + feasibility classifier (sbo.feasibility)",  # label as published
            acquisition_function="LogEI x p(ok|x)"
            if self.acquisition == "qlogei"
            else "qLogNEI x p(ok|x); qLogPoF of the feasibility GP until a point is feasible",
            feasibility_weight=self.feasibility_weight,
        )
        return s

    def _objective_acquisition(self, U: np.ndarray, loss: np.ndarray, seed: int) -> Any:
        return BoTorchGP._acquisition(self, U, loss, seed)

    def _acquisition(self, U: np.ndarray, loss: np.ndarray, seed: int) -> Any:
        from sbo.seeds import derive_seed

        acq = self._objective_acquisition(U, loss, seed)
        ok = np.isfinite(self.losses)
        feas = feasibility_classifier(
            self.U, ok, derive_seed(self.seed, self.iteration, "feasibility"), self.threads
        )
        if feas is None or self.feasibility_weight == 0:
            return acq
        return _times_feasibility(acq, feas, self.feasibility_weight)


class BoTorchComposite(BoTorchConstrained):
    """Multi-output GP on the outputs + known objective via MC (see module docstring).

    Parameters
    ----------
    d, seed
        As for every baseline.
    objective : Objective
        The run's objective (applied to posterior samples of the outputs).
    mc_samples : int
        Quasi-MC samples of the posterior per acquisition evaluation.
    **options
        ``num_restarts``, ``raw_samples``, ``threads``, ``feasibility_weight``.
    """

    name = "botorch-composite"

    def __init__(
        self,
        d: int,
        seed: int,
        *,
        objective: Objective,
        mc_samples: int = 128,
        constraint_indices: tuple[int, ...] = (),
        **options,
    ) -> None:
        if "outcome" in options:
            raise ValueError("BoTorchComposite models the outputs; outcome does not apply")
        super().__init__(d, seed, mc_samples=mc_samples, **options)
        self.objective = objective
        #: outputs that must be >= 0 (:mod:`sbo.methods.baselines.botorch_constraints`)
        self.constraint_indices = tuple(int(i) for i in constraint_indices)
        self.constraint_modes: list[str] = []

    def settings(self) -> dict:
        s = super().settings()
        s.pop("outcome")
        s.update(
            model="multi-output GP on the outputs (SingleTaskGP, Standardize(m=n))",
            acquisition_function=(
                "qLogEI" if self.acquisition == "qlogei" else "qLogNEI (qLogPoF until feasible)"
            )
            + " of -objective(outputs) (GenericMCObjective) x p(ok|x)",
        )
        return s

    def _objective_acquisition(self, U: np.ndarray, loss: np.ndarray, seed: int) -> Any:
        import torch
        from botorch.acquisition import qLogExpectedImprovement, qLogNoisyExpectedImprovement
        from botorch.acquisition.objective import GenericMCObjective
        from botorch.models import SingleTaskGP
        from botorch.models.transforms.outcome import Standardize
        from botorch.sampling import SobolQMCNormalSampler

        if self.Y is None:
            raise RuntimeError("BoTorchComposite needs the outputs: start(U, losses, outputs)")
        ok = np.isfinite(self.losses)
        X = torch.as_tensor(self.U[ok], dtype=torch.float64)
        Y = torch.as_tensor(self.Y[ok], dtype=torch.float64)
        model = SingleTaskGP(X, Y, outcome_transform=Standardize(m=Y.shape[-1]))
        self._fit(model)
        objective = self.objective

        def neg_loss(samples: torch.Tensor, X: torch.Tensor | None = None) -> torch.Tensor:
            return -objective.torch(samples)

        mc_objective = GenericMCObjective(neg_loss)
        sampler = SobolQMCNormalSampler(torch.Size([self.mc_samples]), seed=seed % 2**31)
        if self.constraint_indices:
            from sbo.methods.baselines.botorch_constraints import constrained_acquisition

            acq, mode = constrained_acquisition(
                model, Y, objective, self.constraint_indices, sampler
            )
            self.constraint_modes.append(mode)
            return acq
        if self.acquisition == "qlognei":
            return qLogNoisyExpectedImprovement(
                model, X_baseline=X, sampler=sampler, objective=mc_objective, prune_baseline=True
            )
        return qLogExpectedImprovement(
            model, best_f=neg_loss(Y).max(), sampler=sampler, objective=mc_objective
        )
