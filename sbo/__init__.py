"""Simulation-based optimisation with neural-network surrogates (Ruff et al., Algorithm 1).

Importing :mod:`sbo` is cheap and has no side effects: the public names below are resolved lazily
from their modules on first use, so ``import sbo`` neither imports torch nor sets any global state.
"""

from __future__ import annotations

import importlib
from typing import Any

#: public name -> module defining it. Resolved on first attribute access (PEP 562) purely for
#: import cost: the surrogate, search and loop modules import torch, which ``import sbo`` (and
#: every worker process, CLI ``--help``, ...) should not pay for. There are no import cycles to
#: hide here: every module below imports only modules beneath it, never :mod:`sbo` itself.
_EXPORTS: dict[str, str] = {
    "CORE_STATUSES": "sbo.problems.protocol",
    "STATUSES": "sbo.problems.protocol",
    "Outcome": "sbo.problems.protocol",
    "Problem": "sbo.problems.protocol",
    "Objective": "sbo.objective",
    "Surrogate": "sbo.models.surrogate",
    "InputSearch": "sbo.search.input_search",
    "Store": "sbo.store.store",
    "EvaluationRecord": "sbo.store.records",
    "Evaluator": "sbo.evaluators",
    "make_evaluator": "sbo.evaluators",
    "Loop": "sbo.methods.surrogate",
    "LoopConfig": "sbo.config",
    "Result": "sbo.result",
    "CallableProblem": "sbo.problems.callable",
    "CommandProblem": "sbo.problems.command",
    "load_problem": "sbo.problems",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'sbo' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
