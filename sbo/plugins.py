"""User simulations as :class:`~sbo.problem.Problem` s: a Python function or an external command.

``load_problem("mypkg.sim:run", inputs={"a": [0, 1], "b": [-2, 2]}, outputs=["y"])`` wraps the
function ``run(x: dict[str, float])``; ``load_problem("cmd:./sim --fast", ...)`` (or an argv list)
wraps a program that reads the inputs as a JSON object and prints the outputs as JSON.

What the simulation may return (function result, or the command's JSON on stdout):

* a mapping with every output name (extra keys are ignored), optionally ``"status"`` (one of
  :data:`sbo.problem.STATUSES`) and ``"reason"``;
* a sequence of ``len(output_names)`` numbers (or one number for a single output);
* (functions only) an :class:`~sbo.problem.Outcome`.

Anything else, an exception, a non-zero exit or unparsable output becomes an ``"error"`` outcome
that says what was wrong (with the tail of the command's stderr); NaN/inf outputs become
``"diverged"``. Configuration mistakes (unknown module, bad bounds, unknown config key) raise
:class:`ProblemSpecError` at construction, before any work starts.

Both classes pickle by *reference* (the ``"module:function"`` string, the argv), so they ship to
process and Dask workers cheaply.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from sbo._lazy import lazy_exports
from sbo.problem import STATUSES, Outcome, Problem

if TYPE_CHECKING:
    from sbo.command_problem import CommandProblem

__all__ = ["CallableProblem", "CommandProblem", "ProblemSpecError", "load_problem"]


#: :class:`CommandProblem` lives in :mod:`sbo.command_problem` (which builds on the helpers here)
#: and is imported on first use
__getattr__, __dir__ = lazy_exports(globals(), {"CommandProblem": "sbo.command_problem"})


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
        pairs = list(bounds) if _is_seq(bounds) else []
        if len(pairs) != len(names):
            raise ProblemSpecError(
                f"bounds must be {len(names)} [low, high] pairs (one per input), got {bounds!r}"
            )
    return names, np.array([_bound(n, p) for n, p in zip(names, pairs, strict=True)])


def _is_seq(v: Any) -> bool:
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
        vec = list(nominal) if _is_seq(nominal) else []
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


class _Space:
    """Shared input/output description of the plugin problems."""

    input_names: tuple[str, ...]
    bounds: np.ndarray
    output_names: tuple[str, ...]
    nominal: np.ndarray | None

    def _init_space(self, inputs, input_names, bounds, outputs, output_names, nominal) -> None:
        self.input_names, self.bounds = _parse_space(inputs, input_names, bounds)
        if outputs is not None and output_names is not None:
            raise ProblemSpecError("give either 'outputs' or 'output_names', not both")
        self.output_names = _names(outputs if outputs is not None else output_names, "outputs")
        self.nominal = _parse_nominal(nominal, self.input_names, self.bounds)

    def _inputs(self, x: np.ndarray) -> dict[str, float]:
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (len(self.input_names),):
            raise ValueError(f"x has {x.size} values, expected {len(self.input_names)}")
        return {n: float(v) for n, v in zip(self.input_names, x, strict=True)}


def to_outcome(result: Any, output_names: Sequence[str], wall_s: float = 0.0) -> Outcome:
    """Interpret what a user simulation returned (see module docstring). Never raises."""
    n = len(output_names)
    if isinstance(result, Outcome):
        return result
    if isinstance(result, Mapping):
        status = result.get("status", "ok")
        reason = str(result.get("reason", "") or "")
        if status not in STATUSES:
            return Outcome.failure(
                "error",
                f"simulation returned unknown status {status!r} (known: {STATUSES})",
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
    elif _is_seq(result):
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
# Python function
# --------------------------------------------------------------------------------------------


def _resolve(target: str) -> Callable[..., Any]:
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


class CallableProblem(_Space):
    """A Python function ``f(x: dict[str, float]) -> dict | sequence | Outcome`` as a Problem.

    Parameters
    ----------
    target : str or callable
        ``"module:function"`` (resolved now, and again in each worker), or a module-level callable.
    inputs : mapping name -> [low, high], optional
        Input names in vector order with their bounds (or ``input_names`` + ``bounds``).
    outputs : sequence of str
        Output names (alias ``output_names``).
    nominal : mapping or sequence, optional
        Starting design (default: box centre).
    problem_id : str, optional
        Identity for store fingerprints (default ``"callable:<target>"``).
    """

    def __init__(
        self,
        target: str | Callable[..., Any],
        *,
        inputs: Mapping[str, Sequence[float]] | None = None,
        input_names: Sequence[str] | None = None,
        bounds: Any = None,
        outputs: Sequence[str] | None = None,
        output_names: Sequence[str] | None = None,
        nominal: Any = None,
        problem_id: str | None = None,
    ) -> None:
        self._init_space(inputs, input_names, bounds, outputs, output_names, nominal)
        if isinstance(target, str):
            self.target = target.strip()
            self._fn: Callable[..., Any] | None = _resolve(self.target)
        elif callable(target):
            mod, qual = getattr(target, "__module__", None), getattr(target, "__qualname__", "")
            self.target = f"{mod}:{qual}" if mod and "<" not in qual else repr(target)
            self._fn = target
        else:
            raise ProblemSpecError(
                f"target must be 'module:function' or a callable, got {target!r}"
            )
        self.problem_id = problem_id or f"callable:{self.target}"

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if ":" in self.target and "<" not in self.target and " " not in self.target:
            state["_fn"] = None  # re-imported in the worker
        return state

    def evaluate(self, x: np.ndarray) -> Outcome:
        """Call the function with ``{name: value}``; never raises."""
        t0 = time.perf_counter()
        try:
            if self._fn is None:
                self._fn = _resolve(self.target)
            result = self._fn(self._inputs(x))
        except Exception as exc:
            return Outcome.failure(
                "error", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0
            )
        return to_outcome(result, self.output_names, time.perf_counter() - t0)

    def __repr__(self) -> str:
        return f"CallableProblem({self.target!r}, inputs={list(self.input_names)})"


# --------------------------------------------------------------------------------------------
# entry point
# --------------------------------------------------------------------------------------------

_CALLABLE_KEYS = {
    "inputs",
    "input_names",
    "bounds",
    "outputs",
    "output_names",
    "nominal",
    "problem_id",
}
_COMMAND_KEYS = _CALLABLE_KEYS | {"input_mode", "timeout_s", "cwd", "env"}


def load_problem(spec: str | Sequence[str], **config: Any) -> Problem:
    """Build a problem from a specification.

    Parameters
    ----------
    spec : str or sequence of str
        ``"module:function"`` -> :class:`CallableProblem`; ``"cmd:<command line>"`` or an argv
        list -> :class:`CommandProblem`; ``"module:Name"`` without input settings, where
        ``Name`` is a :class:`~sbo.problem.Problem` instance or a class instantiable without
        arguments -> that problem itself.
    **config
        ``inputs`` (or ``input_names`` + ``bounds``), ``outputs``, and optionally ``nominal``,
        ``problem_id``; for commands also ``input_mode``, ``timeout_s``, ``cwd``, ``env``.

    Raises
    ------
    ProblemSpecError
        Unknown spec form, unknown config key, unimportable function, invalid bounds, ...
    """
    if isinstance(spec, str):
        text = spec.strip()
        if text.startswith("cmd:"):
            kind, target = "command", text[4:]
        elif ":" in text:
            kind, target = "callable", text
        else:
            raise ProblemSpecError(
                f"problem spec {spec!r} is neither 'module:function' nor 'cmd:<command line>'"
            )
    elif _is_seq(spec):
        kind, target = "command", list(spec)
    else:
        raise ProblemSpecError(f"problem spec must be a string or an argv list, got {spec!r}")
    allowed = _COMMAND_KEYS if kind == "command" else _CALLABLE_KEYS
    unknown = sorted(set(config) - allowed)
    if unknown:
        raise ProblemSpecError(
            f"unknown problem setting(s) {', '.join(unknown)} for a {kind} problem; "
            f"allowed: {', '.join(sorted(allowed))}"
        )
    if kind == "command":
        from sbo.command_problem import CommandProblem

        return CommandProblem(target, **config)
    if not config.keys() & {"inputs", "input_names", "bounds"}:
        obj = _resolve(target)  # no input space given: the target must itself be a Problem
        if isinstance(obj, type):
            try:
                obj = obj()
            except Exception as exc:
                raise ProblemSpecError(
                    f"cannot instantiate {target!r} without arguments: {type(exc).__name__}: {exc}"
                ) from exc
        if isinstance(obj, Problem) and not config:
            return obj
        raise ProblemSpecError(
            f"{target!r} is a function: give its inputs = {{name = [low, high], ...}} and "
            f"outputs = [...] (or point to a Problem class or instance)"
        )
    return CallableProblem(target, **config)
