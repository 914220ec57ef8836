"""Simulation-based optimisation with neural-network surrogates (Ruff et al., Algorithm 1).

Importing :mod:`sbo` is cheap and has no side effects: the public names below are resolved lazily
from their modules on first use, so ``import sbo`` neither imports torch nor sets any global state.
"""

from __future__ import annotations

from sbo._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "STATUSES": "sbo.problem",
    "Outcome": "sbo.problem",
    "Problem": "sbo.problem",
    "Objective": "sbo.objective",
    "Surrogate": "sbo.surrogate",
    "InputSearch": "sbo.search",
    "Store": "sbo.store",
    "EvaluationRecord": "sbo.store",
    "Evaluator": "sbo.evaluator",
    "make_evaluator": "sbo.evaluator",
    "Loop": "sbo.loop",
    "LoopConfig": "sbo.config",
    "Result": "sbo.result",
    "LandingProblem": "sbo.landing",
    "CallableProblem": "sbo.plugins",
    "CommandProblem": "sbo.plugins",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
