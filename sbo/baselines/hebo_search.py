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
*values* to keep below zero; a failed simulation returns none), so a failed point gets the
worst finite loss observed so far (the standard treatment, like ``botorch``'s ``penalty``).

Determinism: the NumPy and torch global RNGs (which HEBO uses) are seeded from
``(seed, iteration)`` for the suggestion and restored afterwards; torch threads pinned.
"""

from __future__ import annotations

import warnings

import numpy as np

from sbo.baselines.common import Baseline

__all__ = ["HEBOSearch", "hebo_available"]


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
        import pandas as pd
        import torch
        from hebo.design_space.design_space import DesignSpace
        from hebo.optimizers.hebo import HEBO

        from sbo.proposal import derive_seed
        from sbo.surrogate import torch_threads

        seed = derive_seed(self.seed, self.iteration, "hebo")
        names = [f"u{j}" for j in range(self.d)]
        space = DesignSpace().parse(
            [{"name": n, "type": "num", "lb": 0.0, "ub": 1.0} for n in names]
        )
        y = np.where(np.isfinite(self.losses), self.losses, self.worst_loss())
        np_state = np.random.get_state()  # noqa: NPY002 - HEBO draws from the global RNG
        try:
            with torch.random.fork_rng(), torch_threads(self.threads), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                np.random.seed(seed)  # noqa: NPY002
                torch.manual_seed(seed)
                opt = HEBO(space, model_name=self.model_name, rand_sample=1, scramble_seed=seed)
                if len(y):
                    opt.observe(pd.DataFrame(self.U, columns=names), y.reshape(-1, 1))
                rec = opt.suggest(n_suggestions=1)
        finally:
            np.random.set_state(np_state)  # noqa: NPY002
        u = np.asarray(rec[names].to_numpy(dtype=float)).reshape(self.d)
        return u if np.all(np.isfinite(u)) else np.full(self.d, 0.5)

    def __repr__(self) -> str:
        return f"HEBOSearch(d={self.d}, seed={self.seed}, model_name={self.model_name!r})"
