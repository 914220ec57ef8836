"""Every optimiser of the product behind one ask/tell interface: ``--method NAME``.

The interface (:class:`Method`) is the loop's: ``ask()`` returns the evaluations to run next
(:class:`~sbo.evaluators.Task`, empty once stopped), ``tell(task, outcome)`` stores one result,
``run()`` drives ask/evaluate/tell to the end and ``result()`` is the
:class:`~sbo.result.Result` (``results.json``, which names the method and its settings in
``"method"``). :class:`sbo.Loop` implements it for the surrogate method;
:class:`~sbo.methods.driver.BaselineMethod` implements it for every baseline by driving a
unit-cube ask/tell :class:`~sbo.methods.baselines.Baseline` through the same loop machinery (initial
design, store, evaluator, stopping, history, resume).

=======================  =====================================================================
method                   what
=======================  =====================================================================
``surrogate``            the product's loop: MLP surrogate + gradient search, failure policy
                         ``[loop] failure_policy`` (default: feasibility classifier)
``ensemble``             K-member MLP ensemble, Thompson sampling (or LCB) on the objective,
                         TuRBO trust region, ``--batch q`` queries per iteration
                         (:mod:`sbo.methods.ensemble`, docs/ensemble.md)
``sobol``                quasi-random search continuing the initial design's Sobol sequence
``botorch``              GP on log loss + LogEI, failures get the worst loss (the old baseline)
``botorch-exclude``      the same GP with failures left out (the old ``--gp-failure-policy``)
``botorch-constrained``  GP on log loss of successful points, LogEI x p(ok | x) (classifier)
``botorch-composite``    multi-output GP on the outputs, known objective by MC, x p(ok | x)
``cmaes``                CMA-ES, sigma0 0.05, failures ranked last (the old baseline)
``cmaes-resample``       CMA-ES, failed candidates resampled, sigma0 from a measured sweep
``hebo``                 HEBO (optional extra ``hebo``), failures get the worst loss
``hebo-constrained``     HEBO on the successful points, its candidates screened by p(ok | x)
=======================  =====================================================================

A baseline's options come from the ``[method]`` table of the config (e.g. ``sigma0 = 0.1``);
its seed is derived from the run's seed (:func:`baseline_seed`). The ensemble's options come from
the same table (``batch = 4``, ``kappa = 1.0``, ...; :class:`~sbo.methods.ensemble.EnsembleOptions`;
``--batch`` sets ``batch``) and its queries have their own keys (:func:`sbo.store.keys.ensemble_key`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol

from sbo.config import LoopConfig
from sbo.methods.proposal import derive_seed
from sbo.objective import Objective

__all__ = ["METHODS", "Method", "baseline_seed", "make_baseline_for", "make_method"]


class Method(Protocol):
    """The ask/tell interface every method implements (see module docstring)."""

    method: str

    def ask(self) -> list: ...

    def tell(self, task: Any, outcome: Any) -> Any: ...

    def run(self) -> Any: ...

    def result(self) -> Any: ...

    def method_info(self) -> dict[str, Any]: ...


def _cls(name: str) -> Callable[..., Any]:
    import sbo.methods.baselines as b

    return {
        "sobol": b.SobolSearch,
        "botorch": b.BoTorchGP,
        "botorch-exclude": b.BoTorchGP,
        "botorch-constrained": b.BoTorchConstrained,
        "botorch-composite": b.BoTorchComposite,
        "cmaes": b.CMAESSearch,
        "cmaes-resample": b.CMAESResample,
        "hebo": b.HEBOSearch,
        "hebo-constrained": b.HEBOConstrained,
    }[name]


#: Method names and one line on each (``--method``).
METHODS: dict[str, str] = {
    "surrogate": "MLP surrogate + gradient search (the product's loop)",
    "ensemble": "MLP ensemble + Thompson/LCB + trust region, --batch q queries per iteration",
    "sobol": "quasi-random search (continues the initial Sobol sequence)",
    "botorch": "BoTorch GP + LogEI, failures get the worst loss",
    "botorch-exclude": "BoTorch GP + LogEI, failures left out",
    "botorch-constrained": "BoTorch GP + LogEI x p(ok|x), failures out of the GP",
    "botorch-composite": "BoTorch multi-output GP on the outputs, MC objective, x p(ok|x)",
    "cmaes": "CMA-ES, sigma0 0.05, failures ranked last",
    "cmaes-resample": "CMA-ES, failed candidates resampled",
    "hebo": "HEBO (optional extra), failures get the worst loss",
    "hebo-constrained": "HEBO on the successful points, candidates screened by p(ok|x)",
}

#: The seed purpose of each baseline (the old baselines keep the benchmark's, so that their
#: numbers reproduce).
_SEED_PURPOSE = {"botorch-exclude": "baseline/botorch", "hebo-constrained": "baseline/hebo"}


def baseline_seed(name: str, config: LoopConfig) -> dict[str, Any]:
    """Seed options of baseline ``name`` for a run with ``config`` (seed, initial design)."""
    if name == "sobol":  # continue the loop's own initial-design sequence
        return {"seed": derive_seed(config.seed, -1, "initial"), "skip": config.n_initial}
    return {"seed": derive_seed(config.seed, -1, _SEED_PURPOSE.get(name, f"baseline/{name}"))}


def make_baseline_for(
    name: str,
    d: int,
    config: LoopConfig,
    objective: Objective,
    options: Mapping[str, Any] | None = None,
) -> Any:
    """The baseline of method ``name`` for a run (ValueError: unknown name or bad option).

    For ``"ensemble"`` (not a baseline) the validated
    :class:`~sbo.methods.ensemble.EnsembleOptions`, so that a caller checking a method's options
    before a run (:mod:`sbo.optimize`) needs no special case.
    """
    if name == "ensemble":
        return _ensemble_options(options, config)
    if name not in METHODS or name == "surrogate":
        raise ValueError(f"unknown baseline method {name!r}; known: {sorted(METHODS)}")
    kw: dict[str, Any] = dict(baseline_seed(name, config))
    if name == "botorch-exclude":
        kw["failure_policy"] = "exclude"
    if name == "botorch-composite":
        kw["objective"] = objective
    kw.update(options or {})
    if name.startswith("hebo"):
        from sbo.methods.baselines.hebo_search import hebo_available

        if not hebo_available():
            raise ValueError(
                f"method {name!r} needs the HEBO package (see docs/benchmarks.md, 'HEBO')"
            )
    seed = kw.pop("seed")
    try:
        base = _cls(name)(d, seed, **kw)
    except TypeError as exc:
        raise ValueError(f"method {name!r}: {exc}") from None
    base.name = name  # the store key prefix: baseline/<method>/
    return base


def _ensemble_options(options: Mapping[str, Any] | None, config: LoopConfig) -> Any:
    from sbo.methods.ensemble import EnsembleOptions

    if config.failure_policy == "penalty":
        raise ValueError("method 'ensemble' takes failure_policy classifier or exclude")
    return EnsembleOptions.from_mapping(options)


def make_method(
    name: str,
    problem: Any,
    objective: Objective | None = None,
    config: LoopConfig | None = None,
    *,
    options: Mapping[str, Any] | None = None,
    **kwargs: Any,
) -> Method:
    """The :class:`Method` called ``name`` on ``problem`` (kwargs: store, evaluator, progress).

    Raises
    ------
    ValueError
        Unknown method, an option the method does not take, or options for ``surrogate``
        (configured by the ``[loop]``/``[search]``/... sections instead).
    """
    from sbo.methods.loop import Loop

    config = config or LoopConfig()
    if name == "surrogate":
        if options:
            raise ValueError(
                "method 'surrogate' takes no [method] options; use [loop], [search], ..."
            )
        return Loop(problem, objective, config, **kwargs)
    if name == "ensemble":
        from sbo.methods.ensemble import EnsembleMethod

        opts = _ensemble_options(options, config)
        return EnsembleMethod(problem, objective, config, options=opts, **kwargs)
    from sbo.methods.driver import BaselineMethod

    if objective is None:
        objective = problem.default_objective()
    base = make_baseline_for(name, len(problem.input_names), config, objective, options)
    return BaselineMethod(problem, objective, config, baseline=base, **kwargs)
