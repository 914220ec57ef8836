"""The robust landing run's settings: the ``[robust]`` table and ``--robust N`` (docs/robust.md).

A robust query flies its i-loads through ``n`` dispersion draws and is scored by one statistic
of the per-flight landing losses (:mod:`sbo.problems.robust`, which knows no landing). What is
landing here: the dispersed days (a dispersion file or table, at a turbulence level of the twin,
:data:`twin.disturbances.TURBULENCE_LEVELS`) and the loss of a failed flight.

**The failure-loss floor.** A failed flight (crash, no touchdown, off the runway, ...) scores
``max(failure_loss, L_max + 1)`` (:func:`sbo.problems.robust.failure_loss_of`), where ``L_max`` is
the largest loss of the query's own landed flights. The default ``failure_loss = 10`` is about
the loss of a landing at the structural sink-rate limit (9.6 ft/s: 2 x 7.6 / 0.5 / 3 = 10.1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from sbo.config import ConfigError, check_seed
from sbo.problems.robust import STATISTICS, TARGETS
from twin.disturbances import TURBULENCE_LEVELS

__all__ = ["ROBUST_N_INITIAL", "RobustConfig"]

#: Initial-design size of a robust run unless set (each point costs N flights; the still-air
#: default is 400).
ROBUST_N_INITIAL = 100


@dataclass(frozen=True)
class RobustConfig:
    """The ``[robust]`` table (and ``--robust N``).

    Its attributes ``statistic``, ``beta``, ``k``, ``failure_loss`` and ``surrogate`` are what
    :func:`sbo.problems.robust.aggregate` reads.

    Attributes
    ----------
    n : int
        Dispersed flights per query (>= 1).
    seed : int
        Seed of the draws, in [0, 2**31) (:func:`sbo.config.check_seed`): every query flies
        draws ``(seed, 0) .. (seed, n - 1)``.
    statistic : str
        One of :data:`sbo.problems.robust.STATISTICS` (default ``"cvar"``).
    beta : float
        CVaR level in (0, 1): the mean of the worst ``1 - beta`` share (default 0.9).
    k : float
        Sigma multiplier of ``mean_std`` (>= 0, default 2).
    failure_loss : float
        Floor of a failed flight's loss (> 0, default 10; module docstring).
    surrogate : str
        One of :data:`sbo.problems.robust.TARGETS` (default ``"loss"``).
    turbulence : str
        Turbulence level of the default dispersion set (one of
        :data:`twin.disturbances.TURBULENCE_LEVELS`: ``none``, ``light``, ``moderate``,
        ``severe``; a dispersion table's own ``turbulence`` wins).
    dispersions : str or dict
        A dispersion TOML file, or an inline ``[robust.dispersions]`` table (empty: the default
        set at ``turbulence``).
    """

    n: int = 16
    seed: int = 0
    statistic: str = "cvar"
    beta: float = 0.9
    k: float = 2.0
    failure_loss: float = 10.0
    surrogate: str = "loss"
    turbulence: str = "moderate"
    dispersions: Any = field(default_factory=dict)

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ConfigError:
            return ConfigError(f"robust.{name} {why}, got {getattr(self, name)!r}")

        if isinstance(self.n, bool) or not isinstance(self.n, int | np.integer):
            raise bad("n", "must be an integer")
        if self.n < 1:
            raise bad("n", "must be >= 1 (flights per query)")
        check_seed(self.seed, "robust.seed")
        if self.statistic not in STATISTICS:
            raise bad("statistic", f"must be one of {', '.join(STATISTICS)}")
        if not (0.0 < float(self.beta) < 1.0):
            raise bad("beta", "must be in (0, 1)")
        if not (math.isfinite(self.k) and self.k >= 0):
            raise bad("k", "must be a finite number >= 0")
        if not (math.isfinite(self.failure_loss) and self.failure_loss > 0):
            raise bad("failure_loss", "must be a finite number > 0")
        if self.surrogate not in TARGETS:
            raise bad("surrogate", f"must be one of {', '.join(TARGETS)}")
        if self.turbulence not in tuple(TURBULENCE_LEVELS):  # (any value, hashable or not)
            raise bad("turbulence", f"must be one of {', '.join(TURBULENCE_LEVELS)}")
        if not isinstance(self.dispersions, str | Mapping):
            raise bad("dispersions", "must be a file name or a table")
        for name in ("beta", "k", "failure_loss"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "n", int(self.n))
        object.__setattr__(self, "seed", int(self.seed))
        if isinstance(self.dispersions, Mapping):
            object.__setattr__(self, "dispersions", dict(self.dispersions))

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any]) -> RobustConfig:
        """From a ``[robust]`` table; unknown keys are a :class:`ConfigError` naming them."""
        names = list(cls.__dataclass_fields__)
        unknown = sorted(set(table) - set(names))
        if unknown:
            raise ConfigError(
                f"unknown config key(s) {', '.join('robust.' + k for k in unknown)}; "
                f"known: {', '.join(names)}"
            )
        try:
            return cls(**dict(table))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, ConfigError):
                raise
            raise ConfigError(f"robust: {exc}") from None

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (store fingerprints, results)."""
        return asdict(self)
