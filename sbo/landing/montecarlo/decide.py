"""The requirements verdict of a Monte Carlo run, and flying in looks until it is decided.

Each stored flight becomes one flight record for :func:`sbo.landing.verdict.evaluate`
(:func:`verdict_flights`): its touchdown outputs (:data:`~sbo.landing.montecarlo.summary.OUTPUTS`),
its draw's ``weight_lb`` and its status. **Failed-flight rule**: a flight whose status is not
``ok`` carries no quantities, so it violates every evaluated requirement whatever its stored
outputs (a crash or a runway excursion passes nothing). A requirement reading a quantity the
Monte Carlo does not store (not in :data:`RECORDED`, e.g. ``bounced``, ``alpha_deg``) is
``not evaluated``.

**Looks** (:func:`fly_until_decided`): with a cap of ``n`` flights, batches of ``batch`` and a
first look at ``m = min(min_flights, n)`` flights (``min_flights`` default ``batch``), look ``j``
(1 .. L, ``L = 1 + ceil((n - m) / batch)``) is at ``n_j = min(m + (j - 1) * batch, n)`` flights
and judges the flights of index < ``n_j`` only, each look at ``per_look_confidence(confidence,
L)`` (Bonferroni). Without ``min_flights`` that is ``n_j = min(j * batch, n)``,
``L = ceil(n / batch)``. It stops at the first look where every evaluated requirement is decided. A
resumed run replays the looks on the stored flights (flying only those missing), so it takes the
same decisions as an uninterrupted one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

from sbo.landing.montecarlo.summary import OUTPUTS, Flight
from sbo.landing.requirements import Requirements
from sbo.landing.verdict import Verdict, evaluate, per_look_confidence

__all__ = [
    "RECORDED",
    "Looks",
    "decided",
    "fly_until_decided",
    "judge",
    "load_requirements",
    "look_sizes",
    "max_looks",
    "one_look",
    "verdict_markdown",
    "verdict_flights",
    "verdict_summary",
]

#: Quantities a Monte Carlo flight records: its stored outputs and the draw's landing weight.
RECORDED: frozenset[str] = frozenset((*OUTPUTS, "weight_lb"))
#: Resamples of the margin bootstrap in the final verdict (looks skip it).
N_BOOT = 1000


def load_requirements(arg: str, runway: Any) -> Requirements:
    """``--requirements``: ``"default"`` (:meth:`Requirements.default` on ``runway``) or a TOML
    file whose ``[requirements]`` table overrides the defaults (one ConfigError line if bad)."""
    base = Requirements.default(runway)
    return base if arg == "default" else Requirements.from_toml(arg, base)


def verdict_flights(flights: Sequence[Flight]) -> list[dict[str, Any]]:
    """One mapping per flight for :func:`evaluate`: outputs, ``weight_lb`` (lb) and ``status``;
    a flight that is not ``ok`` gets its status only (the failed-flight rule)."""
    out: list[dict[str, Any]] = []
    for f in flights:
        if f.status == "ok" and f.outputs:
            out.append({**f.outputs, "weight_lb": f.draw.get("weight_lb"), "status": "ok"})
        else:
            out.append({"status": f.status})
    return out


def judge(
    requirements: Requirements,
    flights: Sequence[Flight],
    confidence: float,
    seed: int,
    n_boot: int = N_BOOT,
) -> Verdict:
    """The verdict of ``requirements`` over ``flights`` at ``confidence`` (one look)."""
    return evaluate(
        requirements,
        verdict_flights(flights),
        confidence=confidence,
        seed=seed,
        n_boot=n_boot,
        recorded=RECORDED,
    )


def decided(verdict: Verdict) -> bool:
    """Every evaluated requirement is demonstrated or violated (vacuously true if none is)."""
    return all(r.status in ("demonstrated", "violated", "not evaluated") for r in verdict.rows)


@dataclass(frozen=True)
class Looks:
    """How a run was judged: one look at ``n``, or the looks of ``--until-decided``.

    Attributes
    ----------
    until_decided : bool
        Flown in looks.
    cap, batch, max_looks : int
        The flight cap (``--n``), flights per batch, :func:`max_looks` (1 for one look).
    looks : int
        Looks taken.
    n : int
        Flights the verdict is over (the decision took this many).
    confidence, per_look : float
        Requested confidence; each look's (``per_look_confidence(confidence, max_looks)``).
    decided : bool
        Every evaluated requirement decided at the last look.
    min_flights : int
        Flights of the first look (``--min-flights``; ``batch`` when not given).
    """

    until_decided: bool
    cap: int
    batch: int
    max_looks: int
    looks: int
    n: int
    confidence: float
    per_look: float
    decided: bool
    min_flights: int

    def to_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def line(self) -> str:
        """One line for the report and the console."""
        if not self.until_decided:
            return f"One look at {self.n} flights, confidence {100 * self.confidence:g} %."
        how = "every evaluated requirement decided" if self.decided else "cap reached, undecided"
        first = f"first look at {self.min_flights}, " if self.min_flights != self.batch else ""
        return (
            f"--until-decided: {self.n} flights in {self.looks} of at most {self.max_looks} looks "
            f"({first}batches of {self.batch}, cap {self.cap}), each look at "
            f"{100 * self.per_look:.4g} % ({100 * self.confidence:g} % over all looks): {how}."
        )


def max_looks(cap: int, batch: int, min_flights: int | None = None) -> int:
    """The looks of a run that never decides: ``1 + ceil((cap - m) / batch)`` with the first
    look at ``m = min(min_flights, cap)`` (``min_flights`` default ``batch``: ``ceil(cap /
    batch)``)."""
    first = min(batch if min_flights is None else min_flights, cap)
    return 1 + max(0, math.ceil((cap - first) / batch))


def look_sizes(cap: int, batch: int, min_flights: int | None = None) -> list[int]:
    """Flights of each look: ``min(m + (j - 1) * batch, cap)`` for j = 1 .. :func:`max_looks`."""
    first = min(batch if min_flights is None else min_flights, cap)
    return [min(first + j * batch, cap) for j in range(max_looks(cap, batch, min_flights))]


def fly_until_decided(
    config: Any,
    fly: Callable[[Any], list[Flight]],
    requirements: Requirements,
    batch: int,
    confidence: float,
    min_flights: int | None = None,
    stop_on_violation: bool = False,
) -> tuple[list[Flight], Looks]:
    """Fly looks of ``batch`` flights until decided or ``config.n``; return the flights judged.

    Parameters
    ----------
    config : MonteCarloConfig
        ``config.n`` is the cap.
    fly : callable
        ``fly(config_with_n)`` flies the missing indices below ``config_with_n.n`` and returns
        the stored flights of index < that n (:func:`~sbo.landing.montecarlo.run.run_montecarlo`).
    batch : int
        Flights per look (>= 1).
    confidence : float
        Over all looks; each look at ``per_look_confidence(confidence, max_looks(...))``.
    min_flights : int, optional
        Flights of the first look (>= 1; default ``batch``), so that no verdict is taken on
        fewer flights (``--min-flights``).
    stop_on_violation : bool
        Also stop at the first look where a requirement is violated (the overall verdict is then
        ``violated`` whatever more flights show: each look's decisions hold at the per-look
        confidence). The verification of candidate designs needs only that verdict.
    """
    cap = config.n
    sizes = look_sizes(cap, batch, min_flights)
    per_look = per_look_confidence(confidence, len(sizes))
    first = batch if min_flights is None else min_flights
    flights: list[Flight] = []
    for look, n_look in enumerate(sizes, start=1):
        flights = fly(replace(config, n=n_look))  # the stored flights of index < n_look
        verdict = judge(requirements, flights, per_look, config.seed, n_boot=0)
        done = decided(verdict)
        if done or n_look >= cap or (stop_on_violation and verdict.status == "violated"):
            return flights, Looks(
                True, cap, batch, len(sizes), look, n_look, confidence, per_look, done, first
            )
    raise AssertionError("unreachable")  # pragma: no cover


def one_look(config: Any, verdict: Verdict, confidence: float) -> Looks:
    """The :class:`Looks` of a plain run: one look at every flight."""
    n, done = verdict.n, decided(verdict)
    return Looks(False, config.n, config.n, 1, 1, n, confidence, confidence, done, config.n)


def verdict_summary(requirements: Requirements, verdict: Verdict, looks: Looks) -> dict[str, Any]:
    """The ``summary.json`` ``verdict`` value: the rows, the overall verdict, the confidence,
    the looks and the requirements judged (their ``to_dict``)."""
    return {
        "overall": verdict.status,
        **verdict.to_dict(),
        "looks": looks.to_dict(),
        "requirements": requirements.to_dict(),
    }


def verdict_markdown(verdict: Verdict, looks: Looks) -> str:
    """The report's "Requirements verdict" section."""
    return "\n".join(
        [
            "## Requirements verdict",
            "",
            looks.line(),
            "A flight that is not `ok` counts as a violation of every evaluated requirement; "
            "a requirement on a quantity the Monte Carlo does not record is not evaluated "
            "(docs/requirements.md).",
            "",
            verdict.to_markdown(),
        ]
    )
