"""Bayesian optimisation with BoTorch: a GP on the scalar loss and log expected improvement.

Every iteration (Balandat et al., BoTorch; the standard "SingleTaskGP + LogEI" recipe):

1. training data: the inputs in the unit cube ``U`` (N, d) and ``-log(loss)`` (N, 1) (BoTorch
   maximises), standardised by the model's ``Standardize`` outcome transform; the loss is the
   loop's scalar :class:`sbo.Objective` of the simulated outputs. The log (``outcome="log"``,
   default) is the usual treatment of a positive objective spanning orders of magnitude (the
   landing loss spans 0.2 to 8 over the initial design): with the raw loss (``outcome="raw"``)
   the GP spends its variance on the bad tail and EI explores regions of loss ~1 for 30 queries
   without ever improving on the initial best (measured, 5 seeds);
2. a fresh ``SingleTaskGP`` (BoTorch's default Matern-5/2 ARD kernel with its dimension-scaled
   length-scale prior) fitted with ``fit_gpytorch_mll``; from the second proposal on, the fit
   starts from the previous proposal's fitted hyper-parameters (warm start: the same optimum
   in ~1 s instead of ~10 s for 400 points in 13-D; the data changed by one point);
3. the acquisition (``acquisition``), maximised over [0, 1]^d by ``optimize_acqf``
   (``raw_samples`` Sobol candidates, ``num_restarts`` L-BFGS-B restarts):

   * ``"qlognei"`` (default since issue 23): ``qLogNoisyExpectedImprovement`` (Ament et al. 2023,
     "Unexpected Improvements to Expected Improvement for Bayesian Optimization", NeurIPS) with
     the training inputs as ``X_baseline`` (pruned to the points that may be the best) and
     ``mc_samples`` seeded Sobol QMC samples: the improvement over the GP's (noisy) incumbent
     rather than over the best observed value, which a noise-fitting GP does not interpolate.
     While **no** evaluated point is feasible (every one failed or was screened out) there is no
     incumbent: the acquisition is ``qLogProbabilityOfFeasibility`` (BoTorch 0.18) of the
     zero-mean feasibility GP (:mod:`sbo.methods.baselines.feasibility_gp`, signed labels) on
     every told point, i.e. the search first looks for a point that simulates;
   * ``"qlogei"``: the acquisition before issue 23, kept so that older results reproduce:
     analytic ``LogExpectedImprovement`` (what qLogEI computes exactly for q = 1) with ``best_f``
     the best observed value (``botorch-composite``: MC ``qLogExpectedImprovement``); no
     feasibility phase.

Failed evaluations (loss ``inf``): ``"penalty"`` (default) gives them the worst finite loss
observed so far (the scalar analogue of the loop's worst-output penalty, and what BO practice
does with failed runs); ``"exclude"`` leaves them out of the GP's data, as the loop's default
policy does. Excluding is degenerate for a GP: a failed point leaves the model unchanged, so the
deterministic proposal repeats exactly (measured on the landing problem: the same infeasible
i-loads 29 times in 30 queries), whereas the loop at least never re-proposes an evaluated point.

Determinism: float64 on the CPU, ``torch`` seeded per iteration from ``(seed, iteration)`` inside
``torch.random.fork_rng`` (the global torch RNG is left untouched) and the torch thread count
pinned to ``threads`` for the proposal; same seed and data -> same proposals.
"""

from __future__ import annotations

import warnings

import numpy as np

from sbo.methods.baselines.common import Baseline

__all__ = ["ACQUISITIONS", "BoTorchGP", "fit_warm"]

#: Values of the ``acquisition`` option (module docstring); the first is the default.
ACQUISITIONS = ("qlognei", "qlogei")


def fit_warm(model, hyper_state: dict | None) -> dict:
    """Fit ``model``'s hyper-parameters (``fit_gpytorch_mll``), starting from ``hyper_state``
    (a previous fit's, or None); the fitted hyper-parameters for the next warm start."""
    from botorch.fit import fit_gpytorch_mll
    from gpytorch.mlls import ExactMarginalLogLikelihood

    if hyper_state is not None:
        model.load_state_dict(hyper_state, strict=False)
    fit_gpytorch_mll(ExactMarginalLogLikelihood(model.likelihood, model))
    return {
        k: v.detach().clone()
        for k, v in model.state_dict().items()
        if k.startswith(("likelihood.", "covar_module.", "mean_module."))
    }


class BoTorchGP(Baseline):
    """GP + LogEI proposals (see module docstring).

    Parameters
    ----------
    d : int
        Number of inputs.
    seed : int
        Root seed; iteration ``i`` uses a seed derived from ``(seed, i)``.
    failure_policy : str
        ``"penalty"`` or ``"exclude"`` (see module docstring).
    outcome : str
        ``"log"``: model ``log(loss)``; ``"raw"``: the loss itself.
    num_restarts : int
        L-BFGS-B restarts of the acquisition optimisation.
    raw_samples : int
        Candidates scored to choose the restarts' initial points.
    threads : int
        torch threads during a proposal.
    maxiter : int, optional
        L-BFGS-B iterations per restart (default: BoTorch's, 200).
    acquisition : str
        ``"qlognei"`` (default) or ``"qlogei"`` (the acquisition before issue 23).
    mc_samples : int
        Quasi-MC samples per evaluation of an MC acquisition (qLogNEI, qLogPoF).
    """

    name = "botorch"

    def __init__(
        self,
        d: int,
        seed: int,
        *,
        failure_policy: str = "penalty",
        outcome: str = "log",
        num_restarts: int = 10,
        raw_samples: int = 512,
        threads: int = 1,
        maxiter: int | None = None,
        acquisition: str = "qlognei",
        mc_samples: int = 128,
    ) -> None:
        super().__init__(d, seed)
        if acquisition not in ACQUISITIONS:
            raise ValueError(
                f"{type(self).__name__}.acquisition must be {'|'.join(ACQUISITIONS)}, "
                f"got {acquisition!r}"
            )
        if mc_samples < 1:
            raise ValueError(f"{type(self).__name__}.mc_samples must be >= 1, got {mc_samples}")
        self.acquisition = acquisition
        self.mc_samples = int(mc_samples)
        if failure_policy not in ("exclude", "penalty"):
            raise ValueError(
                f"BoTorchGP.failure_policy must be exclude|penalty, got {failure_policy!r}"
            )
        if outcome not in ("log", "raw"):
            raise ValueError(f"BoTorchGP.outcome must be log|raw, got {outcome!r}")
        if num_restarts < 1 or raw_samples < 1 or threads < 1:
            raise ValueError("BoTorchGP.num_restarts, raw_samples and threads must be >= 1")
        self.failure_policy = failure_policy
        self.outcome = outcome
        self.num_restarts = int(num_restarts)
        self.raw_samples = int(raw_samples)
        self.threads = int(threads)
        if maxiter is not None and maxiter < 1:
            raise ValueError(f"BoTorchGP.maxiter must be >= 1, got {maxiter}")
        self.maxiter = maxiter
        self._hyper_state: dict | None = None

    def training_data(self) -> tuple[np.ndarray, np.ndarray]:
        """``(U, loss)`` the GP is fitted on, shapes (M, d) and (M,), after the failure policy."""
        ok = np.isfinite(self.losses)
        if self.failure_policy == "exclude":
            return self.U[ok], self.losses[ok]
        return self.U, np.where(ok, self.losses, self.worst_loss())

    def settings(self) -> dict:
        """The options this instance runs with (``results.json``)."""
        return {
            "seed": self.seed,
            "failure_policy": self.failure_policy,
            "outcome": self.outcome,
            "num_restarts": self.num_restarts,
            "raw_samples": self.raw_samples,
            "acquisition": self.acquisition,
            "mc_samples": self.mc_samples,
        }

    def _fit(self, model) -> None:
        """Fit ``model``'s hyper-parameters, warm-started from the previous proposal's."""
        self._hyper_state = fit_warm(model, self._hyper_state)

    def _sampler(self, seed: int):
        """The seeded Sobol QMC sampler of the MC acquisitions."""
        import torch
        from botorch.sampling import SobolQMCNormalSampler

        return SobolQMCNormalSampler(torch.Size([self.mc_samples]), seed=seed % 2**31)

    def _feasibility_acquisition(self, seed: int):
        """qLogPoF of the feasibility GP on every told point (no point is feasible yet)."""
        from botorch.acquisition.logei import qLogProbabilityOfFeasibility

        from sbo.methods.baselines.feasibility_gp import feasibility_gp

        model = feasibility_gp(self.U, np.isfinite(self.losses))
        return qLogProbabilityOfFeasibility(
            model, constraints=[lambda Z: Z[..., 0]], sampler=self._sampler(seed)
        )

    def _searching_feasibility(self) -> bool:
        """qLogNEI's first phase: points were told and none of them is feasible."""
        return (
            self.acquisition == "qlognei"
            and len(self.losses) > 0
            and not np.isfinite(self.losses).any()
        )

    def _acquisition(self, U: np.ndarray, loss: np.ndarray, seed: int):
        """GP on ``-log(loss)`` (or ``-loss``) of the training data and its qLogNEI (LogEI)."""
        import torch
        from botorch.acquisition import LogExpectedImprovement, qLogNoisyExpectedImprovement
        from botorch.models import SingleTaskGP
        from botorch.models.transforms.outcome import Standardize

        X = torch.as_tensor(U, dtype=torch.float64)
        y = np.log(np.maximum(loss, 1e-12)) if self.outcome == "log" else loss
        Y = -torch.as_tensor(y, dtype=torch.float64).unsqueeze(-1)
        model = SingleTaskGP(X, Y, outcome_transform=Standardize(m=1))
        self._fit(model)
        if self.acquisition == "qlogei":
            return LogExpectedImprovement(model, best_f=Y.max())
        return qLogNoisyExpectedImprovement(
            model, X_baseline=X, sampler=self._sampler(seed), prune_baseline=True
        )

    def _propose(self) -> np.ndarray:
        import torch
        from botorch.optim import optimize_acqf

        from sbo.models.surrogate import torch_threads
        from sbo.seeds import derive_seed

        U, loss = self.training_data()
        feasibility_phase = self._searching_feasibility()
        if len(U) < 2 and not feasibility_phase:  # nothing to model: a seeded uniform point
            return np.random.default_rng(derive_seed(self.seed, self.iteration, "gp")).random(
                self.d
            )
        seed = derive_seed(self.seed, self.iteration, "gp")
        with torch.random.fork_rng(), torch_threads(self.threads), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # input-scaling / optimisation-restart chatter
            torch.manual_seed(seed)
            if feasibility_phase:
                acq = self._feasibility_acquisition(seed)
            else:
                acq = self._acquisition(U, loss, seed)
            bounds = torch.stack([torch.zeros(self.d), torch.ones(self.d)]).to(torch.float64)
            cand, _ = optimize_acqf(
                acq,
                bounds=bounds,
                q=1,
                num_restarts=self.num_restarts,
                raw_samples=self.raw_samples,
                options={"seed": seed % 2**31}
                | ({} if self.maxiter is None else {"maxiter": self.maxiter}),
            )
        u = cand.detach().cpu().numpy().reshape(self.d)
        return u if np.all(np.isfinite(u)) else np.full(self.d, 0.5)

    def __repr__(self) -> str:
        return (
            f"BoTorchGP(d={self.d}, seed={self.seed}, failure_policy={self.failure_policy!r}, "
            f"outcome={self.outcome!r}, acquisition={self.acquisition!r}, "
            f"num_restarts={self.num_restarts}, raw_samples={self.raw_samples})"
        )
