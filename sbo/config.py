"""Configuration of the optimisation loop (frozen, validated dataclasses).

:class:`LoopConfig` gathers everything that decides what the loop does: the initial design, the
surrogate (training, Optuna tuning), the input search, the handling of failed evaluations and the
stopping criteria. :func:`from_dict` builds any of these dataclasses from a nested mapping (a TOML
table) and rejects unknown keys by name, which is what ``python -m sbo.optimize --config`` uses.

Every invalid value is a :class:`ConfigError` (a ``ValueError``) whose one-line message names the
key as in the TOML file (``hyper.n_layers``, ``loop.seed``, ...) and the allowed range; a command
line prints it and exits 2. :func:`check_seed` is the one rule for every seed of a run.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, TypeVar

import numpy as np

__all__ = [
    "FAILURE_POLICIES",
    "SEED_LIMIT",
    "ConfigError",
    "HyperParams",
    "LoopConfig",
    "SearchConfig",
    "StopConfig",
    "TrainConfig",
    "TuningConfig",
    "check_seed",
    "from_dict",
    "to_dict",
]

#: How failed evaluations enter the surrogate's training data.
#: ``"exclude"``: left out (their inputs still count as evaluated, so they are never re-proposed).
#: ``"penalty"``: included with, for every output, the worst value (largest scaled distance to its
#: target) observed among the successful evaluations, so the surrogate learns to avoid the region.
#: ``"classifier"``: excluded from the regression; a feasibility classifier p(ok | x) trained on
#: every evaluation adds ``feasibility_weight * -log p(ok | x)`` to the search objective.
FAILURE_POLICIES: tuple[str, ...] = ("exclude", "penalty", "classifier")
#: Seeds are integers in ``[0, SEED_LIMIT)``: every run's seed fits the store's integer column
#: and every random generator the project seeds.
SEED_LIMIT = 2**31


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


def check_seed(seed: Any, name: str) -> int:
    """``seed`` (an ``int`` or NumPy integer) as an int in ``[0, 2**31)`` (:data:`SEED_LIMIT`),
    else a :class:`ConfigError` calling it ``name`` (``"--seed"``, ``"loop.seed"``, ...).

    Examples
    --------
    >>> check_seed(7, "loop.seed")
    7
    >>> check_seed(-1, "--seed")
    Traceback (most recent call last):
    ...
    sbo.config.ConfigError: --seed must be an integer in [0, 2**31), got -1
    """
    ok = isinstance(seed, int | np.integer) and not isinstance(seed, bool)
    if not ok or not 0 <= seed < SEED_LIMIT:
        raise ConfigError(f"{name} must be an integer in [0, 2**31), got {seed!r}")
    return int(seed)


@dataclass(frozen=True)
class HyperParams:
    """Architecture and optimiser settings (the ones tuned by Optuna).

    Attributes
    ----------
    n_layers : int
        Number of hidden layers (>= 1).
    width : int
        Units per hidden layer.
    lr : float
        Adam learning rate.
    batch_size : int
        Mini-batch size (samples).
    weight_decay : float
        Adam L2 weight decay.
    """

    n_layers: int = 2
    width: int = 64
    lr: float = 5e-3
    batch_size: int = 64
    weight_decay: float = 1e-6

    def __post_init__(self) -> None:
        if not (1 <= int(self.n_layers) <= 8):
            raise ConfigError(f"hyper.n_layers must be in 1..8, got {self.n_layers}")
        if not (1 <= int(self.width) <= 4096):
            raise ConfigError(f"hyper.width must be in 1..4096, got {self.width}")
        if not (0 < self.lr < 1):
            raise ConfigError(f"hyper.lr must be in (0, 1), got {self.lr}")
        if int(self.batch_size) < 1:
            raise ConfigError(f"hyper.batch_size must be >= 1, got {self.batch_size}")
        if not (self.weight_decay >= 0 and math.isfinite(self.weight_decay)):
            raise ConfigError(
                f"hyper.weight_decay must be finite and >= 0, got {self.weight_decay}"
            )
        for name in ("n_layers", "width", "batch_size"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name in ("lr", "weight_decay"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class TrainConfig:
    """Training loop settings (not tuned).

    Attributes
    ----------
    max_epochs : int
        Upper bound on passes over the training split.
    patience : int
        Stop after this many epochs without a better validation MAE.
    val_fraction : float
        Share of the data held out for validation/early stopping (0 < f < 1).
    threads : int
        torch intra-op threads during training (restored afterwards).
    """

    max_epochs: int = 300
    patience: int = 25
    val_fraction: float = 0.2
    threads: int = 1

    def __post_init__(self) -> None:
        for name in ("max_epochs", "patience", "threads"):
            if getattr(self, name) < 1:
                raise ConfigError(f"train.{name} must be >= 1, got {getattr(self, name)}")
        if not (0.0 < self.val_fraction < 1.0):
            raise ConfigError(f"train.val_fraction must be in (0, 1), got {self.val_fraction}")


@dataclass(frozen=True)
class SearchConfig:
    """Settings of the batch input search.

    Attributes
    ----------
    starts : int
        Number of Sobol start vectors optimised together (paper: 100).
    steps : int
        SGD steps (paper: 500).
    lr : float
        SGD learning rate in normalised input units (box width = 1).
    momentum : float
        SGD momentum.
    clamp : bool
        Also clamp the inputs to the box after each step (the soft penalty is always on).
    duplicate_tol : float
        Candidates closer than this (max-norm, normalised units) to an evaluated point are not
        proposed.
    threads : int
        torch threads during the search (restored afterwards).
    """

    starts: int = 100
    steps: int = 500
    lr: float = 0.01
    momentum: float = 0.9
    clamp: bool = True
    duplicate_tol: float = 1e-6
    threads: int = 1

    def __post_init__(self) -> None:
        if self.starts < 1:
            raise ConfigError(f"search.starts must be >= 1, got {self.starts}")
        if self.steps < 0:
            raise ConfigError(f"search.steps must be >= 0, got {self.steps}")
        if not (self.lr > 0):
            raise ConfigError(f"search.lr must be > 0, got {self.lr}")
        if not (0 <= self.momentum < 1):
            raise ConfigError(f"search.momentum must be in [0, 1), got {self.momentum}")
        if not (self.duplicate_tol >= 0):
            raise ConfigError(f"search.duplicate_tol must be >= 0, got {self.duplicate_tol}")
        if self.threads < 1:
            raise ConfigError(f"search.threads must be >= 1, got {self.threads}")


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
    batch_sizes: tuple[int, ...] = (64, 128, 256)
    weight_decay: tuple[float, float] = (1e-8, 1e-3)

    def __post_init__(self) -> None:
        if self.n_trials < 0:
            raise ConfigError(f"tuning.n_trials must be >= 0, got {self.n_trials}")
        for name in ("layers", "width", "lr", "weight_decay"):
            lo, hi = getattr(self, name)
            if not (0 < lo <= hi):
                raise ConfigError(f"tuning.{name} must be 0 < low <= high, got {(lo, hi)}")
            object.__setattr__(self, name, (lo, hi))
        if not self.batch_sizes or min(self.batch_sizes) < 1:
            raise ConfigError(f"tuning.batch_sizes must be integers >= 1, got {self.batch_sizes!r}")
        object.__setattr__(self, "batch_sizes", tuple(int(b) for b in self.batch_sizes))


@dataclass(frozen=True)
class StopConfig:
    """Stopping criteria, checked every iteration (paper: goal / converged / max iterations).

    Attributes
    ----------
    tolerances : dict of str to float, optional
        Per-output goal tolerance, physical units: the run stops with ``"goal"`` once an evaluated
        point has ``|y - target| <= tol`` for every named output. ``None`` disables the criterion.
    patience : int
        Stop with ``"converged: no improvement"`` after this many iterations without the best loss
        improving by more than ``min_improvement`` (0 disables).
    min_improvement : float
        Smallest decrease of the best loss that counts as improvement (objective units).
    repeat_tol : float
        Stop with ``"converged: proposal repeats"`` when the proposal is within this max-norm
        distance (normalised input units) of the previous iteration's proposal (0 disables).
    """

    tolerances: dict[str, float] | None = None
    patience: int = 20
    min_improvement: float = 1e-4
    repeat_tol: float = 1e-3

    def __post_init__(self) -> None:
        if self.tolerances is not None:
            tol = {str(k): float(v) for k, v in dict(self.tolerances).items()}
            bad = {k: v for k, v in tol.items() if not (v >= 0 and math.isfinite(v))}
            if bad:
                raise ConfigError(f"stop.tolerances must be finite and >= 0: {bad}")
            object.__setattr__(self, "tolerances", tol)
        if self.patience < 0 or self.min_improvement < 0 or self.repeat_tol < 0:
            raise ConfigError("stop.patience, min_improvement and repeat_tol must be >= 0")


@dataclass(frozen=True)
class LoopConfig:
    """Everything that decides the loop's choices.

    Attributes
    ----------
    n_initial : int
        Size of the scrambled-Sobol initial design (paper: 400).
    max_iterations : int
        Surrogate iterations (one simulation each) at most.
    seed : int
        Root seed; every random choice derives its own seed from (seed, iteration, purpose).
    retune_every : int
        Re-run the Optuna study every k iterations (0: tune once, on the initial data).
    failure_policy : str
        One of :data:`FAILURE_POLICIES`.
    feasibility_weight : float
        Weight of ``-log p(ok | x)`` in the search objective (policy ``"classifier"``).
    hyper : HyperParams
        Hyper-parameters used when tuning is disabled (``tuning.n_trials == 0``).
    train, tuning, search, stop
        Sub-configurations.
    """

    n_initial: int = 400
    max_iterations: int = 30
    seed: int = 0
    retune_every: int = 0
    failure_policy: str = "classifier"
    feasibility_weight: float = 1.0
    hyper: HyperParams = field(default_factory=HyperParams)
    train: TrainConfig = field(default_factory=TrainConfig)
    tuning: TuningConfig = field(default_factory=TuningConfig)
    search: SearchConfig = field(default_factory=SearchConfig)
    stop: StopConfig = field(default_factory=StopConfig)

    def __post_init__(self) -> None:
        if self.n_initial < 2:
            raise ConfigError(f"loop.n_initial must be >= 2, got {self.n_initial}")
        if self.max_iterations < 0:
            raise ConfigError(f"loop.max_iterations must be >= 0, got {self.max_iterations}")
        check_seed(self.seed, "loop.seed")
        if self.retune_every < 0:
            raise ConfigError(f"loop.retune_every must be >= 0, got {self.retune_every}")
        if not (self.feasibility_weight >= 0 and math.isfinite(self.feasibility_weight)):
            raise ConfigError(
                f"loop.feasibility_weight must be >= 0, got {self.feasibility_weight}"
            )
        if self.failure_policy not in FAILURE_POLICIES:
            raise ConfigError(
                f"loop.failure_policy must be one of {FAILURE_POLICIES}, got {self.failure_policy!r}"
            )

    def replace(self, **changes: Any) -> LoopConfig:
        """Copy with top-level fields changed."""
        return dataclasses.replace(self, **changes)


T = TypeVar("T")


def to_dict(obj: Any) -> dict[str, Any]:
    """JSON-serialisable nested dict of a config dataclass."""
    return dataclasses.asdict(obj)


def _convert(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} must be a table, got {value!r}")
        return from_dict(tp, value, where)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return None if value is None else _convert(args[0], value, where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where} must be an array, got {value!r}")
        args = typing.get_args(tp)
        inner = args[0] if args else Any
        return tuple(_convert(inner, v, where) for v in value)
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where} must be a table, got {value!r}")
        return dict(value)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
        return value
    return value


def from_dict(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build dataclass ``cls`` from a nested mapping; unknown keys raise :class:`ConfigError`."""
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(names))
    prefix = f"{where}." if where else ""
    if unknown:
        raise ConfigError(
            f"unknown config key(s) {', '.join(prefix + k for k in unknown)}; "
            f"known: {', '.join(names)}"
        )
    kwargs = {k: _convert(hints[k], v, prefix + k) for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where or cls.__name__}: {exc}") from exc
