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
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sbo.config import ConfigError, check_seed
from sbo.problems.chance import ESTIMATORS
from sbo.problems.robust import STATISTICS, TARGETS
from twin.disturbances import TURBULENCE_LEVELS

__all__ = ["CHANCE_KEYS", "ROBUST_N_INITIAL", "VERIFY_KEYS", "RobustConfig"]

#: Initial-design size of a robust run unless set (each point costs N flights; the still-air
#: default is 400).
ROBUST_N_INITIAL = 100
#: Keys of the chance-constrained design (left out of a store's fingerprint when unused, so a
#: robust store written before them still resumes).
CHANCE_KEYS: tuple[str, ...] = ("requirements", "estimator")
#: Keys of the verification stage (never in the fingerprint: it runs after the search, in
#: stores of its own).
VERIFY_KEYS: tuple[str, ...] = (
    "verify_candidates",
    "verify_min_flights",
    "verify_cap",
    "verify_batch",
    "verify_confidence",
)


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
    requirements : str
        ``""`` (default: no chance constraints), ``"default"`` or a requirements TOML file
        (:func:`sbo.landing.montecarlo.decide.load_requirements`): every query gets one
        chance-constraint margin per requirement (:mod:`sbo.landing.robust_chance`).
    estimator : str
        One of :data:`sbo.problems.chance.ESTIMATORS` (default ``"normal"``).
    verify_candidates : int
        Leading candidates flown on fresh draws after the search (>= 1, default 3).
    verify_min_flights, verify_cap, verify_batch : int
        Their Monte Carlo until decided: first look, cap and batch (flights; defaults 3000,
        12000, 500; ``1 <= min_flights <= cap``).
    verify_confidence : float
        Confidence of the verification verdict over all looks, in (0, 1) (default 0.95).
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
    requirements: str = ""
    estimator: str = "normal"
    verify_candidates: int = 3
    verify_min_flights: int = 3000
    verify_cap: int = 12000
    verify_batch: int = 500
    verify_confidence: float = 0.95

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
        self._check_chance(bad)
        for name in ("beta", "k", "failure_loss"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "n", int(self.n))
        for name in VERIFY_KEYS[:-1]:
            object.__setattr__(self, name, int(getattr(self, name)))
        object.__setattr__(self, "verify_confidence", float(self.verify_confidence))
        object.__setattr__(self, "seed", int(self.seed))
        if isinstance(self.dispersions, Mapping):
            object.__setattr__(self, "dispersions", dict(self.dispersions))

    def _check_chance(self, bad: Any) -> None:
        """The chance-constraint and verification keys."""
        if not isinstance(self.requirements, str):
            raise bad("requirements", "must be 'default' or a requirements TOML file name")
        if self.estimator not in ESTIMATORS:
            raise bad("estimator", f"must be one of {', '.join(ESTIMATORS)}")
        for name in ("verify_candidates", "verify_min_flights", "verify_cap", "verify_batch"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
                raise bad(name, "must be an integer >= 1")
        if self.verify_min_flights > self.verify_cap:
            raise bad("verify_min_flights", f"must be <= verify_cap ({self.verify_cap})")
        c = self.verify_confidence
        if isinstance(c, bool) or not isinstance(c, int | float) or not 0.0 < c < 1.0:
            raise bad("verify_confidence", "must be in (0, 1)")
        if not self.requirements:
            changed = [k for k in VERIFY_KEYS if getattr(self, k) != _DEFAULTS[k]]
            if changed or self.estimator != "normal":
                key = (changed or ["estimator"])[0]
                raise bad(key, "applies only with robust.requirements (--requirements)")

    @property
    def chance(self) -> bool:
        """Chance-constrained design: requirements are set."""
        return bool(self.requirements)

    def dispersion_spec(self) -> Mapping[str, Any]:
        """The ``dispersions`` table as given: the file's (its ``[dispersions]`` table, or its
        top level), the inline table, or ``{}`` for the default set (turbulence not added).

        Raises
        ------
        ConfigError
            An unreadable file or bad TOML (the message names ``robust.dispersions``).
        """
        spec = self.dispersions
        if not (isinstance(spec, str) and spec):
            return spec or {}
        try:
            data = tomllib.loads(Path(spec).read_text())
        except OSError as exc:
            raise ConfigError(f"robust.dispersions: cannot read {spec}: {exc.strerror}") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"robust.dispersions: {spec} is not valid TOML: {exc}") from None
        return data.get("dispersions", data)

    def fingerprint_dict(self) -> dict[str, Any]:
        """:meth:`to_dict` without the verification keys (and without the chance keys when no
        requirements are set), for a store's fingerprint."""
        d = self.to_dict()
        for k in VERIFY_KEYS + (() if self.chance else CHANCE_KEYS):
            d.pop(k)
        return d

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


_DEFAULTS: dict[str, Any] = {
    k: f.default for k, f in RobustConfig.__dataclass_fields__.items() if k in VERIFY_KEYS
}
