"""Quasi-random (scrambled Sobol) search: the paper's "Monte Carlo" comparison.

Ruff et al. compare their loop against quasi-random search that keeps querying Sobol points
after the shared initial design ("quasi-random search takes 30 queries to reduce the loss from
0.16 to 0.13"). :class:`SobolSearch` does exactly that: it ignores the losses and returns the
next points of a scrambled Sobol sequence.

Which sequence: with ``skip = n_initial`` and the seed the loop used for its initial design
(``derive_seed(seed, -1, "initial")``, see :func:`sbo.search.input_search.sobol`) it **continues the loop's own
sequence** past the initial design: points ``n_initial, n_initial + 1, ...`` of the very sequence
whose first ``n_initial`` points are the initial design, so it never repeats an initial point and
the initial design plus the search is one low-discrepancy sample. With ``skip = 0`` and another
seed it is an independent scrambled stream. The benchmark uses the continuation.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import qmc

from sbo.methods.baselines.common import Baseline

__all__ = ["SobolSearch"]


class SobolSearch(Baseline):
    """Next points of a scrambled Sobol sequence (losses are not used).

    Parameters
    ----------
    d : int
        Number of inputs.
    seed : int
        Scrambling seed (as :func:`sbo.search.input_search.sobol`: ``np.random.default_rng(seed)``).
    skip : int
        Points of the sequence to skip first (the initial design's size to continue it).
    """

    name = "sobol"

    def __init__(self, d: int, seed: int, *, skip: int = 0) -> None:
        super().__init__(d, seed)
        if skip < 0:
            raise ValueError(f"SobolSearch.skip must be >= 0, got {skip}")
        self.skip = int(skip)
        self._engine = qmc.Sobol(d=self.d, scramble=True, seed=np.random.default_rng(self.seed))
        if self.skip:
            self._engine.fast_forward(self.skip)

    def settings(self) -> dict:
        return {"seed": self.seed, "skip": self.skip}

    def _propose(self) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "balance properties" for n != 2**m
            return self._engine.random(1)[0]

    def __repr__(self) -> str:
        return f"SobolSearch(d={self.d}, seed={self.seed}, skip={self.skip})"
