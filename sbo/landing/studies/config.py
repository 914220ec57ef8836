"""Budgets of the analyses: :class:`StudyConfig` (full run and a ``--smoke`` run of seconds)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from sbo.config import LoopConfig, SearchConfig, TrainConfig, TuningConfig, to_dict

__all__ = ["StudyConfig"]


@dataclass(frozen=True)
class StudyConfig:
    """What the analyses spend (simulations, network fits, grid points).

    Attributes
    ----------
    seed : int
        Root seed; every random choice derives its seed from it (:func:`sbo.methods.proposal.derive_seed`).
    sizes : tuple of int
        Successful training points of the data-size sweep (analysis 1).
    design_chunk, design_cap : int
        The shared Sobol design (the Table I run's initial design, extended) is flown in chunks
        of ``design_chunk`` points until it holds ``max(sizes, sensitivity_n)`` successful
        flights, at most ``design_cap`` points.
    n_test, test_cap : int
        The held-out test set (another scrambled Sobol sequence) is flown until it holds
        ``n_test`` successful flights, at most ``test_cap`` points.
    repeats : int
        Network fits (seeds) per data size and per left-out input.
    sensitivity_n : int
        Successful training points of the leave-one-input-out fits (analysis 4).
    bins : int
        Equal-count bins of the model-free variance-based index (analysis 4).
    grid : int
        Points per axis of the loss landscape (analysis 5); ``grid**2`` twin flights.
    n_paths : int
        Search paths drawn (analysis 6).
    warm_best, warm_sobol : int
        Warm-start re-design (analysis 9): the previous run's best points and fresh Sobol points
        in its initial design (plus the previous optimum as its first point).
    epochs : int
        Epochs of the recorded training (analysis 3; no early stop, the product's stop marked).
    loop : LoopConfig
        The product's loop settings for the Table I and Table II runs (goal tolerances are the
        problem's defaults, as ``python -m sbo.optimize`` sets them).
    """

    seed: int = 0
    sizes: tuple[int, ...] = (50, 100, 200, 400, 800, 1600)
    design_chunk: int = 512
    design_cap: int = 8192
    n_test: int = 400
    test_cap: int = 2048
    repeats: int = 3
    sensitivity_n: int = 800
    bins: int = 10
    grid: int = 21
    n_paths: int = 10
    warm_best: int = 20
    warm_sobol: int = 40
    epochs: int = 300
    loop: LoopConfig = field(default_factory=LoopConfig)

    def __post_init__(self) -> None:
        positive = (
            "design_chunk",
            "design_cap",
            "n_test",
            "test_cap",
            "repeats",
            "sensitivity_n",
            "n_paths",
            "warm_sobol",
            "epochs",
        )
        for name in positive:
            if int(getattr(self, name)) < 1:
                raise ValueError(f"StudyConfig.{name} must be >= 1, got {getattr(self, name)}")
        if not self.sizes or min(self.sizes) < 4 or list(self.sizes) != sorted(set(self.sizes)):
            raise ValueError(f"StudyConfig.sizes must be increasing and >= 4, got {self.sizes}")
        if self.grid < 2 or self.bins < 2 or self.warm_best < 0 or self.seed < 0:
            raise ValueError("StudyConfig.grid and bins must be >= 2, warm_best and seed >= 0")
        object.__setattr__(self, "sizes", tuple(int(s) for s in self.sizes))

    @property
    def n_design_ok(self) -> int:
        """Successful flights the shared design must hold."""
        return max(max(self.sizes), self.sensitivity_n)

    @classmethod
    def smoke(cls) -> StudyConfig:
        """A budget of seconds: tiny data, a 3 x 3 grid, 2 iterations, no tuning."""
        loop = LoopConfig(
            n_initial=40,
            max_iterations=2,
            tuning=TuningConfig(n_trials=0),
            train=TrainConfig(max_epochs=60, patience=10),
            search=SearchConfig(starts=8, steps=30),
        )
        return cls(
            sizes=(10, 20, 40),
            design_chunk=32,
            design_cap=256,
            n_test=20,
            test_cap=128,
            repeats=1,
            sensitivity_n=40,
            bins=4,
            grid=3,
            n_paths=4,
            warm_best=4,
            warm_sobol=4,
            epochs=30,
            loop=loop,
        )

    def replace(self, **changes: Any) -> StudyConfig:
        """Copy with fields changed."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON form (recorded in every analysis's JSON)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "loop"}
        out["sizes"] = list(self.sizes)
        out["loop"] = to_dict(self.loop)
        return out
