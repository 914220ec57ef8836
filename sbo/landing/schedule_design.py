"""The design of an i-load schedule: its settings, its node grid and each node's days.

``python -m sbo.optimize --robust N --schedule weight_lb,headwind_kt`` designs an
:class:`~sbo.landing.schedule.ILoadSchedule` node by node (docs/robust.md, "Designing a
schedule"): at every grid point one robust design (the same method, options and chance
constraints as a single ``--robust`` run) over the days of the node's **neighbourhood**
(:func:`node_dispersions`), the run in its own store (:mod:`sbo.landing.schedule_run`).

The neighbourhood of a node: every source dispersed as in the run's day set (turbulence, gusts,
aero scatter, sensors, crosswind, CG, ...), except

* ``weight_lb``: uniform over the node's half-cells, from the midpoint to the previous node to
  the midpoint to the next one (the grid's end nodes: from / to the node itself);
* ``headwind_kt``: the flown headwind of a day whose forecast is the node, the node minus the
  forecast error: normal, mean ``node - error mean``, sigma the ``headwind_forecast_error_kt``
  source's (4 kt by default), clipped to the wind limits (tailwind 10 kt, headwind 25 kt).

The ``[schedule]`` table of the run config (every key optional)::

    [schedule]
    variables = ["weight_lb", "headwind_kt"]   # or --schedule weight_lb,headwind_kt
    weight_lb = [200000.0, 230000.0]           # default: the day set's weight range
    headwind_kt = [-10.0, 7.5, 25.0]           # default: these (the wind limits and between)
    verify_flights = 1000                      # --verify-schedule; default 1000 with
                                               # requirements, else 0 (no verification)
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from sbo.config import ConfigError
from sbo.landing.schedule import SCHEDULE_VARIABLES
from sbo.seeds import derive_seed

__all__ = [
    "DEFAULT_HEADWIND_NODES",
    "VERIFY_FLIGHTS_DEFAULT",
    "NodeSpec",
    "ScheduleDesign",
    "day_set_range",
    "node_dispersions",
    "node_grid",
    "schedule_settings",
]

#: Default headwind nodes, kt: the orbiter's tailwind limit (10 kt), between, headwind limit.
DEFAULT_HEADWIND_NODES: tuple[float, ...] = (-10.0, 7.5, 25.0)
#: Default most flights of the schedule's verification with requirements (``--verify-schedule``).
VERIFY_FLIGHTS_DEFAULT = 1000
_KEYS = ("variables", *SCHEDULE_VARIABLES, "verify_flights")


@dataclass(frozen=True)
class ScheduleDesign:
    """The schedule design settings (``--schedule``, ``--verify-schedule``, ``[schedule]``).

    Attributes
    ----------
    variables : tuple of str
        What the schedule reads (keys of :data:`sbo.landing.schedule.SCHEDULE_VARIABLES`).
    nodes : dict
        ``{variable: nodes}`` given (kt, lb); a variable missing takes its default
        (:func:`node_grid`).
    verify_flights : int
        Most Monte Carlo flights of the verification after the design (0: none).
    """

    variables: tuple[str, ...]
    nodes: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    verify_flights: int = 0


@dataclass(frozen=True)
class NodeSpec:
    """One grid point of the design: where it is, its directory name and its days.

    Attributes
    ----------
    index : tuple of int
        Its position in the grid (per variable).
    point : tuple of float
        Its node values (per variable, in the variable's unit).
    name : str
        ``node-<i>-<j>``: its directory under ``--out``.
    dispersions : dict
        Its neighbourhood's dispersion table (:func:`node_dispersions`).
    robust_seed, run_seed : int
        Its seeds, derived from the run's (:func:`sbo.seeds.derive_seed`).
    """

    index: tuple[int, ...]
    point: tuple[float, ...]
    name: str
    dispersions: Mapping[str, Any]
    robust_seed: int
    run_seed: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly form (its ``node.json``; compared on ``--resume``)."""
        return json_ready(dataclasses.asdict(self))


def json_ready(x: Any) -> Any:
    """Tuples as lists, recursively (JSON round trip equality)."""
    if isinstance(x, Mapping):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_ready(v) for v in x]
    return x


def schedule_settings(
    table: Mapping[str, Any] | None,
    flag: str | None,
    verify: int | None,
    robust: Any,
    store: str = "",
) -> ScheduleDesign | None:
    """The schedule design of ``[schedule]``, ``--schedule`` and ``--verify-schedule`` (None:
    no schedule design). Every bad value is one :class:`ConfigError` line naming the field."""
    if table is None and flag is None:
        if verify is not None:
            raise ConfigError("--verify-schedule: applies only with --schedule VARS")
        return None
    table = dict(table or {})
    unknown = sorted(set(table) - set(_KEYS))
    if unknown:
        raise ConfigError(f"schedule: unknown keys {unknown}; known: {', '.join(_KEYS)}")
    if robust is None:
        raise ConfigError("--schedule: applies only with --robust N (or a [robust] table)")
    if store:
        raise ConfigError("--store: not with --schedule (every node has its store under --out)")
    if flag is not None:
        variables: Any = [v.strip() for v in flag.split(",")]
    else:
        variables = table.get("variables", list(SCHEDULE_VARIABLES))
    if not isinstance(variables, list) or not all(isinstance(v, str) for v in variables):
        raise ConfigError(f"schedule.variables: give a list of {list(SCHEDULE_VARIABLES)}")
    if not variables or len(set(variables)) != len(variables):
        raise ConfigError(
            f"--schedule {','.join(variables)!r}: give one or more of "
            f"{','.join(SCHEDULE_VARIABLES)}, each once"
        )
    for v in variables:
        if v not in SCHEDULE_VARIABLES:
            raise ConfigError(
                f"--schedule: unknown variable {v!r}; allowed: {', '.join(SCHEDULE_VARIABLES)}"
            )
    nodes = {}
    for v in SCHEDULE_VARIABLES:
        if v in table:
            if v not in variables:
                raise ConfigError(f"schedule.{v}: nodes of a variable not in {variables}")
            nodes[v] = _nodes(v, table[v])
    n = table.get("verify_flights") if verify is None else verify
    if n is None:
        n = VERIFY_FLIGHTS_DEFAULT if robust.chance else 0
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ConfigError(f"--verify-schedule: must be an integer >= 0 (flights), got {n!r}")
    return ScheduleDesign(tuple(variables), nodes, int(n))


def _nodes(variable: str, raw: Any) -> tuple[float, ...]:
    ok = isinstance(raw, list) and all(
        isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in raw
    )
    if not ok or len(raw) < 2 or any(b <= a for a, b in itertools.pairwise(raw)):
        raise ConfigError(
            f"schedule.{variable}={raw!r}: give 2 or more finite nodes "
            f"({SCHEDULE_VARIABLES[variable]}), strictly increasing"
        )
    return tuple(float(x) for x in raw)


def day_set_range(dispersions: Any, variable: str) -> tuple[float, float]:
    """Where a day set's known ``variable`` lies: the weight source's range (uniform: lo..hi,
    normal: its clip bounds, fixed: the value); the forecast headwind: the wind limits (the
    forecast is clipped to them, :func:`twin.forecast.known_before_approach`)."""
    from twin.dispersion_sources import WIND_LIMITS_KT

    if variable == "headwind_kt":
        return WIND_LIMITS_KT["headwind_kt"]
    src = dispersions.sources[variable]
    if src.distribution == "fixed":
        return (src.mean, src.mean)
    return (float(src.lo), float(src.hi))


def node_grid(design: ScheduleDesign, dispersions: Any) -> tuple[tuple[float, ...], ...]:
    """The nodes of each variable: given, or the defaults (weight: the day set's range ends;
    headwind: :data:`DEFAULT_HEADWIND_NODES`). Nodes outside the day set's range are a
    :class:`ConfigError` naming the allowed range."""
    out = []
    for v in design.variables:
        lo, hi = day_set_range(dispersions, v)
        default = DEFAULT_HEADWIND_NODES if v == "headwind_kt" else (lo, hi)
        nodes = tuple(design.nodes.get(v, default))
        if not lo < hi:
            raise ConfigError(f"schedule.{v}: the day set fixes it at {lo:g}; nothing to schedule")
        if nodes[0] < lo or nodes[-1] > hi:
            raise ConfigError(
                f"schedule.{v}={list(nodes)}: nodes must lie in the day set's range "
                f"[{lo:g}, {hi:g}] {SCHEDULE_VARIABLES[v]}"
            )
        out.append(nodes)
    return tuple(out)


def half_cells(nodes: Sequence[float], j: int) -> tuple[float, float]:
    """The neighbourhood of node ``j``: midpoint to the previous node .. to the next one (the
    end nodes: the node itself)."""
    lo = nodes[j] if j == 0 else 0.5 * (nodes[j - 1] + nodes[j])
    hi = nodes[j] if j == len(nodes) - 1 else 0.5 * (nodes[j] + nodes[j + 1])
    return (lo, hi)


def node_dispersions(
    base: Mapping[str, Any], dispersions: Any, variables: Sequence[str], nodes: Any, index: Any
) -> dict[str, Any]:
    """The dispersion table of the node at ``index``: ``base`` (the run's table) with the
    scheduled variables restricted to the node's neighbourhood (module docstring)."""
    from twin.dispersion_sources import WIND_LIMITS_KT

    out = dict(base)
    for v, vn, j in zip(variables, nodes, index, strict=True):
        if v == "weight_lb":
            lo, hi = half_cells(vn, j)
            out[v] = {"distribution": "uniform", "lo": lo, "hi": hi}
        else:  # headwind_kt: flown = forecast node - forecast error
            err = dispersions.sources["headwind_forecast_error_kt"]
            lo, hi = WIND_LIMITS_KT["headwind_kt"]
            out[v] = {
                "distribution": "normal",
                "mean": vn[j] - err.mean,
                "sigma": err.sigma,
                "lo": lo,
                "hi": hi,
            }
    return out


def node_specs(
    design: ScheduleDesign, base: Mapping[str, Any], dispersions: Any, nodes: Any, robust: Any,
    run_seed: int,
) -> list[NodeSpec]:  # fmt: skip
    """Every grid point's :class:`NodeSpec`, in C order (the last variable fastest)."""
    out = []
    ranges = [range(len(n)) for n in nodes]
    for flat, idx in enumerate(itertools.product(*ranges)):
        point = tuple(n[j] for n, j in zip(nodes, idx, strict=True))
        table = node_dispersions(base, dispersions, design.variables, nodes, idx)
        out.append(
            NodeSpec(
                idx,
                point,
                "node-" + "-".join(str(j) for j in idx),
                table,
                derive_seed(robust.seed, flat, "schedule-node-draws") % 2**31,
                derive_seed(run_seed, flat, "schedule-node-run") % 2**31,
            )
        )
    return out


def base_table(robust: Any) -> dict[str, Any]:
    """The run's dispersion table (a file read, the inline table, or ``{}`` for the default set),
    with the run's turbulence unless it sets its own."""
    return {"turbulence": robust.turbulence, **dict(robust.dispersion_spec())}
