"""What the engine's command lines share: evaluator options, ``--seed``, and opening the store.

``python -m sbo.optimize`` and ``python -m sbo.montecarlo`` both run simulations in parallel
(``--workers N``, ``--dask ADDRESS``; :class:`EvaluatorOptions` is their one check), take a
``--seed`` (checked by :func:`sbo.config.check_seed`) and write a SQLite store that they open,
or refuse to open, in the same way (:func:`sbo.store.opening.open_store`, re-exported here;
the robust run's member store goes through it too). Every refusal is a
:class:`~sbo.config.ConfigError` with a one-line message; the command prints it and exits 2
(:func:`cli_common.fail`).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass

from cli_common import error_line, integer
from sbo.config import ConfigError
from sbo.evaluators import Evaluator, EvaluatorError, make_evaluator
from sbo.store.opening import open_store

__all__ = ["EvaluatorOptions", "add_evaluator_options", "add_seed_option", "open_store"]


@dataclass(frozen=True)
class EvaluatorOptions:
    """How the simulations of a run are evaluated (``--workers``, ``--dask``, ``--timeout``).

    Attributes
    ----------
    workers : int
        Parallel simulations (>= 1).
    dask : str or None
        ``None``: local processes; ``"local"``: a private Dask ``LocalCluster``; else the address
        of a Dask scheduler (not empty).
    timeout_s : float or None
        Per-simulation wall-clock limit, s (> 0, finite); ``None``: no limit.

    Raises
    ------
    ConfigError
        A value out of range, naming its flag.
    """

    workers: int = 1
    dask: str | None = None
    timeout_s: float | None = None

    def __post_init__(self) -> None:
        w = self.workers
        if isinstance(w, bool) or not isinstance(w, int):
            raise ConfigError(f"--workers must be an integer, got {w!r}")
        if w < 1:
            raise ConfigError(f"--workers must be >= 1, got {w}")
        if self.dask is not None and (not isinstance(self.dask, str) or not self.dask.strip()):
            raise ConfigError(f"--dask must be 'local' or a scheduler address, got {self.dask!r}")
        t = self.timeout_s
        if t is not None and (isinstance(t, bool) or not (math.isfinite(t) and t > 0)):
            raise ConfigError(f"--timeout must be a finite number of seconds > 0, got {t!r}")

    def open(self) -> Evaluator:
        """The evaluator (:func:`sbo.evaluators.make_evaluator`); close it after the run.

        Raises
        ------
        ConfigError
            The evaluator cannot start (e.g. an unreachable Dask scheduler).
        """
        try:
            return make_evaluator(self.workers, self.dask, self.timeout_s)
        except EvaluatorError as exc:
            raise ConfigError(error_line(exc)) from None


def add_evaluator_options(parser: argparse.ArgumentParser, workers: int | None) -> None:
    """Add ``--workers N`` and ``--dask ADDRESS`` (ranges checked by :class:`EvaluatorOptions`).

    ``workers`` is the flag's default (``None``: not given, so a config file may set it).
    """
    parser.add_argument(
        "--workers",
        type=integer,
        default=workers,
        metavar="N",
        help="parallel simulations (default 1)",
    )
    parser.add_argument(
        "--dask", metavar="ADDRESS", help="Dask scheduler address, or 'local' for a LocalCluster"
    )


def add_seed_option(parser: argparse.ArgumentParser, default: int | None, help: str) -> None:
    """Add ``--seed N`` (an integer; :func:`sbo.config.check_seed` checks its range)."""
    parser.add_argument("--seed", type=integer, default=default, metavar="N", help=help)
