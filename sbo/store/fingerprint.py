"""Configuration fingerprints of runs: what must match for ``--resume`` to reuse a store."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

from sbo.store.errors import StoreError

__all__ = ["canonical_json", "fingerprint_diff", "fingerprint_of", "jsonable"]


def fingerprint_of(problem: Any, **extra: Any) -> dict[str, Any]:
    """Fingerprint of a :class:`~sbo.problems.Problem` for :class:`~sbo.store.store.Store`.

    Parameters
    ----------
    problem : Problem
        Supplies ``input_names``, ``bounds`` (d, 2) and ``output_names``; its problem id is
        ``problem.problem_id`` when it has one, else the class's qualified name.
    **extra
        Anything else that must match on resume (objective targets, aero scales, ...).

    Returns
    -------
    dict
        JSON-serialisable mapping.
    """
    pid = getattr(problem, "problem_id", None)
    if pid is None:
        cls = type(problem)
        pid = f"{cls.__module__}.{cls.__qualname__}"
    fp: dict[str, Any] = {
        "problem": str(pid),
        "input_names": list(problem.input_names),
        "bounds": [[float(lo), float(hi)] for lo, hi in problem.bounds],
        "output_names": list(problem.output_names),
    }
    fp.update(extra)
    return jsonable(fp)


def jsonable(value: Any) -> Any:
    """Convert tuples, numpy arrays and scalars to plain JSON types (raises TypeError)."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy array / scalar
        return jsonable(value.tolist())
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"not JSON-serialisable: {value!r} ({type(value).__name__})")


def canonical_json(value: Any, what: str) -> str:
    """Canonical JSON text of a fingerprint or metadata value (sorted keys, compact, no NaN).

    Two fingerprints are the same configuration when their canonical texts are equal.

    Raises
    ------
    StoreError
        ``value`` (called ``what`` in the message) is not JSON-serialisable or not finite.
    """
    try:
        return json.dumps(jsonable(value), sort_keys=True, allow_nan=False, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise StoreError(f"{what} must be JSON-serialisable and finite: {exc}") from exc


def _diff(stored: Any, given: Any, path: str, out: list[str], labels: Sequence[str]) -> None:
    if isinstance(stored, dict) and isinstance(given, dict):
        for k in sorted(set(stored) | set(given)):
            sub = f"{path}.{k}" if path else k
            if k not in given:
                out.append(f"{sub}: stored {stored[k]!r}, missing in the new configuration")
            elif k not in stored:
                out.append(f"{sub}: not in the stored run, new configuration has {given[k]!r}")
            else:
                names = stored.get("input_names", ()) if k == "bounds" else ()
                _diff(stored[k], given[k], sub, out, names)
        return
    if isinstance(stored, list) and isinstance(given, list) and len(stored) == len(given):
        if stored != given and all(not isinstance(v, (list, dict)) for v in stored + given):
            out.append(f"{path}: stored {stored!r}, new {given!r}")
            return
        for i, (a, b) in enumerate(zip(stored, given, strict=True)):
            label = f"{labels[i]!r}" if i < len(labels) and isinstance(labels[i], str) else str(i)
            _diff(a, b, f"{path}[{label}]", out, ())
        return
    if stored != given:
        out.append(f"{path}: stored {stored!r}, new {given!r}")


def fingerprint_diff(stored: Mapping[str, Any], given: Mapping[str, Any]) -> list[str]:
    """Human-readable differences between two fingerprints (empty when equal)."""
    out: list[str] = []
    _diff(jsonable(stored), jsonable(given), "", out, ())
    return out
