"""Optuna tuning of the surrogate's hyper-parameters (layers, width, lr, batch size, weight decay).

Each trial trains a :class:`sbo.surrogate.Surrogate` on the data with the trial's
:class:`~sbo.surrogate.HyperParams` and returns its validation MAE (standardised units). The
sampler is a seeded TPE and trials run sequentially with no time limit, so the tuned values
depend only on the data and the seed (the loop stores them with the run and reuses them).
"""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from sbo.surrogate import HyperParams, Surrogate, TrainConfig

__all__ = ["TuningConfig", "TuningResult", "tune"]


@dataclass(frozen=True)
class TuningConfig:
    """Search space and budget of the Optuna study.

    Attributes
    ----------
    n_trials : int
        Trials per study (0 disables tuning: the default HyperParams are used).
    layers : tuple of int
        Inclusive range of hidden layers.
    width : tuple of int
        Inclusive range of units per layer (log-uniform).
    lr : tuple of float
        Range of the Adam learning rate (log-uniform).
    batch_sizes : tuple of int
        Candidate mini-batch sizes.
    weight_decay : tuple of float
        Range of the weight decay (log-uniform).
    """

    n_trials: int = 16
    layers: tuple[int, int] = (1, 3)
    width: tuple[int, int] = (16, 128)
    lr: tuple[float, float] = (1e-3, 2e-2)
    batch_sizes: tuple[int, ...] = (32, 64, 128)
    weight_decay: tuple[float, float] = (1e-8, 1e-3)

    def __post_init__(self) -> None:
        if self.n_trials < 0:
            raise ValueError(f"TuningConfig.n_trials must be >= 0, got {self.n_trials}")
        for name in ("layers", "width", "lr", "weight_decay"):
            lo, hi = getattr(self, name)
            if not (0 < lo <= hi):
                raise ValueError(f"TuningConfig.{name} must be 0 < low <= high, got {(lo, hi)}")
            object.__setattr__(self, name, (lo, hi))
        if not self.batch_sizes or min(self.batch_sizes) < 1:
            raise ValueError("TuningConfig.batch_sizes must be non-empty positive integers")
        object.__setattr__(self, "batch_sizes", tuple(int(b) for b in self.batch_sizes))


@dataclass(frozen=True)
class TuningResult:
    """Best hyper-parameters, their validation MAE (standardised) and the study's wall time, s."""

    hyper: HyperParams
    value: float
    n_trials: int
    wall_s: float


@contextlib.contextmanager
def _quiet_optuna() -> Iterator[None]:
    logger = logging.getLogger("optuna")
    old = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(old)


def tune(
    X: np.ndarray,
    Y: np.ndarray,
    seed: int,
    config: TuningConfig | None = None,
    train: TrainConfig | None = None,
) -> TuningResult:
    """Tune the surrogate on (X, Y) with a seeded TPE study.

    Parameters
    ----------
    X, Y : ndarray, shapes (N, d) and (N, n)
        Training data, physical units.
    seed : int
        Seeds the sampler and every trial's training.
    """
    import optuna

    cfg = config or TuningConfig()
    t0 = time.perf_counter()
    if cfg.n_trials == 0:
        return TuningResult(HyperParams(), float("nan"), 0, 0.0)

    def objective(trial: optuna.Trial) -> float:
        hyper = HyperParams(
            n_layers=trial.suggest_int("n_layers", *cfg.layers),
            width=trial.suggest_int("width", *cfg.width, log=True),
            lr=trial.suggest_float("lr", *cfg.lr, log=True),
            batch_size=trial.suggest_categorical("batch_size", list(cfg.batch_sizes)),
            weight_decay=trial.suggest_float("weight_decay", *cfg.weight_decay, log=True),
        )
        return Surrogate(hyper, train).fit(X, Y, seed=seed + trial.number).info.val_mae_std

    with _quiet_optuna():
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(8, cfg.n_trials))
        study = optuna.create_study(direction="minimize", sampler=sampler)
        # start from the defaults, so tuning never does worse than not tuning
        default = HyperParams()
        if (
            cfg.layers[0] <= default.n_layers <= cfg.layers[1]
            and cfg.width[0] <= default.width <= cfg.width[1]
            and cfg.lr[0] <= default.lr <= cfg.lr[1]
            and default.batch_size in cfg.batch_sizes
            and cfg.weight_decay[0] <= default.weight_decay <= cfg.weight_decay[1]
        ):
            study.enqueue_trial(default.to_dict())
        study.optimize(objective, n_trials=cfg.n_trials, gc_after_trial=False)
    best = HyperParams(**study.best_params)
    return TuningResult(best, float(study.best_value), len(study.trials), time.perf_counter() - t0)
