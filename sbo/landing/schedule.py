"""An i-load schedule: the 13 i-loads as a function of what is known of a day before the approach.

The orbiter did not fly one i-load set on every day: it had weight-dependent i-load sets and chose
its aim point from the day's winds (docs/robust.md, "I-load schedule"). An
:class:`ILoadSchedule` holds i-load sets at the nodes of a rectilinear grid over some of the
quantities known before the approach (:data:`twin.forecast.KNOWN_BEFORE_APPROACH`: the
landing weight ``weight_lb`` and the forecast headwind ``headwind_kt``) and gives a day the
i-loads **interpolated multilinearly** between the nodes around it
(:meth:`ILoadSchedule.iloads_at`). A day outside the grid's range is **refused**
(:class:`OutsideScheduleError`): the schedule says nothing there.

Its cells (:meth:`ILoadSchedule.cells`: each the box between neighbouring nodes) are the bands a
schedule is verified on, each over its own days.

The file form (``[schedule]`` table; every error is one :class:`~sbo.config.ConfigError` line
naming the field)::

    [schedule]
    variables = ["weight_lb", "headwind_kt"]
    weight_lb = [200000.0, 230000.0]          # the nodes of each variable, increasing
    headwind_kt = [-10.0, 7.5, 25.0]

    [[schedule.node]]                          # one per grid point, in any order
    weight_lb = 200000.0
    headwind_kt = -10.0
    iloads = { qbar_ref_psf = 305.0, v_land_keas = 195.0, ... }   # all 13

Pure data: no ALIP, no twin (the known quantities come in as a mapping).
"""

from __future__ import annotations

import itertools
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sbo.config import ConfigError

__all__ = ["SCHEDULE_VARIABLES", "ILoadSchedule", "OutsideScheduleError", "ScheduleCell"]

#: What a schedule may read of a day, with its unit (the twin's ``KNOWN_BEFORE_APPROACH``).
SCHEDULE_VARIABLES: dict[str, str] = {"weight_lb": "lb", "headwind_kt": "kt"}


class OutsideScheduleError(ValueError):
    """A day whose known quantities lie outside the schedule's range (the message names them)."""


@dataclass(frozen=True)
class ScheduleCell:
    """One band of a schedule: the box between neighbouring nodes of every variable.

    Attributes
    ----------
    index : tuple of int
        Position of its lower corner in the grid (per variable).
    bounds : dict
        ``{variable: (lo, hi)}`` in the variable's unit.
    closed_upper : dict
        ``{variable: bool}``: the upper edge belongs to this cell (the grid's last node) or to
        the next one, so every day in range is in exactly one cell.
    """

    index: tuple[int, ...]
    bounds: Mapping[str, tuple[float, float]]
    closed_upper: Mapping[str, bool]

    @property
    def label(self) -> str:
        """E.g. ``"weight_lb 200000..215000, headwind_kt -10..7.5"``."""
        return ", ".join(f"{v} {lo:g}..{hi:g}" for v, (lo, hi) in self.bounds.items())

    def contains(self, known: Mapping[str, float]) -> bool:
        """Whether a day's known quantities fall in this cell."""
        return all(
            _in_band(float(known[v]), lo, hi, self.closed_upper[v])
            for v, (lo, hi) in self.bounds.items()
        )


def _in_band(x: float, lo: float, hi: float, last: bool) -> bool:
    return lo <= x < hi or (last and x == hi)


@dataclass(frozen=True)
class ILoadSchedule:
    """I-load sets at the nodes of a grid over known day quantities (module docstring).

    Attributes
    ----------
    variables : tuple of str
        The quantities it reads, each a key of :data:`SCHEDULE_VARIABLES`, no repeats.
    nodes : tuple of tuple of float
        The nodes of each variable, strictly increasing, at least 2.
    iloads : tuple of tuple of float
        The i-load vector (the 13 i-loads in :meth:`alip.ILoads.names` order) at every grid point,
        in C order over ``nodes`` (the last variable fastest).
    source : dict
        Free-form provenance (how it was designed), kept in the file.
    """

    variables: tuple[str, ...]
    nodes: tuple[tuple[float, ...], ...]
    iloads: tuple[tuple[float, ...], ...]
    source: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from alip import ILoads
        from alip.errors import ILoadsError

        _check_variables(self.variables)
        if len(self.nodes) != len(self.variables):
            raise ConfigError(
                f"schedule: nodes for {len(self.nodes)} of {len(self.variables)} variables"
            )
        for v, nodes in zip(self.variables, self.nodes, strict=True):
            _check_nodes(v, nodes)
        n_points = math.prod(len(n) for n in self.nodes)
        if len(self.iloads) != n_points:
            raise ConfigError(
                f"schedule.node: {len(self.iloads)} i-load sets for a grid of {n_points} points"
            )
        names = ILoads.names()
        for i, vec in enumerate(self.iloads):
            if len(vec) != len(names):
                raise ConfigError(f"schedule.node[{i}]: {len(vec)} i-loads, expected {len(names)}")
            try:
                ILoads.from_vector(np.asarray(vec, dtype=float))
            except ILoadsError as exc:
                raise ConfigError(f"schedule.node[{i}] ({self._point_text(i)}): {exc}") from None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_sets(
        cls,
        variables: Sequence[str],
        nodes: Sequence[Sequence[float]],
        sets: Mapping[tuple[float, ...], Any],
        source: Mapping[str, Any] | None = None,
    ) -> ILoadSchedule:
        """From ``{grid point: alip.ILoads (or its 13-vector)}`` over ``nodes``."""
        nodes_t = tuple(tuple(float(x) for x in n) for n in nodes)
        vecs = []
        for point in itertools.product(*nodes_t):
            if point not in sets:
                raise ConfigError(
                    f"schedule: no i-load set at {dict(zip(variables, point, strict=True))}"
                )
            s = sets[point]
            vec = s.to_vector() if hasattr(s, "to_vector") else np.asarray(s, dtype=float)
            vecs.append(tuple(float(x) for x in vec))
        return cls(tuple(variables), nodes_t, tuple(vecs), dict(source or {}))

    @classmethod
    def from_mapping(cls, table: Mapping[str, Any]) -> ILoadSchedule:
        """From a ``[schedule]`` table (module docstring)."""
        from alip import ILoads

        if not isinstance(table, Mapping):
            raise ConfigError("[schedule] must be a table")
        unknown = sorted(set(table) - {"variables", "node", "source", *SCHEDULE_VARIABLES})
        if unknown:
            raise ConfigError(
                f"schedule: unknown keys {unknown}; use variables, node, source and the nodes of "
                f"each variable ({', '.join(SCHEDULE_VARIABLES)})"
            )
        variables = table.get("variables")
        if not isinstance(variables, list) or not all(isinstance(v, str) for v in variables):
            raise ConfigError(
                f"schedule.variables must be a list of names from {list(SCHEDULE_VARIABLES)}"
            )
        _check_variables(variables)
        nodes = []
        for v in variables:
            raw = table.get(v)
            if not isinstance(raw, list) or not all(_is_number(x) for x in raw):
                raise ConfigError(f"schedule.{v} must be a list of numbers (its nodes)")
            nodes.append(_check_nodes(v, tuple(float(x) for x in raw)))
        entries = table.get("node")
        if not isinstance(entries, list) or not all(isinstance(e, Mapping) for e in entries):
            raise ConfigError("schedule.node must be an array of tables ([[schedule.node]])")
        sets: dict[tuple[float, ...], Any] = {}
        for i, entry in enumerate(entries):
            bad = sorted(set(entry) - {"iloads", *variables})
            if bad:
                raise ConfigError(f"schedule.node[{i}]: unknown keys {bad}")
            point = []
            for v, vn in zip(variables, nodes, strict=True):
                x = entry.get(v)
                if not _is_number(x) or float(x) not in vn:
                    raise ConfigError(
                        f"schedule.node[{i}].{v}={x!r}: must be one of its nodes {list(vn)}"
                    )
                point.append(float(x))
            key = tuple(point)
            if key in sets:
                raise ConfigError(
                    f"schedule.node[{i}]: a second set at {dict(zip(variables, key, strict=True))}"
                )
            values = entry.get("iloads")
            if not isinstance(values, Mapping):
                raise ConfigError(f"schedule.node[{i}].iloads must be a table of the 13 i-loads")
            missing = [n for n in ILoads.names() if n not in values]
            extra = sorted(set(values) - set(ILoads.names()))
            if missing or extra:
                raise ConfigError(
                    f"schedule.node[{i}].iloads: missing {missing}, unknown {extra}"
                    if extra
                    else f"schedule.node[{i}].iloads: missing {missing}"
                )
            if not all(_is_number(values[n]) for n in ILoads.names()):
                raise ConfigError(f"schedule.node[{i}].iloads: every i-load must be a number")
            sets[key] = [float(values[n]) for n in ILoads.names()]
        source = table.get("source", {})
        if not isinstance(source, Mapping):
            raise ConfigError("schedule.source must be a table")
        return cls.from_sets(variables, nodes, sets, source)

    @classmethod
    def from_file(cls, path: str | Path) -> ILoadSchedule:
        """From a TOML file with a ``[schedule]`` table."""
        p = Path(path)
        try:
            data = tomllib.loads(p.read_text())
        except OSError as exc:
            raise ConfigError(f"cannot read schedule file {p}: {exc.strerror}") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"schedule file {p} is not valid TOML: {exc}") from None
        if "schedule" not in data:
            raise ConfigError(f"schedule file {p} has no [schedule] table")
        return cls.from_mapping(data["schedule"])

    def to_toml(self) -> str:
        """The file form (``from_mapping`` of its TOML gives the same schedule)."""
        from alip import ILoads

        lines = ["[schedule]", f"variables = {_toml_list(self.variables)}"]
        lines += [f"{v} = {_toml_list(n)}" for v, n in zip(self.variables, self.nodes, strict=True)]
        if self.source:
            lines.append("")
            lines.append("[schedule.source]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in self.source.items()]
        for point, vec in zip(itertools.product(*self.nodes), self.iloads, strict=True):
            lines += ["", "[[schedule.node]]"]
            lines += [f"{v} = {x!r}" for v, x in zip(self.variables, point, strict=True)]
            body = ", ".join(f"{n} = {x!r}" for n, x in zip(ILoads.names(), vec, strict=True))
            lines.append(f"iloads = {{ {body} }}")
        return "\n".join(lines) + "\n"

    # ------------------------------------------------------------------ use
    def range(self) -> dict[str, tuple[float, float]]:
        """``{variable: (first node, last node)}``: where the schedule answers."""
        return {v: (n[0], n[-1]) for v, n in zip(self.variables, self.nodes, strict=True)}

    def iloads_at(self, known: Mapping[str, float]) -> np.ndarray:
        """The i-load vector for a day's known quantities, interpolated multilinearly.

        Parameters
        ----------
        known : mapping
            At least the schedule's variables (e.g. :func:`twin.forecast.known_before_approach`).

        Raises
        ------
        OutsideScheduleError
            A variable lies outside the first..last node (or is not finite).
        """
        weights: list[tuple[int, float]] = []
        for v, nodes in zip(self.variables, self.nodes, strict=True):
            x = float(known[v])
            if not (nodes[0] <= x <= nodes[-1]):
                raise OutsideScheduleError(
                    f"{v}={x:g} {SCHEDULE_VARIABLES[v]} is outside the schedule's range "
                    f"[{nodes[0]:g}, {nodes[-1]:g}]"
                )
            j = min(int(np.searchsorted(nodes, x, side="right")) - 1, len(nodes) - 2)
            weights.append((j, (x - nodes[j]) / (nodes[j + 1] - nodes[j])))
        grid = np.asarray(self.iloads, dtype=float).reshape(*(len(n) for n in self.nodes), -1)
        # successive lerps along each variable: exact at a node and where the corners agree
        for j, t in weights:
            grid = _lerp(grid[j], grid[j + 1], t)
        return grid

    def cells(self) -> list[ScheduleCell]:
        """The bands between neighbouring nodes, in C order."""
        out = []
        ranges = [range(len(n) - 1) for n in self.nodes]
        for idx in itertools.product(*ranges):
            bounds = {
                v: (n[j], n[j + 1]) for v, n, j in zip(self.variables, self.nodes, idx, strict=True)
            }
            last = {
                v: j == len(n) - 2 for v, n, j in zip(self.variables, self.nodes, idx, strict=True)
            }
            out.append(ScheduleCell(tuple(idx), bounds, last))
        return out

    def cell_of(self, known: Mapping[str, float]) -> ScheduleCell | None:
        """The cell a day falls in (None: outside the range)."""
        for cell in self.cells():
            if cell.contains(known):
                return cell
        return None

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (fingerprints, results)."""
        return {
            "variables": list(self.variables),
            "nodes": [list(n) for n in self.nodes],
            "iloads": [list(v) for v in self.iloads],
            "source": dict(self.source),
        }

    def _point_text(self, i: int) -> str:
        point = list(itertools.product(*self.nodes))[i]
        return ", ".join(f"{v}={x:g}" for v, x in zip(self.variables, point, strict=True))


def _lerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    """``a + t (b - a)``, exactly ``a`` at t = 0 and ``b`` at t = 1."""
    if t == 0.0:
        return a.copy()
    if t == 1.0:
        return b.copy()
    return a + t * (b - a)


def _check_variables(variables: Sequence[str]) -> None:
    if not variables or len(set(variables)) != len(variables):
        raise ConfigError(
            f"schedule.variables={list(variables)!r}: give one or more of "
            f"{list(SCHEDULE_VARIABLES)}, each once"
        )
    for v in variables:
        if v not in SCHEDULE_VARIABLES:
            raise ConfigError(
                f"schedule.variables: {v!r} is not known before the approach; "
                f"use {list(SCHEDULE_VARIABLES)}"
            )


def _check_nodes(variable: str, nodes: tuple[float, ...]) -> tuple[float, ...]:
    ok = len(nodes) >= 2 and all(math.isfinite(x) for x in nodes)
    if not ok or any(b <= a for a, b in itertools.pairwise(nodes)):
        raise ConfigError(
            f"schedule.{variable}={list(nodes)!r}: give 2 or more finite nodes, strictly increasing"
        )
    return nodes


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(float(x))


def _toml_list(xs: Sequence[Any]) -> str:
    return "[" + ", ".join(_toml_value(x) for x in xs) + "]"


def _toml_value(x: Any) -> str:
    if isinstance(x, str):
        return '"' + x.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int | float):
        return repr(float(x)) if isinstance(x, float) else str(x)
    if isinstance(x, Sequence):
        return _toml_list(x)
    return _toml_value(str(x))
