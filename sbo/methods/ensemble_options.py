"""The ``[method]`` options of ``--method ensemble`` (:class:`EnsembleOptions`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from sbo.config import ConfigError, from_dict
from sbo.models.ensemble import EnsembleConfig
from sbo.search.acquisition import ACQUISITIONS
from sbo.search.trust_region import TrustRegionConfig

__all__ = ["INITIAL_RULES", "EnsembleOptions"]

#: How the ensemble method sizes its initial design (:class:`EnsembleOptions`).
INITIAL_RULES: tuple[str, ...] = ("fixed", "adaptive")


@dataclass(frozen=True)
class EnsembleOptions:
    """The ``[method]`` options of ``--method ensemble`` (flat keys; see :meth:`from_mapping`).

    Attributes
    ----------
    batch : int
        Queries per iteration q (``--batch``).
    acquisition : str
        One of :data:`sbo.search.acquisition.ACQUISITIONS` (default ``"thompson"``).
    kappa : float
        LCB exploration weight (``acquisition = "lcb"``).
    starts, steps : int
        Multi-start search: start points and projected-Adam steps.
    search_lr : float
        Adam step of the search as a fraction of the trust region's length.
    separation : float
        Minimum distance of a batch point to the others and to the evaluated points, as a
        fraction of the trust region's length (max-norm, unit coordinates).
    global_every : int
        Every ``global_every``-th iteration (b % k == k - 1) searches the whole box instead of
        the trust region (0: never).
    initial_rule : str
        ``"fixed"``: the initial design is ``n_initial`` Sobol points. ``"adaptive"``: it
        starts with them and grows by ``initial_chunk`` points of the same Sobol sequence while
        the ensemble's out-of-bag error (:meth:`sbo.models.ensemble.Ensemble.oob_error`) on the
        design still falls by more than ``initial_tol`` (relative) per chunk, up to
        ``initial_max`` points. The extra points count against the query budget.
    initial_chunk, initial_max : int
        Growth step and largest design of the adaptive rule (0: d + 1 and 8 (d + 1)).
    initial_tol : float
        Smallest relative fall of the out-of-bag error per chunk that grows the design again.
    ensemble : EnsembleConfig
        The model (keys ``members``, ``width``, ``n_layers``, ``epochs``, ``lr``,
        ``weight_decay``, ``bootstrap``, ``threads``).
    trust_region : TrustRegionConfig
        The trust region (keys ``tr_enabled``, ``tr_length_init``, ...).
    """

    batch: int = 1
    acquisition: str = "thompson"
    kappa: float = 1.0
    starts: int = 64
    steps: int = 100
    search_lr: float = 0.05
    separation: float = 0.05
    global_every: int = 0
    initial_rule: str = "fixed"
    initial_chunk: int = 0
    initial_max: int = 0
    initial_tol: float = 0.1
    ensemble: EnsembleConfig = field(default_factory=EnsembleConfig)
    trust_region: TrustRegionConfig = field(default_factory=TrustRegionConfig)

    def __post_init__(self) -> None:
        if not (1 <= self.batch <= 256):
            raise ConfigError(f"--batch / method.batch must be in 1..256, got {self.batch}")
        if self.acquisition not in ACQUISITIONS:
            raise ConfigError(
                f"method.acquisition must be one of {ACQUISITIONS}, got {self.acquisition!r}"
            )
        if not (0 <= self.kappa < math.inf):
            raise ConfigError(f"method.kappa must be finite and >= 0, got {self.kappa}")
        if self.starts < 1 or self.steps < 0:
            raise ConfigError(
                f"method.starts must be >= 1 and steps >= 0, got {self.starts}, {self.steps}"
            )
        if not (0 < self.search_lr <= 1):
            raise ConfigError(f"method.search_lr must be in (0, 1], got {self.search_lr}")
        if self.global_every < 0:
            raise ConfigError(f"method.global_every must be >= 0, got {self.global_every}")
        if self.initial_rule not in INITIAL_RULES:
            raise ConfigError(
                f"method.initial_rule must be one of {INITIAL_RULES}, got {self.initial_rule!r}"
            )
        if self.initial_chunk < 0 or self.initial_max < 0:
            raise ConfigError(
                "method.initial_chunk and method.initial_max must be >= 0 (0: the default), "
                f"got {self.initial_chunk}, {self.initial_max}"
            )
        if not (0 <= self.initial_tol < 1):
            raise ConfigError(f"method.initial_tol must be in [0, 1), got {self.initial_tol}")
        if not (0 <= self.separation < 1):
            raise ConfigError(f"method.separation must be in [0, 1), got {self.separation}")

    @classmethod
    def from_mapping(cls, options: Mapping[str, Any] | None) -> EnsembleOptions:
        """From the flat ``[method]`` table (ConfigError names an unknown or bad key)."""
        ens_names = {f.name for f in dataclasses.fields(EnsembleConfig)}
        tr_names = {f"tr_{f.name}" for f in dataclasses.fields(TrustRegionConfig)}
        own_names = {f.name for f in dataclasses.fields(cls)} - {"ensemble", "trust_region"}
        opts = dict(options or {})
        unknown = sorted(set(opts) - ens_names - tr_names - own_names)
        if unknown:
            known = sorted(own_names | ens_names | tr_names)
            raise ConfigError(
                f"unknown option(s) {', '.join('method.' + k for k in unknown)} of method "
                f"'ensemble'; known: {', '.join(known)}"
            )
        ens = from_dict(EnsembleConfig, {k: v for k, v in opts.items() if k in ens_names}, "method")
        tr_d = {k[3:]: v for k, v in opts.items() if k in tr_names}
        tr = from_dict(TrustRegionConfig, tr_d, "method")
        own = from_dict(cls, {k: v for k, v in opts.items() if k in own_names}, "method")
        return dataclasses.replace(own, ensemble=ens, trust_region=tr)

    def to_dict(self) -> dict[str, Any]:
        """The flat ``[method]`` form (every key, defaults included)."""
        own = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        own.pop("ensemble"), own.pop("trust_region")
        tr = {f"tr_{k}": v for k, v in self.trust_region.to_dict().items()}
        return {**own, **self.ensemble.to_dict(), **tr}
