"""The specification side shared by the user problems: parsing the input/output space,
interpreting what a simulation returned, resolving ``"module:function"`` targets.

:class:`~sbo.problems.callable.CallableProblem` and :class:`~sbo.problems.command.CommandProblem`
both build on this module (never on each other).
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from sbo.problems.protocol import CORE_STATUSES, Outcome, is_status

__all__ = [
    "ProblemSpecError",
    "Space",
    "is_sequence",
    "resolve_target",
    "to_outcome",
]


class ProblemSpecError(ValueError):
    """The problem specification or its configuration is invalid (message says which part)."""


# --------------------------------------------------------------------------------------------
# configuration parsing
# --------------------------------------------------------------------------------------------


def _names(value: Any, what: str) -> tuple[str, ...]:
    if isinstance(value, str) or not isinstance(value, Sequence) or not value:
        raise ProblemSpecError(f"{what} must be a non-empty list of names, got {value!r}")
    names = tuple(value)
    for n in names:
        if not isinstance(n, str) or not n.strip():
            raise ProblemSpecError(f"{what} must be non-empty strings, got {n!r}")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ProblemSpecError(f"{what} has duplicate names: {', '.join(dup)}")
    return names


def _bound(name: str, pair: Any) -> tuple[float, float]:
    try:
        if isinstance(pair, (str, bytes, Mapping)) or any(isinstance(v, bool) for v in pair):
            raise TypeError
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise ProblemSpecError(
            f"bounds of input {name!r} must be [low, high] numbers, got {pair!r}"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ProblemSpecError(f"bounds of input {name!r} must be finite numbers, got {pair!r}")
    if not lo < hi:
        raise ProblemSpecError(f"bounds of input {name!r} need low < high, got [{lo}, {hi}]")
    return lo, hi


def _parse_space(inputs: Any, input_names: Any, bounds: Any) -> tuple[tuple[str, ...], np.ndarray]:
    """Accept ``inputs={name: [lo, hi]}``, or ``input_names`` + ``bounds`` (list or mapping)."""
    if inputs is not None:
        if input_names is not None or bounds is not None:
            raise ProblemSpecError("give either 'inputs' or 'input_names'/'bounds', not both")
        if not isinstance(inputs, Mapping) or not inputs:
            raise ProblemSpecError(
                f"'inputs' must map every input name to [low, high], got {inputs!r}"
            )
        names = _names(list(inputs), "input names")
        return names, np.array([_bound(n, inputs[n]) for n in names])
    if input_names is None or bounds is None:
        raise ProblemSpecError(
            "the problem needs its inputs: 'inputs = {name = [low, high], ...}' "
            "(or 'input_names' and 'bounds')"
        )
    names = _names(input_names, "input_names")
    if isinstance(bounds, Mapping):
        missing = [n for n in names if n not in bounds]
        extra = [k for k in bounds if k not in names]
        if missing or extra:
            raise ProblemSpecError(
                f"bounds do not match input_names (missing: {missing}, unknown: {extra})"
            )
        pairs = [bounds[n] for n in names]
    else:
        pairs = list(bounds) if is_sequence(bounds) else []
        if len(pairs) != len(names):
            raise ProblemSpecError(
                f"bounds must be {len(names)} [low, high] pairs (one per input), got {bounds!r}"
            )
    return names, np.array([_bound(n, p) for n, p in zip(names, pairs, strict=True)])


def is_sequence(v: Any) -> bool:
    """True for a list, tuple, array, ... but not a string or bytes."""
    return isinstance(v, (Sequence, np.ndarray)) and not isinstance(v, (str, bytes))


def _parse_nominal(nominal: Any, names: tuple[str, ...], bounds: np.ndarray) -> np.ndarray | None:
    if nominal is None:
        return None
    if isinstance(nominal, Mapping):
        unknown = [k for k in nominal if k not in names]
        if unknown:
            raise ProblemSpecError(f"nominal has unknown inputs: {unknown}")
        vec = [nominal.get(n, (lo + hi) / 2) for n, (lo, hi) in zip(names, bounds, strict=True)]
    else:
        vec = list(nominal) if is_sequence(nominal) else []
        if len(vec) != len(names):
            raise ProblemSpecError(f"nominal must have {len(names)} values, got {nominal!r}")
    try:
        arr = np.array([float(v) for v in vec])
    except (TypeError, ValueError):
        raise ProblemSpecError(f"nominal values must be numbers, got {nominal!r}") from None
    bad = [n for n, v, (lo, hi) in zip(names, arr, bounds, strict=True) if not lo <= v <= hi]
    if bad:
        raise ProblemSpecError(f"nominal is outside the bounds for: {', '.join(bad)}")
    return arr


def _parse_failure_statuses(value: Any) -> tuple[str, ...]:
    if value is None:
        return ()
    if isinstance(value, str) or not is_sequence(value):
        raise ProblemSpecError(f"failure_statuses must be a list of status names, got {value!r}")
    bad = [s for s in value if not is_status(s) or s == "ok"]
    if bad:
        raise ProblemSpecError(
            f"failure_statuses must be lowercase identifiers other than 'ok' "
            f"(e.g. 'crashed'), got {bad!r}"
        )
    return tuple(dict.fromkeys(value))


class Space:
    """Shared input/output description of the user problems (function or command).

    Attributes
    ----------
    input_names, bounds, output_names, nominal
        As in :class:`~sbo.problems.protocol.Problem`.
    failure_statuses : tuple of str
        The simulation's own failure kinds beyond the core statuses (may be empty).
    """

    input_names: tuple[str, ...]
    bounds: np.ndarray
    output_names: tuple[str, ...]
    nominal: np.ndarray | None
    failure_statuses: tuple[str, ...] = ()

    def _init_space(
        self,
        inputs: Any,
        input_names: Any,
        bounds: Any,
        outputs: Any,
        output_names: Any,
        nominal: Any,
        failure_statuses: Any = None,
    ) -> None:
        self.input_names, self.bounds = _parse_space(inputs, input_names, bounds)
        if outputs is not None and output_names is not None:
            raise ProblemSpecError("give either 'outputs' or 'output_names', not both")
        self.output_names = _names(outputs if outputs is not None else output_names, "outputs")
        self.nominal = _parse_nominal(nominal, self.input_names, self.bounds)
        self.failure_statuses = _parse_failure_statuses(failure_statuses)

    def _inputs(self, x: np.ndarray) -> dict[str, float]:
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (len(self.input_names),):
            raise ValueError(f"x has {x.size} values, expected {len(self.input_names)}")
        return {n: float(v) for n, v in zip(self.input_names, x, strict=True)}


def to_outcome(
    result: Any,
    output_names: Sequence[str],
    wall_s: float = 0.0,
    statuses: Sequence[str] = CORE_STATUSES,
) -> Outcome:
    """Interpret what a user simulation returned (see :mod:`sbo.problems`). Never raises.

    Parameters
    ----------
    result : Any
        The function's return value, or the command's parsed JSON.
    output_names : sequence of str
        The problem's outputs.
    wall_s : float
        Wall time to report.
    statuses : sequence of str
        Statuses the simulation may report (the problem's :func:`~sbo.problems.statuses_of`).

    Returns
    -------
    Outcome
    """
    n = len(output_names)
    if isinstance(result, Outcome):
        return result
    if isinstance(result, Mapping):
        status = result.get("status", "ok")
        reason = str(result.get("reason", "") or "")
        if status not in statuses:
            return Outcome.failure(
                "error",
                f"simulation returned unknown status {status!r} (known: {tuple(statuses)}; "
                f"declare its own failure kinds in failure_statuses)",
                wall_s,
            )
        missing = [k for k in output_names if k not in result]
        if missing:
            if status != "ok":
                return Outcome.failure(status, reason, wall_s)
            return Outcome.failure(
                "error",
                f"simulation result lacks outputs {missing} (got keys {sorted(result)})",
                wall_s,
            )
        values: Any = [result[k] for k in output_names]
    elif isinstance(result, (int, float, np.number)) and not isinstance(result, bool) and n == 1:
        values, status, reason = [result], "ok", ""
    elif is_sequence(result):
        values, status, reason = list(np.asarray(result, dtype=object).ravel()), "ok", ""
        if len(values) != n:
            return Outcome.failure(
                "error",
                f"simulation returned {len(values)} values, expected {n} ({list(output_names)})",
                wall_s,
            )
    else:
        return Outcome.failure(
            "error",
            f"simulation returned {type(result).__name__}, expected a mapping of "
            f"{list(output_names)} or a sequence of {n} numbers",
            wall_s,
        )
    try:
        y = tuple(float(v) for v in values)
    except (TypeError, ValueError):
        return Outcome.failure("error", f"simulation outputs are not numbers: {values!r}", wall_s)
    if any(isinstance(v, bool) for v in values):
        return Outcome.failure("error", f"simulation outputs are not numbers: {values!r}", wall_s)
    return Outcome(y=y, status=status, reason=reason, wall_s=wall_s)


# --------------------------------------------------------------------------------------------
# "module:function" targets
# --------------------------------------------------------------------------------------------


def resolve_target(target: str) -> Callable[..., Any]:
    """Import ``"module:attr.path"`` and return the callable it names (ProblemSpecError if not)."""
    module_name, sep, attr = target.partition(":")
    if not sep or not module_name or not attr:
        raise ProblemSpecError(f"expected 'module:function', got {target!r}")
    try:
        obj: Any = importlib.import_module(module_name)
    except ImportError as exc:
        raise ProblemSpecError(
            f"cannot import module {module_name!r} of {target!r}: {exc}"
        ) from exc
    except Exception as exc:
        raise ProblemSpecError(
            f"importing {module_name!r} failed: {type(exc).__name__}: {exc}"
        ) from exc
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ProblemSpecError(f"module {module_name!r} has no attribute {attr!r}") from None
    if not callable(obj):
        raise ProblemSpecError(f"{target!r} is not callable ({type(obj).__name__})")
    return obj
