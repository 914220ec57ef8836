"""TuRBO-1 (Eriksson et al. 2019, "Scalable Global Optimization via Local Bayesian Optimization",
NeurIPS): Thompson sampling of a GP inside a trust region, failure-aware.

Every proposal (one query per iteration, q = 1), after the BoTorch TuRBO-1 tutorial:

1. the trust region's state (length, counts, restarts, the region's first point) is replayed
   from every told loss (:func:`sbo.methods.baselines.trust_region.replay`); while a restart's
   Sobol design is being evaluated the proposal is its next point (``restart_points`` points,
   default ``2 d``, a scrambled Sobol sample seeded by (seed, restart));
2. the objective GP: a fresh ``SingleTaskGP`` (the set-up of ``botorch``: RBF ARD kernel with the
   dimension-scaled prior, ``Standardize``, fit warm-started from the previous proposal) on
   ``-log(loss)`` (``outcome = "log"``, or ``-loss``) of the **successful** points of the current
   region (every point told since its start; all successful points when the region has none);
3. the region: centred on the best successful point of the current region, sides ``length``
   times the GP's length-scales over their geometric mean, clipped to [0, 1]^d;
4. ``n_candidates`` (default ``min(5000, max(2000, 200 d))``) candidates in the region, each a
   Sobol point of which every dimension replaces the centre's with probability
   ``min(20 / d, 1)``; one joint posterior sample of the GP over them (Thompson sampling, exact
   Cholesky) chooses the candidate with the largest sampled value;
5. **failures**: a failed point has no outputs, so it is left out of the objective GP and counts
   as "no improvement" for the region. The candidate must be likely to simulate: the product's
   feasibility classifier (:func:`~sbo.methods.baselines.botorch_feasible.feasibility_classifier`,
   the ``botorch-constrained`` model, on every told point) gives ``p(ok | x)`` per candidate and
   the Thompson maximum is taken among those with ``p(ok | x) >= p_min`` (default 0.5), or the
   most likely candidate when none qualifies. Until a failure has been seen, plain TuRBO;
6. before any point has simulated there is no objective to model: the centre is the point the
   feasibility GP (:mod:`~sbo.methods.baselines.feasibility_gp`) finds least likely to fail and
   the candidate with the smallest Thompson sample of the constraint is chosen (SCBO's rule).

Resume: the region is replayed from the told data and every random draw is seeded from
(seed, iteration), so a resumed run proposes exactly what an uninterrupted one did.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from sbo.methods.baselines.common import Baseline
from sbo.methods.baselines.feasibility_gp import feasibility_gp, violations
from sbo.methods.baselines.trust_region import (
    LocalState,
    candidates,
    region,
    replay,
)
from sbo.search.trust_region import TrustRegionConfig, fail_tolerance

__all__ = ["TuRBO"]


def _lengthscales(model: Any) -> np.ndarray:
    k = model.covar_module
    k = getattr(k, "base_kernel", k)
    return k.lengthscale.detach().cpu().numpy().reshape(-1)


def thompson_sample(model: Any, X: np.ndarray) -> np.ndarray:
    """One joint posterior sample (n,) of ``model`` at ``X`` (n, d) (exact Cholesky; the caller
    seeds torch)."""
    import gpytorch
    import torch

    Xt = torch.as_tensor(X, dtype=torch.float64)
    with gpytorch.settings.max_cholesky_size(float("inf")), torch.no_grad():
        s = model.posterior(Xt).rsample(torch.Size([1]))
    return s.detach().cpu().numpy().reshape(len(X), -1)[:, 0]


class TuRBO(Baseline):
    """TuRBO-1 with one query per iteration, failure-aware (see module docstring).

    Parameters
    ----------
    d, seed
        As for every baseline.
    outcome : str
        ``"log"``: model ``-log(loss)``; ``"raw"``: ``-loss``.
    n_candidates : int, optional
        Thompson-sampling candidates per proposal (default ``min(5000, max(2000, 200 d))``).
    restart_points : int, optional
        Sobol points of a restart's design (default ``2 d``).
    p_min : float
        Smallest ``p(ok | x)`` of a candidate, in [0, 1) (0: the classifier is not used).
    length_init, length_min, length_max : float
        Trust-region lengths, unit cube (TuRBO: 0.8, 0.5**7, 1.6).
    success_tol : int
        Successes that double the length (TuRBO: 3).
    fail_tol : int
        Failures that halve it (0: TuRBO's ``ceil(max(4 / q, d / q))`` = ``max(4, d)``).
    threads : int
        torch threads during a proposal.
    """

    name = "turbo"
    #: SCBO's success rule and incumbent (:mod:`~sbo.methods.baselines.trust_region`)
    constrained = False

    def __init__(
        self,
        d: int,
        seed: int,
        *,
        outcome: str = "log",
        n_candidates: int | None = None,
        restart_points: int | None = None,
        p_min: float = 0.5,
        length_init: float = 0.8,
        length_min: float = 0.5**7,
        length_max: float = 1.6,
        success_tol: int = 3,
        fail_tol: int = 0,
        threads: int = 1,
    ) -> None:
        super().__init__(d, seed)
        cls = type(self).__name__
        if outcome not in ("log", "raw"):
            raise ValueError(f"{cls}.outcome must be log|raw, got {outcome!r}")
        if n_candidates is None:
            n_candidates = min(5000, max(2000, 200 * self.d))
        if n_candidates < 1:
            raise ValueError(f"{cls}.n_candidates must be >= 1, got {n_candidates}")
        if restart_points is None:
            restart_points = 2 * self.d
        if restart_points < 1:
            raise ValueError(f"{cls}.restart_points must be >= 1, got {restart_points}")
        if not 0.0 <= p_min < 1.0:
            raise ValueError(f"{cls}.p_min must be in [0, 1), got {p_min}")
        if threads < 1:
            raise ValueError(f"{cls}.threads must be >= 1, got {threads}")
        self.tr = TrustRegionConfig(
            length_init=float(length_init),
            length_min=float(length_min),
            length_max=float(length_max),
            success_tol=int(success_tol),
            fail_tol=int(fail_tol),
        )
        self.outcome = outcome
        self.n_candidates = int(n_candidates)
        self.restart_points = int(restart_points)
        self.p_min = float(p_min)
        self.threads = int(threads)
        self._hyper_state: dict | None = None

    def settings(self) -> dict:
        """The options this instance runs with (``results.json``)."""
        return {
            "seed": self.seed,
            "outcome": self.outcome,
            "n_candidates": self.n_candidates,
            "restart_points": self.restart_points,
            "p_min": self.p_min,
            "length_init": self.tr.length_init,
            "length_min": self.tr.length_min,
            "length_max": self.tr.length_max,
            "success_tol": self.tr.success_tol,
            "fail_tol": fail_tolerance(self.tr, self.d, 1),
            "failure_policy": self.failure_handling,
        }

    failure_handling = (
        "exclude + feasibility classifier (sbo.feasibility): Thompson maximum among "
        "candidates with p(ok|x) >= p_min"
    )

    # ------------------------------------------------------------------ state
    def state(self) -> LocalState:
        """The trust region after every told point (replayed; a pure function of the data)."""
        return replay(
            self.losses,
            violations(self.losses),
            self.n_initial,
            self.d,
            config=self.tr,
            restart_points=self.restart_points,
            constrained=self.constrained,
        )

    # ------------------------------------------------------------------ proposal
    def _propose(self) -> np.ndarray:
        import torch

        from sbo.models.surrogate import torch_threads
        from sbo.seeds import derive_seed

        st = self.state()
        if st.design_left > 0:
            return self._restart_point(st)
        seed = derive_seed(self.seed, self.iteration, self.name)
        with torch.random.fork_rng(), torch_threads(self.threads), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # input-scaling / fitting chatter
            torch.manual_seed(seed)
            ok = np.isfinite(self.losses)
            if not ok.any():
                return self._most_feasible(st, seed)
            return self._thompson(st, ok, seed)

    def _restart_point(self, st: LocalState) -> np.ndarray:
        from scipy.stats import qmc

        from sbo.seeds import derive_seed

        rng = np.random.default_rng(derive_seed(self.seed, st.restarts, f"{self.name}-restart"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            design = qmc.Sobol(d=self.d, scramble=True, seed=rng).random(self.restart_points)
        return design[self.restart_points - st.design_left]

    def _local_ok(self, st: LocalState, ok: np.ndarray) -> np.ndarray:
        """The successful points of the current region (all successful points if it has none)."""
        local = ok & (np.arange(len(ok)) >= st.start)
        return local if local.any() else ok

    def _objective_gp(self, U: np.ndarray, loss: np.ndarray) -> Any:
        import torch
        from botorch.models import SingleTaskGP
        from botorch.models.transforms.outcome import Standardize

        from sbo.methods.baselines.botorch_gp import fit_warm

        y = np.log(np.maximum(loss, 1e-12)) if self.outcome == "log" else loss
        X = torch.as_tensor(U, dtype=torch.float64)
        Y = -torch.as_tensor(y, dtype=torch.float64).unsqueeze(-1)
        model = SingleTaskGP(X, Y, outcome_transform=Standardize(m=1))
        self._hyper_state = fit_warm(model, self._hyper_state)
        return model

    def _thompson(self, st: LocalState, ok: np.ndarray, seed: int) -> np.ndarray:
        sel = self._local_ok(st, ok)
        U, loss = self.U[sel], self.losses[sel]
        model = self._objective_gp(U, loss)
        center = self._center(st, ok, U, loss)
        lo, hi = region(center, st.length, _lengthscales(model))
        cand = candidates(center, lo, hi, self.n_candidates, seed)
        f = thompson_sample(model, cand)
        return self._select(cand, f, seed)

    def _center(self, st: LocalState, ok: np.ndarray, U: np.ndarray, loss: np.ndarray):
        """The incumbent: the best successful point of the current region."""
        return U[int(np.argmin(loss))]

    def _select(self, cand: np.ndarray, f: np.ndarray, seed: int) -> np.ndarray:
        """The Thompson maximum among the candidates likely to simulate (module docstring)."""
        from sbo.methods.baselines.botorch_feasible import feasibility_classifier
        from sbo.seeds import derive_seed

        ok = np.isfinite(self.losses)
        feas = None
        if self.p_min > 0:
            fseed = derive_seed(self.seed, self.iteration, "feasibility")
            feas = feasibility_classifier(self.U, ok, fseed, self.threads)
        if feas is None:
            return cand[int(np.argmax(f))]
        p = feas.probability(cand)
        eligible = p >= self.p_min
        if not eligible.any():
            return cand[int(np.argmax(p))]
        return cand[int(np.argmax(np.where(eligible, f, -math.inf)))]

    def _most_feasible(self, st: LocalState, seed: int) -> np.ndarray:
        """No point has simulated: SCBO's rule on the feasibility GP alone (module docstring)."""
        ok = np.isfinite(self.losses)
        model = feasibility_gp(self.U, ok)
        center = self._least_violating(model, np.arange(len(ok)) >= st.start)
        lo, hi = region(center, st.length, _lengthscales(model))
        cand = candidates(center, lo, hi, self.n_candidates, seed)
        c = thompson_sample(model, cand)
        return cand[int(np.argmin(c))]

    def _least_violating(self, model: Any, local: np.ndarray) -> np.ndarray:
        """Among the current region's points (all points if it has none), the one with the
        smallest posterior mean of the constraint (every one violates equally: it failed)."""
        import torch

        idx = np.flatnonzero(local) if local.any() else np.arange(len(local))
        with torch.no_grad():
            X = torch.as_tensor(self.U[idx], dtype=torch.float64)
            mean = model.posterior(X).mean.detach().cpu().numpy().reshape(-1)
        return self.U[idx[int(np.argmin(mean))]]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(d={self.d}, seed={self.seed}, outcome={self.outcome!r})"
