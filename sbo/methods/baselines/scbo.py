"""SCBO (Eriksson & Poloczek 2021, "Scalable Constrained Bayesian Optimization", AISTATS): TuRBO-1
with the failure modelled as a constraint ``c(x) <= 0`` by its own GP.

The problem interface (:class:`sbo.Problem`) has no constraint outputs: what can be infeasible is
the simulation itself (it fails, or the problem's screen rejects the candidate). SCBO's constraint
is therefore the **signed feasibility** ``c = -1`` (simulated) / ``+1`` (failed), modelled by the
zero-mean feasibility GP of :mod:`sbo.methods.baselines.feasibility_gp` on every told point; a
point's total violation is ``max(c, 0)`` (0 or 1). Every proposal, after the BoTorch SCBO tutorial:

1. the trust region is replayed from the told data with SCBO's rules
   (:func:`~sbo.methods.baselines.trust_region.scbo_success`: a feasible point succeeds when it
   improves the best feasible loss by more than 1e-3 relative, or while the incumbent violates;
   an infeasible one when it violates less than the incumbent), restarts with a Sobol design as
   ``turbo`` (:mod:`sbo.methods.baselines.turbo`);
2. the objective GP on ``-log loss`` of the region's successful points, as ``turbo``;
3. the centre: the region's best feasible point, else its least-violating point (every failed
   point violates by 1; the one where the constraint GP's mean is lowest);
4. candidates as ``turbo`` (perturbation mask, lengths from the objective GP's length-scales);
   one joint Thompson sample of the objective and one of the constraint over them; the
   candidate with the best sampled objective among those whose sampled ``c <= 0``, else the one
   with the smallest sampled violation (BoTorch's ``ConstrainedMaxPosteriorSampling`` rule).

With the failure as the only constraint, SCBO's success rule gives the same region as TuRBO's
(a feasible point after an infeasible incumbent is an improvement in both); the methods differ
in the choice among the candidates: a sampled constraint GP here, the feasibility classifier's
``p(ok | x) >= p_min`` filter in ``turbo``. Same resume rule as ``turbo``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sbo.methods.baselines.feasibility_gp import feasibility_gp
from sbo.methods.baselines.trust_region import LocalState, candidates, region
from sbo.methods.baselines.turbo import TuRBO, _lengthscales, thompson_sample

__all__ = ["SCBO"]


class SCBO(TuRBO):
    """SCBO with one query per iteration and the failure as its constraint (module docstring).

    Parameters are those of :class:`~sbo.methods.baselines.turbo.TuRBO` except ``p_min`` (the
    classifier is not used: the constraint GP decides).
    """

    name = "scbo"
    constrained = True
    failure_handling = (
        "constraint c(x) <= 0: zero-mean GP on the signed feasibility (-1 ok, +1 failed); "
        "Thompson samples of objective and constraint"
    )

    def __init__(self, d: int, seed: int, **options: Any) -> None:
        if "p_min" in options:
            raise ValueError("SCBO: p_min does not apply (the constraint GP decides)")
        super().__init__(d, seed, p_min=0.0, **options)

    def settings(self) -> dict:
        s = super().settings()
        s.pop("p_min")
        return s

    def _thompson(self, st: LocalState, ok: np.ndarray, seed: int) -> np.ndarray:
        sel = self._local_ok(st, ok)
        model = self._objective_gp(self.U[sel], self.losses[sel])
        cmodel = feasibility_gp(self.U, ok)
        local = np.arange(len(ok)) >= st.start
        if (ok & local).any():  # the region's best feasible point
            idx = np.flatnonzero(ok & local)
            center = self.U[idx[int(np.argmin(self.losses[idx]))]]
        else:  # its least-violating one
            center = self._least_violating(cmodel, local)
        lo, hi = region(center, st.length, _lengthscales(model))
        cand = candidates(center, lo, hi, self.n_candidates, seed)
        f = thompson_sample(model, cand)
        c = thompson_sample(cmodel, cand)
        feasible = c <= 0
        if feasible.any():
            return cand[int(np.argmax(np.where(feasible, f, -np.inf)))]
        return cand[int(np.argmin(c))]
