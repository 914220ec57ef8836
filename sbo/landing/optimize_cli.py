"""Command line of ``python -m sbo.optimize``: parse flags and the TOML config into a run plan.

Precedence: built-in defaults < ``--config`` TOML < flags. Every invalid flag, key or value is a
:class:`~sbo.config.ConfigError` that :func:`sbo.optimize.main` turns into exit code 2 with a
one-line message. TOML layout (every section and key optional; unknown keys are errors)::

    [run]        problem, method, seed, out, store, run_id, workers, dask, timeout_s, aero, quiet,
                 lanes
    [method]     options of a baseline method (e.g. sigma0 = 0.1; see :mod:`sbo.methods`) or of
                 the ensemble method (batch = 4, kappa = 1.0, ...; ``--batch`` sets batch)
    [loop]       n_initial, max_iterations, retune_every, failure_policy
    [hyper]      n_layers, width, lr, batch_size, weight_decay   (used when tuning.n_trials = 0)
    [train]      max_epochs, patience, val_fraction, threads
    [tuning]     n_trials, layers, width, lr, batch_sizes, weight_decay
    [search]     starts, steps, lr, momentum, clamp, duplicate_tol, threads
    [stop]       tolerances = {output = tol, ...}, patience, min_improvement, repeat_tol
    [objective]  targets = {...}, scales = {...}, weights = {...}, alpha
    [problem]    for run.problem = "module:function" or "cmd:<command>": inputs, outputs, nominal,
                 ... (passed to :func:`sbo.problems.load_problem`)
    [robust]     n, seed, statistic, beta, k, failure_loss, surrogate, turbulence, dispersions
                 (a file name or a table), requirements, estimator, verify_candidates,
                 verify_min_flights, verify_cap, verify_batch, verify_confidence; landing
                 problem only (:class:`sbo.landing.robust_config.RobustConfig`)
    [schedule]   variables, weight_lb, headwind_kt (node lists), verify_flights: a per-day
                 i-load schedule design (``--schedule``; :mod:`sbo.landing.schedule_design`)

``--robust N`` (or a ``[robust]`` table) scores every query over N dispersed flights
(docs/robust.md); ``--robust N`` overrides ``robust.n``. A robust run's initial design defaults
to :data:`sbo.landing.robust_config.ROBUST_N_INITIAL` (100) points instead of 400, as each costs
N flights. ``--requirements default|FILE`` (``robust.requirements``) makes it chance-constrained
(docs/robust.md, "Chance-constrained design"): one margin per requirement, a constrained search,
then ``--verify-candidates`` leading designs flown on fresh draws until decided
(``--verify-min-flights``, ``--verify-cap``); these flags need ``--robust`` / ``[robust]``.

A flag and its config key are checked once, by the dataclass that holds the value (a flag is
read as an integer, its range is the dataclass's): :class:`RunSettings` (``--workers`` and
``--dask`` through :class:`sbo.cli.EvaluatorOptions`, ``--seed`` by
:func:`sbo.config.check_seed`, ``--timeout``), :class:`~sbo.config.LoopConfig` (``--initial``,
``--iterations``), :class:`~sbo.config.SearchConfig` (``--starts``, ``--steps``),
:class:`~sbo.config.TuningConfig` (``--trials``), :class:`RobustConfig` (``--robust``) and the
ensemble's options (``--batch``).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cli_common import OneLineParser, integer
from sbo.cli import EvaluatorOptions, add_evaluator_options, add_seed_option
from sbo.config import (
    ConfigError,
    HyperParams,
    LoopConfig,
    SearchConfig,
    StopConfig,
    TrainConfig,
    TuningConfig,
    check_seed,
    from_dict,
)
from sbo.landing.robust_config import ROBUST_N_INITIAL, RobustConfig
from sbo.methods import method_help

__all__ = ["RunPlan", "build_parser", "parse"]

_SECTIONS = (
    "run",
    "problem",
    "loop",
    "hyper",
    "train",
    "tuning",
    "search",
    "stop",
    "objective",
    "robust",
    "method",
    "schedule",
)


MAX_LANES = 64  #: most proposals computed at once (``--async``): one process each


@dataclass(frozen=True)
class RunSettings:
    """The ``[run]`` section: what to optimise, where to store it, how to evaluate."""

    problem: str = "landing"
    method: str = "surrogate"
    seed: int = 0
    out: str = "runs/sbo"
    store: str = ""
    run_id: str = "default"
    workers: int = 1
    dask: str = ""
    timeout_s: float = 0.0
    aero: str = ""
    quiet: bool = False
    lanes: int = 1  #: proposals computed at once after the design (``--async N``; 1: one)

    def __post_init__(self) -> None:
        if not self.problem:
            raise ConfigError("run.problem must not be empty")
        if not 1 <= self.lanes <= MAX_LANES:
            raise ConfigError(f"--async must be an integer in [1, {MAX_LANES}], got {self.lanes}")
        if not (math.isfinite(self.timeout_s) and self.timeout_s >= 0):
            raise ConfigError(
                f"--timeout must be a finite number >= 0 s (0: none), got {self.timeout_s}"
            )
        self.evaluator_options()  # --workers, --dask
        check_seed(self.seed, "--seed")

    def evaluator_options(self) -> EvaluatorOptions:
        """``workers``, ``dask`` and ``timeout_s`` (``""`` and 0: none) as checked options."""
        return EvaluatorOptions(self.workers, self.dask or None, self.timeout_s or None)


@dataclass(frozen=True)
class ObjectiveSettings:
    """The ``[objective]`` section; missing entries come from the problem's default objective."""

    targets: dict[str, float] = field(default_factory=dict)
    scales: dict[str, float] = field(default_factory=dict)
    weights: dict[str, float] = field(default_factory=dict)
    alpha: float | None = None


@dataclass(frozen=True)
class RunPlan:
    """Everything ``python -m sbo.optimize`` needs."""

    run: RunSettings
    loop: LoopConfig
    objective: ObjectiveSettings
    resume: bool = False
    overwrite: bool = False
    problem_config: dict[str, Any] = field(default_factory=dict)
    robust: RobustConfig | None = None
    method_options: dict[str, Any] = field(default_factory=dict)
    #: a schedule design (:class:`sbo.landing.schedule_design.ScheduleDesign`), else None
    schedule: Any = None

    @property
    def out_dir(self) -> Path:
        return Path(self.run.out)

    @property
    def store_path(self) -> Path:
        return Path(self.run.store) if self.run.store else self.out_dir / "store.sqlite"


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser (argparse errors: one line, exit 2)."""
    p = OneLineParser(
        prog="python -m sbo.optimize",
        description="Surrogate-based optimisation of a black-box simulation (default: the landing "
        "problem, i-loads -> ALIP -> digital twin). Writes store.sqlite, results.json, report.md "
        "and plots into --out.",
    )
    a = p.add_argument
    a("--config", metavar="TOML", help="TOML config file (sections: " + ", ".join(_SECTIONS) + ")")
    a(
        "--problem",
        help="landing | an analytic problem (landing-like, quadratic, branin, "
        "rosenbrock, ...) | module:function (a Python callable; [problem] in the config gives "
        "inputs/outputs) | cmd:COMMAND (external program exchanging JSON)",
    )
    a(
        "--method",
        metavar="NAME",
        help=method_help() + "; docs/benchmarks.md, docs/ensemble.md",
    )
    a(
        "--batch",
        type=integer,
        metavar="Q",
        help="--method ensemble: queries per iteration, evaluated in parallel (default 1; "
        "sets [method] batch; --iterations counts iterations of Q queries)",
    )
    a("--initial", type=integer, metavar="N", help="initial Sobol design size (default 400)")
    a("--iterations", type=integer, metavar="N", help="max surrogate iterations (default 30)")
    a("--starts", type=integer, metavar="N", help="search start vectors (default 100)")
    a("--steps", type=integer, metavar="N", help="search SGD steps (default 500)")
    a("--trials", type=integer, metavar="N", help="Optuna trials (default 16; 0 = no tuning)")
    add_evaluator_options(p, workers=None)
    a("--async", dest="lanes", type=integer, metavar="N", help="N proposals at once after the "
      "design, query i from the queries <= i - N (surrogate, ensemble; default 1; docs/sbo.md)")  # fmt: skip
    a("--timeout", type=float, metavar="S", help="per-simulation timeout, s (default none)")
    a("--store", metavar="FILE", help="SQLite store (default OUT/store.sqlite)")
    a("--run-id", metavar="ID", help="run id inside the store (default 'default')")
    a("--resume", action="store_true", help="continue the run in the store")
    a("--overwrite", action="store_true", help="delete an existing store for this run first")
    a(
        "--aero",
        metavar="K=V,...",
        help="twin aero scales, e.g. drag=1.11,lift=0.99,pitch_moment=1.13",
    )
    a(
        "--robust",
        type=integer,
        metavar="N",
        help="robust design: score every query over N dispersed flights (CVaR 90 %% of the "
        "per-flight landing loss by default; [robust] in the config sets the rest; the "
        "initial design defaults to 100 points)",
    )
    a(
        "--requirements",
        metavar="FILE|default",
        help="chance-constrained robust design: every query gets one margin per landing "
        "requirement and the search keeps them >= 0 (needs --robust; docs/robust.md)",
    )
    a(
        "--estimator",
        metavar="NAME",
        help="chance-constraint estimator of --requirements: normal (default) or beta",
    )
    a(
        "--verify-candidates",
        type=integer,
        metavar="K",
        help="--requirements: leading designs flown on fresh draws after the search (default 3)",
    )
    a(
        "--verify-min-flights",
        type=integer,
        metavar="N",
        help="--requirements: first look of each verification Monte Carlo (default 3000)",
    )
    a(
        "--verify-cap",
        type=integer,
        metavar="N",
        help="--requirements: most flights of each verification Monte Carlo (default 12000)",
    )
    a(
        "--schedule",
        metavar="VARS",
        help="design a per-day i-load schedule over VARS (weight_lb,headwind_kt): one robust "
        "design per node (needs --robust; [schedule] sets the nodes; docs/robust.md)",
    )
    a(
        "--verify-schedule",
        type=integer,
        metavar="N",
        help="--schedule: fly the schedule through at most N Monte Carlo flights until decided "
        "(default 1000 with --requirements, else 0: none)",
    )
    add_seed_option(p, default=None, help="root seed, 0 .. 2**31 - 1 (default 0)")
    a("--out", metavar="DIR", help="output directory (default runs/sbo)")
    a("--quiet", action="store_true", help="no progress bars")
    return p


def _load_toml(path: str) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {path} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {path} is not valid TOML: {exc}") from None
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ConfigError(
            f"unknown config section(s) {unknown} in {path}; known: {list(_SECTIONS)}"
        )
    for name, value in data.items():
        if not isinstance(value, Mapping):
            raise ConfigError(f"config [{name}] must be a table")
    return data


def _merge(base: Mapping[str, Any], **over: Any) -> dict[str, Any]:
    out = dict(base)
    out.update({k: v for k, v in over.items() if v is not None})
    return out


def parse(argv: Sequence[str] | None = None) -> RunPlan:
    """Parse flags (and the config they name) into a :class:`RunPlan`.

    Raises
    ------
    SystemExit(2)
        Bad flag syntax (argparse).
    ConfigError
        Bad config key or value.
    """
    args = build_parser().parse_args(argv)
    data = _load_toml(args.config) if args.config else {}
    run = from_dict(
        RunSettings,
        _merge(
            data.get("run", {}),
            problem=args.problem,
            method=args.method,
            seed=args.seed,
            out=args.out,
            store=args.store,
            run_id=args.run_id,
            workers=args.workers,
            dask=args.dask,
            timeout_s=args.timeout,
            aero=args.aero,
            quiet=True if args.quiet else None,
            lanes=args.lanes,
        ),
        "run",
    )
    loop_table = dict(data.get("loop", {}))
    if "seed" in loop_table:
        raise ConfigError("put the seed in [run] (or pass --seed), not in [loop]")
    for section in ("hyper", "train", "stop", "search", "tuning"):
        if section in loop_table:
            raise ConfigError(f"[loop] must not contain {section!r}; use a [{section}] section")
    loop_d = _merge(
        loop_table, n_initial=args.initial, max_iterations=args.iterations, seed=run.seed
    )
    if "n_initial" not in loop_d and (args.robust is not None or "robust" in data):
        loop_d["n_initial"] = ROBUST_N_INITIAL  # N flights per query: a smaller design
    loop = from_dict(LoopConfig, loop_d, "loop")
    loop = dataclasses.replace(
        loop,
        hyper=from_dict(HyperParams, data.get("hyper", {}), "hyper"),
        train=from_dict(TrainConfig, data.get("train", {}), "train"),
        tuning=from_dict(
            TuningConfig, _merge(data.get("tuning", {}), n_trials=args.trials), "tuning"
        ),
        search=from_dict(
            SearchConfig,
            _merge(data.get("search", {}), starts=args.starts, steps=args.steps),
            "search",
        ),
        stop=from_dict(StopConfig, data.get("stop", {}), "stop"),
    )
    objective = from_dict(ObjectiveSettings, data.get("objective", {}), "objective")
    if args.resume and args.overwrite:
        raise ConfigError("--resume and --overwrite exclude each other")
    robust = _robust(data.get("robust"), args.robust, _chance_flags(args))
    method_options = dict(data.get("method", {}))
    if args.batch is not None:
        if run.method != "ensemble":
            raise ConfigError(f"--batch applies to --method ensemble, not {run.method!r}")
        method_options["batch"] = args.batch  # its range: the ensemble's options
    from sbo.landing.schedule_design import schedule_settings

    schedule = schedule_settings(
        data.get("schedule"), args.schedule, args.verify_schedule, robust, run.store
    )
    return RunPlan(
        run=run,
        loop=loop,
        objective=objective,
        resume=args.resume,
        overwrite=args.overwrite,
        problem_config=dict(data.get("problem", {})),
        robust=robust,
        method_options=method_options,
        schedule=schedule,
    )


#: Chance-constraint flags and the ``[robust]`` keys they set.
_CHANCE_FLAGS: dict[str, str] = {
    "requirements": "requirements",
    "estimator": "estimator",
    "verify_candidates": "verify_candidates",
    "verify_min_flights": "verify_min_flights",
    "verify_cap": "verify_cap",
}


def _chance_flags(args: argparse.Namespace) -> dict[str, Any]:
    """The chance-constraint flags given (``[robust]`` key -> value)."""
    return {
        key: getattr(args, f) for f, key in _CHANCE_FLAGS.items() if getattr(args, f) is not None
    }


def _robust(
    table: Mapping[str, Any] | None, n: int | None, chance: Mapping[str, Any] | None = None
) -> RobustConfig | None:
    """The robust settings of ``[robust]``, ``--robust N`` and the chance flags (None: not
    robust; a chance flag without them is a :class:`ConfigError` naming it)."""
    chance = dict(chance or {})
    if table is None and n is None:
        if chance:
            flag = "--" + next(iter(chance)).replace("_", "-")
            raise ConfigError(f"{flag}: applies only with --robust N (or a [robust] table)")
        return None
    return RobustConfig.from_mapping(_merge(table or {}, n=n, **chance))
