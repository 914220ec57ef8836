"""Problems: the :class:`Problem` protocol and its outcomes, and user simulations as problems.

``load_problem("mypkg.sim:run", inputs={"a": [0, 1], "b": [-2, 2]}, outputs=["y"])`` wraps the
function ``run(x: dict[str, float])``; ``load_problem("cmd:./sim --fast", ...)`` (or an argv list)
wraps a program that reads the inputs as a JSON object and prints the outputs as JSON.

What the simulation may return (function result, or the command's JSON on stdout):

* a mapping with every output name (extra keys are ignored), optionally ``"status"`` (one of
  :data:`CORE_STATUSES` or a name listed in the problem's ``failure_statuses`` setting) and
  ``"reason"``;
* a sequence of ``len(output_names)`` numbers (or one number for a single output);
* (functions only) an :class:`Outcome`.

Anything else, an exception, a non-zero exit or unparsable output becomes an ``"error"`` outcome
that says what was wrong (with the tail of the command's stderr); NaN/inf outputs become
``"diverged"``. Configuration mistakes (unknown module, bad bounds, unknown config key) raise
:class:`ProblemSpecError` at construction, before any work starts.

Both classes pickle by *reference* (the ``"module:function"`` string, the argv), so they ship to
process and Dask workers cheaply.

Layout (imports point downwards only): :mod:`~sbo.problems.protocol` (``Problem``, ``Outcome``,
statuses) <- :mod:`~sbo.problems.spec` (space parsing, :func:`to_outcome`,
:class:`ProblemSpecError`) <- :mod:`~sbo.problems.callable`, :mod:`~sbo.problems.command` <- this
package (:func:`load_problem`). The analytic test problems are in :mod:`~sbo.problems.analytic`
(not imported here: it needs :mod:`sbo.objective`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sbo.problems.callable import CallableProblem
from sbo.problems.command import CommandProblem
from sbo.problems.protocol import (
    CORE_STATUSES,
    STATUSES,
    Outcome,
    Problem,
    bounds_array,
    is_status,
    statuses_of,
)
from sbo.problems.spec import ProblemSpecError, is_sequence, resolve_target, to_outcome

__all__ = [
    "CORE_STATUSES",
    "STATUSES",
    "CallableProblem",
    "CommandProblem",
    "Outcome",
    "Problem",
    "ProblemSpecError",
    "bounds_array",
    "is_status",
    "load_problem",
    "statuses_of",
    "to_outcome",
]

_CALLABLE_KEYS = {
    "inputs",
    "input_names",
    "bounds",
    "outputs",
    "output_names",
    "nominal",
    "problem_id",
    "failure_statuses",
}
_COMMAND_KEYS = _CALLABLE_KEYS | {"input_mode", "timeout_s", "cwd", "env"}


def load_problem(spec: str | Sequence[str], **config: Any) -> Problem:
    """Build a problem from a specification.

    Parameters
    ----------
    spec : str or sequence of str
        ``"module:function"`` -> :class:`CallableProblem`; ``"cmd:<command line>"`` or an argv
        list -> :class:`CommandProblem`; ``"module:Name"`` without input settings, where
        ``Name`` is a :class:`Problem` instance or a class instantiable without
        arguments -> that problem itself.
    **config
        ``inputs`` (or ``input_names`` + ``bounds``), ``outputs``, and optionally ``nominal``,
        ``problem_id``, ``failure_statuses``; for commands also ``input_mode``, ``timeout_s``, ``cwd``, ``env``.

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
    elif is_sequence(spec):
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
        return CommandProblem(target, **config)
    if not config.keys() & {"inputs", "input_names", "bounds"}:
        obj = resolve_target(target)  # no input space given: the target must itself be a Problem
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
