"""CMA-ES (Hansen) from the best initial point, via the ``cmaes`` package, in the unit cube.

The evolution strategy starts at ``x0`` = the initial point with the lowest loss (the nominal or
a point of the Sobol design) with step size ``sigma0`` in unit-cube coordinates (default 0.05: a
twentieth of every box width, a local refinement around a point that is already the best of
hundreds, not a global search; on the 13-D ``landing-like`` problem with 400 initial points and
30 queries, sigma0 = 0.03 / 0.05 / 0.1 / 0.2 / 0.3 kept 59 / 64 / 77 / 91 / 98 % of the initial
best loss, mean of 5 seeds) and the package's default population size ``4 + floor(3 ln d)`` (11 for
d = 13). Box constraints are the package's: candidates outside [0, 1]^d are resampled.

One point per iteration: :meth:`ask` hands out the candidates of the current generation one at a
time; when the generation's last loss is told, the whole generation is passed to ``CMA.tell``.
A failed evaluation (loss ``inf``) is ranked as the worst finite loss observed so far (CMA-ES
only uses ranks, so this only says "worst"). Deterministic for a given seed (``CMA(seed=...)``).
"""

from __future__ import annotations

import numpy as np

from sbo.methods.baselines.common import Baseline

__all__ = ["CMAESSearch"]


class CMAESSearch(Baseline):
    """CMA-ES with one evaluation per ask/tell (see module docstring).

    Parameters
    ----------
    d : int
        Number of inputs.
    seed : int
        Seed of the strategy's sampling.
    sigma0 : float
        Initial step size, unit-cube coordinates.
    population_size : int, optional
        Candidates per generation (default ``4 + floor(3 ln d)``).
    """

    name = "cmaes"

    def __init__(
        self, d: int, seed: int, *, sigma0: float = 0.05, population_size: int | None = None
    ) -> None:
        super().__init__(d, seed)
        if not (sigma0 > 0):
            raise ValueError(f"CMAESSearch.sigma0 must be > 0, got {sigma0}")
        if population_size is not None and population_size < 2:
            raise ValueError(f"CMAESSearch.population_size must be >= 2, got {population_size}")
        self.sigma0 = float(sigma0)
        self.population_size = population_size
        self._es = None
        self._generation: list[tuple[np.ndarray, float]] = []

    def settings(self) -> dict:
        return {
            "seed": self.seed,
            "sigma0": self.sigma0,
            "population_size": self.population_size,
            "infeasible": "rank last",
        }

    @property
    def x0(self) -> np.ndarray:
        """The start point: best initial point (box centre when every initial point failed)."""
        L = self.losses[: self.n_initial]
        if len(L) == 0 or not np.any(np.isfinite(L)):
            return np.full(self.d, 0.5)
        return self.U[int(np.argmin(L))].copy()

    def _start(self) -> None:
        from cmaes import CMA

        mean = np.clip(self.x0, 1e-9, 1 - 1e-9)
        self._es = CMA(
            mean=mean,
            sigma=self.sigma0,
            bounds=np.tile([0.0, 1.0], (self.d, 1)),
            seed=self.seed % 2**32,
            population_size=self.population_size,
        )
        self._generation = []

    def _propose(self) -> np.ndarray:
        return self._es.ask()

    def _tell(self, u: np.ndarray, loss: float) -> None:
        self._generation.append((u, loss))
        if len(self._generation) == self._es.population_size:
            worst = self.worst_loss()
            self._es.tell(
                [(v, loss if np.isfinite(loss) else worst) for v, loss in self._generation]
            )
            self._generation = []

    def __repr__(self) -> str:
        return f"CMAESSearch(d={self.d}, seed={self.seed}, sigma0={self.sigma0})"


class CMAESResample(CMAESSearch):
    """CMA-ES that **resamples** infeasible candidates instead of ranking them last.

    The standard treatment of infeasible solutions in CMA-ES (Hansen, "The CMA Evolution
    Strategy: A Tutorial", resampling): a candidate whose simulation failed is dropped from its
    generation and a new candidate is drawn from the same search distribution; the generation
    is told to the strategy once it holds ``population_size`` successful candidates, so the
    distribution is adapted on feasible points only. Each failed draw still costs its
    simulation (here feasibility is only known by simulating). After ``max_resamples`` failures
    within one generation (default: the population size), further failures of that generation
    are ranked last (the worst finite loss seen), so that a distribution sitting in a failing
    region still moves.

    ``sigma0`` default 0.2 (unit cube): chosen from a measured sweep, see docs/benchmarks.md
    ("CMA-ES step size").
    """

    name = "cmaes-resample"

    def __init__(
        self,
        d: int,
        seed: int,
        *,
        sigma0: float = 0.2,
        population_size: int | None = None,
        max_resamples: int | None = None,
    ) -> None:
        super().__init__(d, seed, sigma0=sigma0, population_size=population_size)
        if max_resamples is not None and max_resamples < 0:
            raise ValueError(f"CMAESResample.max_resamples must be >= 0, got {max_resamples}")
        self.max_resamples = max_resamples
        self._failed_in_generation = 0
        self.n_resampled = 0

    def settings(self) -> dict:
        s = super().settings()
        s.update(infeasible="resample", max_resamples=self.max_resamples)
        return s

    def _tell(self, u: np.ndarray, loss: float) -> None:
        if not np.isfinite(loss):
            self._failed_in_generation += 1
            limit = self._es.population_size if self.max_resamples is None else self.max_resamples
            if self._failed_in_generation <= limit:
                self.n_resampled += 1
                return  # dropped: the next ask() draws a replacement
        self._generation.append((u, loss))
        if len(self._generation) == self._es.population_size:
            worst = self.worst_loss()
            self._es.tell([(v, x if np.isfinite(x) else worst) for v, x in self._generation])
            self._generation = []
            self._failed_in_generation = 0
