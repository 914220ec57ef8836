"""The baseline interface: an ask/tell optimiser continuing from the loop's initial data.

Every baseline is an ask/tell optimiser in the **unit cube** ``u = (x - lo) / (hi - lo)``:

* :meth:`Baseline.start` receives the initial data the surrogate loop trained on (the nominal
  and the Sobol initial design: ``U`` (N, d) in [0, 1], ``losses`` (N,), ``inf`` where the
  simulation failed);
* :meth:`Baseline.ask` returns the next point ``u`` (d,) inside [0, 1]^d (asking again before
  telling returns the same point);
* :meth:`Baseline.tell` gives back its loss.

Both also take the simulated **outputs** (``outputs``: (N, n) and (n,), NaN where the simulation
failed) for the methods that model them (the composite GP); the others ignore them.

:class:`sbo.methods.driver.BaselineMethod` drives one through the loop's machinery (``--method``,
:func:`sbo.methods.make_method`): one point per iteration, stored with source ``"baseline"`` and key
``"baseline/<method>/%06d"`` (:func:`sbo.store.keys.baseline_key`), resumed by replaying.

Failed evaluations reach the baselines as ``loss = inf``; each baseline documents how it treats
them (the GP excludes them or gives them the worst observed loss, following the loop's
``failure_policy``; CMA-ES must rank every candidate and gives them the worst observed loss).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Iterable, Sequence
from typing import ClassVar

import numpy as np

from sbo.objective import Objective
from sbo.store.keys import is_initial_data
from sbo.store.records import EvaluationRecord

__all__ = [
    "Baseline",
    "initial_records",
    "record_loss",
    "record_outputs",
    "to_physical",
    "to_unit",
]


def to_unit(x: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Physical inputs (..., d) -> unit cube, for the box ``bounds`` (d, 2)."""
    b = np.asarray(bounds, dtype=float)
    return (np.asarray(x, dtype=float) - b[:, 0]) / (b[:, 1] - b[:, 0])


def to_physical(u: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """Unit-cube inputs (..., d) -> physical units, for the box ``bounds`` (d, 2)."""
    b = np.asarray(bounds, dtype=float)
    return b[:, 0] + np.asarray(u, dtype=float) * (b[:, 1] - b[:, 0])


def record_loss(record: EvaluationRecord, objective: Objective) -> float:
    """Loss of a record's outputs, exactly as :meth:`sbo.Loop.loss` (``inf`` when it failed)."""
    return float(objective(np.asarray(record.outputs))) if record.ok else math.inf


def record_outputs(record: EvaluationRecord, n: int) -> np.ndarray:
    """A record's outputs, shape (n,); NaN when it failed."""
    if not record.ok or record.outputs is None:
        return np.full(n, np.nan)
    return np.asarray(record.outputs, dtype=float)


def initial_records(records: Iterable[EvaluationRecord]) -> list[EvaluationRecord]:
    """The loop's initial data among ``records``: ``nominal`` and ``initial/*``, ordered by key."""
    out = [r for r in records if is_initial_data(r.key)]
    return sorted(out, key=lambda r: r.key)


class Baseline(abc.ABC):
    """Ask/tell optimiser in the unit cube, continuing from initial data (see module docstring).

    Parameters
    ----------
    d : int
        Number of inputs.
    seed : int
        Seed of every random choice; the same seed and the same data give the same proposals.
    """

    #: Method name used in store keys and tables.
    name: ClassVar[str] = "baseline"

    def __init__(self, d: int, seed: int) -> None:
        if d < 1:
            raise ValueError(f"{type(self).__name__}: d must be >= 1, got {d}")
        self.d = int(d)
        self.seed = int(seed)
        self.U = np.empty((0, self.d))
        self.losses = np.empty(0)
        self.Y: np.ndarray | None = None  # outputs (N, n), NaN where failed; None: not given
        self.n_initial = 0
        self._pending: np.ndarray | None = None
        self._started = False

    # ------------------------------------------------------------------ public API
    def start(
        self, U: np.ndarray, losses: Sequence[float], outputs: np.ndarray | None = None
    ) -> None:
        """Give the initial data: ``U`` (N, d) in the unit cube, ``losses`` (N,) (inf: failed),
        optionally the ``outputs`` (N, n) (NaN rows where failed)."""
        U = np.asarray(U, dtype=float).reshape(-1, self.d)
        if outputs is not None:
            outputs = np.asarray(outputs, dtype=float).reshape(len(U), -1)
        self.Y = None if outputs is None else outputs.copy()
        losses = np.asarray(losses, dtype=float).reshape(-1)
        if len(U) != len(losses):
            raise ValueError(f"start: {len(U)} inputs but {len(losses)} losses")
        if np.any(np.isnan(losses)):
            raise ValueError("start: losses must not be NaN (use inf for failed evaluations)")
        self.U, self.losses, self.n_initial = U.copy(), losses.copy(), len(U)
        self._started = True
        self._start()

    def ask(self) -> np.ndarray:
        """The next point to evaluate, shape (d,), inside [0, 1]^d."""
        if not self._started:
            raise RuntimeError(f"{type(self).__name__}.ask() before start()")
        if self._pending is None:
            u = np.asarray(self._propose(), dtype=float).reshape(self.d)
            self._pending = np.clip(u, 0.0, 1.0)
        return self._pending.copy()

    def tell(self, u: np.ndarray, loss: float, outputs: Sequence[float] | None = None) -> None:
        """Report the loss (inf when the simulation failed) of the point last asked, and its
        outputs if :meth:`start` had them (None or NaN: failed)."""
        u = np.asarray(u, dtype=float).reshape(self.d)
        if self._pending is None or not np.array_equal(u, self._pending):
            raise ValueError(f"{type(self).__name__}.tell() of a point that was not asked")
        loss = float(loss)
        if math.isnan(loss):
            raise ValueError("tell: loss must not be NaN (use inf for a failed evaluation)")
        self.U = np.vstack([self.U, u[None]])
        self.losses = np.append(self.losses, loss)
        if self.Y is not None:
            y = np.full(self.Y.shape[1], np.nan) if outputs is None else outputs
            self.Y = np.vstack([self.Y, np.asarray(y, dtype=float).reshape(1, -1)])
        self._pending = None
        self._tell(u, loss)

    def settings(self) -> dict:
        """The options this instance runs with, JSON-serialisable (``results.json``)."""
        return {"seed": self.seed}

    @property
    def iteration(self) -> int:
        """Points told since :meth:`start`."""
        return len(self.losses) - self.n_initial

    def worst_loss(self) -> float:
        """Largest finite loss seen so far (1.0 if there is none): the stand-in for failures."""
        finite = self.losses[np.isfinite(self.losses)]
        return float(finite.max()) if len(finite) else 1.0

    # ------------------------------------------------------------------ hooks
    def _start(self) -> None:  # noqa: B027 - optional hook
        """Called after :meth:`start` stored the initial data."""

    @abc.abstractmethod
    def _propose(self) -> np.ndarray:
        """The next point (d,) given ``self.U`` and ``self.losses``."""

    def _tell(self, u: np.ndarray, loss: float) -> None:  # noqa: B027 - optional hook
        """Called after :meth:`tell` appended the point."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(d={self.d}, seed={self.seed})"
