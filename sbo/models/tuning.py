"""Optuna tuning of the surrogate's hyper-parameters (layers, width, lr, batch size, weight decay).

Each trial trains a :class:`sbo.models.surrogate.Surrogate` on the data with the trial's
:class:`~sbo.models.surrogate.HyperParams` and returns its validation MAE (standardised units). The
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

from sbo.config import HyperParams, TrainConfig, TuningConfig
from sbo.models.surrogate import Surrogate

__all__ = ["TuningConfig", "TuningResult", "tune"]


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
