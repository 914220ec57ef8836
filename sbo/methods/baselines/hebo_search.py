"""HEBO (Cowen-Rivers et al., "HEBO: pushing the limits of sample-efficient hyper-parameter
optimisation", JAIR 2022; winner of the NeurIPS 2020 black-box optimisation challenge).

Uses the ``HEBO`` package (optional extra ``hebo``; see docs/benchmarks.md for how it installs
next to our numpy/torch). Every proposal builds a fresh ``HEBO`` optimiser on the unit cube
(one ``num`` parameter per input), observes every point told so far and asks one suggestion
(its default: a GP with input warping and output power transform, the MACE multi-objective
acquisition ensemble optimised by NSGA-II). Rebuilding per proposal keeps the method a pure
function of (data, seed, iteration), so a resumed run proposes exactly what an uninterrupted one
did.

Failed evaluations: HEBO has no model of unknown failures (its constraints are black-box
*values* to keep below zero; a failed simulation returns none), so:

* :class:`HEBOSearch` (``hebo``): a failed point gets the worst finite loss observed so far
  (the standard treatment, like ``botorch``'s ``penalty``);
* :class:`HEBOConstrained` (``hebo-constrained``): failed points are **left out** of HEBO's
  data and the product's feasibility classifier (:func:`~sbo.methods.baselines.botorch_feasible.
  feasibility_classifier`, the model ``botorch-constrained`` multiplies its EI by) screens
  HEBO's candidates: HEBO is asked for ``candidates`` points of its MACE Pareto set (every one
  optimal for HEBO's own acquisition ensemble) and one of those with p(ok | x) >= ``p_min`` is
  taken at random (seeded), or the most likely to simulate when none is. Until a failure has
  been seen it proposes exactly what ``hebo`` does (same data, same seed).

Determinism: the NumPy and torch global RNGs (which HEBO uses) are seeded from
``(seed, iteration)`` for the suggestion and restored afterwards; torch threads pinned.
"""

from __future__ import annotations

import warnings

import numpy as np

from sbo.methods.baselines.common import Baseline

__all__ = ["HEBOConstrained", "HEBOSearch", "hebo_available"]


def hebo_available() -> bool:
    """True when the ``hebo`` package imports."""
    try:
        import hebo.optimizers.hebo  # noqa: F401
    except Exception:  # noqa: BLE001 - any import failure means "not usable here"
        return False
    return True


class HEBOSearch(Baseline):
    """One HEBO suggestion per ask (see module docstring).

    Parameters
    ----------
    d, seed
        As for every baseline.
    model_name : str
        HEBO's surrogate model (default ``"gp"``).
    threads : int
        torch threads during a suggestion.
    """

    name = "hebo"

    def __init__(self, d: int, seed: int, *, model_name: str = "gp", threads: int = 1) -> None:
        super().__init__(d, seed)
        if threads < 1:
            raise ValueError(f"HEBOSearch.threads must be >= 1, got {threads}")
        self.model_name = str(model_name)
        self.threads = int(threads)

    def settings(self) -> dict:
        return {
            "seed": self.seed,
            "model_name": self.model_name,
            "failure_policy": "penalty (worst finite loss)",
        }

    def _propose(self) -> np.ndarray:
        y = np.where(np.isfinite(self.losses), self.losses, self.worst_loss())
        return self._suggest(self.U, y, 1)[0]

    def _suggest(self, U: np.ndarray, y: np.ndarray, n: int) -> np.ndarray:
        """``n`` HEBO suggestions (n, d) in the unit cube from data ``U`` (N, d), ``y`` (N,),
        seeded by (seed, iteration)."""
        import pandas as pd
        import torch
        from hebo.design_space.design_space import DesignSpace
        from hebo.optimizers.hebo import HEBO

        from sbo.models.surrogate import torch_threads
        from sbo.seeds import derive_seed

        seed = derive_seed(self.seed, self.iteration, "hebo")
        names = [f"u{j}" for j in range(self.d)]
        space = DesignSpace().parse(
            [{"name": n, "type": "num", "lb": 0.0, "ub": 1.0} for n in names]
        )
        np_state = np.random.get_state()  # noqa: NPY002 - HEBO draws from the global RNG
        try:
            with torch.random.fork_rng(), torch_threads(self.threads), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                np.random.seed(seed)  # noqa: NPY002
                torch.manual_seed(seed)
                opt = HEBO(space, model_name=self.model_name, rand_sample=1, scramble_seed=seed)
                if len(y):
                    opt.observe(pd.DataFrame(U, columns=names), np.reshape(y, (-1, 1)))
                rec = opt.suggest(n_suggestions=n)
        finally:
            np.random.set_state(np_state)  # noqa: NPY002
        u = np.asarray(rec[names].to_numpy(dtype=float)).reshape(-1, self.d)
        return np.where(np.all(np.isfinite(u), axis=1, keepdims=True), u, 0.5)  # a bad row: centre

    def __repr__(self) -> str:
        return f"HEBOSearch(d={self.d}, seed={self.seed}, model_name={self.model_name!r})"


class HEBOConstrained(HEBOSearch):
    """HEBO with failed points left out and its candidates screened by p(ok | x) (see module
    docstring).

    Parameters
    ----------
    d, seed, model_name, threads
        As for :class:`HEBOSearch`.
    candidates : int
        Points of HEBO's MACE Pareto set to screen per proposal (>= 2).
    p_min : float
        Smallest p(ok | x) a candidate needs to be taken at random, in (0, 1).
    """

    name = "hebo-constrained"

    def __init__(self, d: int, seed: int, *, candidates: int = 8, p_min: float = 0.5, **kw) -> None:
        super().__init__(d, seed, **kw)
        if candidates < 2:
            raise ValueError(f"HEBOConstrained.candidates must be >= 2, got {candidates}")
        if not 0.0 < p_min < 1.0:
            raise ValueError(f"HEBOConstrained.p_min must be in (0, 1), got {p_min}")
        self.candidates = int(candidates)
        self.p_min = float(p_min)

    def settings(self) -> dict:
        s = super().settings()
        s.update(
            failure_policy="exclude + feasibility classifier (sbo.feasibility) screening "  # as published
            "HEBO's MACE Pareto candidates",
            candidates=self.candidates,
            p_min=self.p_min,
        )
        return s

    def _propose(self) -> np.ndarray:
        from sbo.methods.baselines.botorch_feasible import feasibility_classifier
        from sbo.seeds import derive_seed

        ok = np.isfinite(self.losses)
        feas = feasibility_classifier(
            self.U, ok, derive_seed(self.seed, self.iteration, "feasibility"), self.threads
        )
        if feas is None:  # no failure seen (or nothing but failures): plain HEBO
            return super()._propose()
        cand = self._suggest(self.U[ok], self.losses[ok], self.candidates)
        p = feas.probability(cand)
        eligible = np.flatnonzero(p >= self.p_min)
        rng = np.random.default_rng(derive_seed(self.seed, self.iteration, "hebo-screen"))
        i = int(rng.choice(eligible)) if len(eligible) else int(np.argmax(p))
        return cand[i]
