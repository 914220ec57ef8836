"""Configuration of the optimisation loop (frozen, validated dataclasses).

:class:`LoopConfig` gathers everything that decides what the loop does: the initial design, the
surrogate (training, Optuna tuning), the input search, the handling of failed evaluations and the
stopping criteria. :func:`from_dict` builds any of these dataclasses from a nested mapping (a TOML
table) and rejects unknown keys by name, which is what ``python -m sbo.optimize --config`` uses.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from sbo.search import SearchConfig
from sbo.surrogate import HyperParams, TrainConfig
from sbo.tuning import TuningConfig

__all__ = [
    "FAILURE_POLICIES",
    "ConfigError",
    "HyperParams",
    "LoopConfig",
    "SearchConfig",
    "StopConfig",
    "TrainConfig",
    "TuningConfig",
    "from_dict",
    "to_dict",
]

#: How failed evaluations enter the surrogate's training data.
#: ``"exclude"``: left out (their inputs still count as evaluated, so they are never re-proposed).
#: ``"penalty"``: included with, for every output, the worst value (largest scaled distance to its
#: target) observed among the successful evaluations, so the surrogate learns to avoid the region.
FAILURE_POLICIES: tuple[str, ...] = ("exclude", "penalty")


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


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
    patience: int = 10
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
    hyper : HyperParams
        Hyper-parameters used when tuning is disabled (``tuning.n_trials == 0``).
    train, tuning, search, stop
        Sub-configurations.
    """

    n_initial: int = 400
    max_iterations: int = 30
    seed: int = 0
    retune_every: int = 0
    failure_policy: str = "exclude"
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
        if self.seed < 0:
            raise ConfigError(f"loop.seed must be >= 0, got {self.seed}")
        if self.retune_every < 0:
            raise ConfigError(f"loop.retune_every must be >= 0, got {self.retune_every}")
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
