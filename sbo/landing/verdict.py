"""A 3-sigma verdict for a set of flights: per requirement, is P(violate) shown to be small enough?

For each :class:`~sbo.landing.requirements.Requirement` over N flights: the violations k (a
flight lacking a quantity the requirement reads, such as a crash without touchdown outputs,
counts as one), the estimate k / N, and the one-sided Clopper-Pearson bounds at ``confidence``
(default 95 %) on the probability p of violating:

* upper: the ``confidence`` quantile of Beta(k + 1, N - k) (``1 - (1 - confidence)**(1/N)`` at
  k = 0; 1 at k = N);
* lower: the ``1 - confidence`` quantile of Beta(k, N - k + 1) (0 at k = 0).

The verdict compares them with the allowed share ``1 - level`` (0.135 % at 3 sigma):
``demonstrated`` when upper <= allowed, ``violated`` when lower > allowed, else ``undecided``
with :func:`flights_to_decide`: how many more flights would decide it if violations went on at
the current rate k / N. A requirement whose quantity no flight records (the rollout, until the
twin flies it) is ``not evaluated``, never passed. The overall verdict is ``violated`` if any
requirement is, ``demonstrated`` if every evaluated one is, else ``undecided``.

The margin at the level (the ``1 - level`` empirical quantile of the margins, an order
statistic so that a failed flight's margin of -inf stays -inf) comes with a seeded percentile
bootstrap interval (:func:`bootstrap_ci`): how much room is left, in the quantity's unit.

**Repeated looks.** The bounds hold at ``confidence`` for one look at a fixed N. Looking after
every batch and stopping at the first ``demonstrated`` raises the chance of a false
``demonstrated`` above ``1 - confidence``. This module applies no correction; a caller that
looks up to L times passes ``confidence=per_look_confidence(0.95, L)`` (Bonferroni: each look at
``1 - 0.05 / L``, which bounds the total false-verdict chance by 5 %). Likewise the overall
verdict over m requirements holds each at 95 %, not all jointly (jointly >= 1 - m * 0.05).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.stats import beta

from sbo.landing.requirements import QUANTITIES, Requirement, Requirements, margin
from sbo.seeds import derive_seed

__all__ = [
    "VERDICTS",
    "Verdict",
    "VerdictRow",
    "bootstrap_ci",
    "clopper_pearson",
    "evaluate",
    "flights_to_decide",
    "margin_at_level",
    "per_look_confidence",
]

#: A requirement's verdict.
VERDICTS: tuple[str, ...] = ("demonstrated", "violated", "undecided", "not evaluated")
#: Largest total number of flights :func:`flights_to_decide` looks for.
_MAX_FLIGHTS = 10**9


def clopper_pearson(k: float, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """One-sided Clopper-Pearson ``(lower, upper)`` bounds on p from k of n, each at ``confidence``.

    ``k`` may be fractional (:func:`flights_to_decide` projects k at the current rate).

    Examples
    --------
    >>> round(clopper_pearson(0, 2218)[1], 6)
    0.00135
    """
    if n <= 0:
        return 0.0, 1.0
    a = 1.0 - confidence
    lower = 0.0 if k <= 0 else float(beta.ppf(a, k, n - k + 1))
    if k >= n:
        upper = 1.0
    elif k <= 0:
        upper = 1.0 - a ** (1.0 / n)
    else:
        upper = float(beta.ppf(confidence, k + 1, n - k))
    return lower, upper


def per_look_confidence(confidence: float, looks: int) -> float:
    """Confidence of each of ``looks`` repeated looks so that all hold at ``confidence``."""
    return 1.0 - (1.0 - confidence) / max(1, int(looks))


def _decided(k: float, n: int, allowed: float, confidence: float) -> bool:
    lower, upper = clopper_pearson(k, n, confidence)
    return upper <= allowed or lower > allowed


def flights_to_decide(k: int, n: int, allowed: float, confidence: float = 0.95) -> int | None:
    """More flights after ``n`` at which the verdict would be decided, at the current rate.

    Rule: violations go on at rate ``k / n`` (0 when ``n`` is 0), so after ``N`` flights there
    are ``N k / n`` (fractional); the answer is the smallest ``N - n`` whose bounds decide. At
    k = 0 it is ``ceil(log(1 - confidence) / log(1 - allowed)) - n`` (2,218 flights at 0.135 %,
    95 %). None when the rate equals ``allowed`` (never decided at this rate) or the answer is
    above 10**9 flights; 0 when already decided.
    """
    rate = k / n if n > 0 else 0.0
    if _decided(k, n, allowed, confidence) and n > 0:
        return 0
    if rate == 0.0:
        need = math.ceil(math.log(1.0 - confidence) / math.log1p(-allowed))
        while clopper_pearson(0, need, confidence)[1] > allowed:  # (rounding of the log)
            need += 1
        return max(need - n, 1)
    if math.isclose(rate, allowed, rel_tol=1e-12):
        return None
    lo, hi = max(n, 1), max(2 * n, 2)
    while not _decided(rate * hi, hi, allowed, confidence):
        lo, hi = hi, 2 * hi
        if hi > _MAX_FLIGHTS:
            return None
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if _decided(rate * mid, mid, allowed, confidence) else (mid, hi)
    return hi - n


def _order_index(n: int, q: float) -> int:
    """0-based order statistic of NumPy's ``inverted_cdf`` quantile q of n values (q rounded to
    12 digits first: ``1 - 0.95`` is 0.050000000000000044, whose quantile is NumPy's at 0.05)."""
    return min(max(math.ceil(n * round(q, 12)) - 1, 0), n - 1)


def margin_at_level(margins: np.ndarray, level: float) -> float:
    """The margin met by a share ``level`` of flights: the ``1 - level`` quantile (order
    statistic, NumPy ``inverted_cdf``); NaN margins (failed flights) count as -inf."""
    m = np.where(np.isnan(margins), -np.inf, np.asarray(margins, dtype=float))
    if m.size == 0:
        return math.nan
    return float(np.sort(m)[_order_index(m.size, 1.0 - level)])


def bootstrap_ci(
    margins: np.ndarray, level: float, seed: int, n_boot: int = 1000, ci: float = 0.95
) -> tuple[float, float]:
    """Percentile bootstrap interval (``ci``) of :func:`margin_at_level`, seeded: the same
    ``seed`` and margins give the same interval. NaN margins count as -inf."""
    m = np.sort(np.where(np.isnan(margins), -np.inf, np.asarray(margins, dtype=float)))
    n = m.size
    if n == 0 or n_boot < 1:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    j = _order_index(n, 1.0 - level)
    stats = np.empty(n_boot)
    chunk = max(1, 2_000_000 // n)
    for start in range(0, n_boot, chunk):
        rows = min(chunk, n_boot - start)
        idx = rng.integers(0, n, size=(rows, n))
        stats[start : start + rows] = m[np.partition(idx, j, axis=1)[:, j]]
    stats.sort()
    a = 0.5 * (1.0 - ci)
    return float(stats[_order_index(n_boot, a)]), float(stats[_order_index(n_boot, 1.0 - a)])


def _bound(r: Requirement) -> str:
    u = "" if r.unit == "-" else f" {r.unit}"
    if r.sense == "window":
        return f"{r.lower:g} .. {r.upper:g}{u}"
    op = "<=" if r.sense == "max" else ">="
    lim = "limit(weight_lb)" if r.per_weight else f"{r.limit:g}"
    return f"{op} {lim}{u}" + (f" - {r.limit_minus}" if r.limit_minus else "")


def _finite(x: float) -> float | None:
    return x if isinstance(x, float) and math.isfinite(x) else None


@dataclass(frozen=True)
class VerdictRow:
    """The verdict on one requirement over N flights.

    Attributes
    ----------
    name, quantity, unit, bound : str
        The requirement, the quantity it reads, its unit and its bound as text.
    level, allowed : float
        Share of flights that must meet it; ``1 - level``, the largest allowed P(violate).
    status : str
        One of :data:`VERDICTS`.
    n, k, lacking : int
        Flights, violations, and the violations that lack a quantity (failed flights).
    p_hat, lower, upper : float
        k / N and its one-sided Clopper-Pearson bounds (NaN when not evaluated).
    margin, margin_lo, margin_hi : float
        Margin at ``level`` and its bootstrap interval, in ``unit`` (-inf: failed flights).
    margin_landed : float
        Margin at ``level`` over the flights that have the quantity (the failed flights left
        out), in ``unit``: how far the landed flights are from the limit even when the failed
        ones alone decide ``margin`` (NaN when no flight has it).
    more_flights : int or None
        :func:`flights_to_decide` (0 when decided, None when no rate decides it).
    note : str
        Why it is not evaluated, if so.
    """

    name: str
    quantity: str
    unit: str
    bound: str
    level: float
    allowed: float
    status: str
    n: int
    k: int
    lacking: int
    p_hat: float
    lower: float
    upper: float
    margin: float
    margin_lo: float
    margin_hi: float
    more_flights: int | None
    note: str = ""
    margin_landed: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (NaN and infinite floats become None)."""
        return {k: (_finite(v) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Verdict:
    """The verdicts on every requirement (:func:`evaluate`) and the overall verdict."""

    rows: tuple[VerdictRow, ...]
    n: int
    confidence: float
    seed: int
    n_boot: int
    failed: int
    status: str

    @property
    def not_evaluated(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.rows if r.status == "not evaluated")

    def to_dict(self) -> dict[str, Any]:
        d = {k: getattr(self, k) for k in ("n", "confidence", "seed", "n_boot", "failed", "status")}
        return {**d, "rows": [r.to_dict() for r in self.rows]}

    def to_markdown(self) -> str:
        """A Markdown table, one row per requirement, then the overall verdict."""
        c = f"{100 * self.confidence:g} %"
        head = (
            f"| requirement | quantity | bound | level | N | k | P(violate) | {c} bounds | "
            f"margin at level ({c} CI) | landed margin | verdict | more flights |"
        )
        lines = [head, "|" + "---|" * 4 + "---:|" * 6 + "---|---:|"]
        for r in self.rows:
            lines.append(_markdown_row(r))
        ne = f" ({len(self.not_evaluated)} not evaluated)" if self.not_evaluated else ""
        lines += ["", f"Overall: **{self.status}**{ne}; {self.n} flights, {self.failed} failed."]
        return "\n".join(lines) + "\n"


def _num(x: float, fmt: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return "-inf" if x == -math.inf else format(x, fmt)


def _markdown_row(r: VerdictRow) -> str:
    if r.status == "not evaluated":
        stats = ["-"] * 6
    else:
        stats = [
            str(r.n),
            str(r.k),
            f"{100 * r.p_hat:.3g} %",
            f"[{100 * r.lower:.3g} %, {100 * r.upper:.3g} %]",
            f"{_num(r.margin)} ({_num(r.margin_lo)} .. {_num(r.margin_hi)})",
            _num(r.margin_landed),
        ]
    more = "-" if r.more_flights is None else str(r.more_flights)
    verdict = r.status + (f": {r.note}" if r.note else "")
    cells = [r.name, f"`{r.quantity}`", r.bound, f"{100 * r.level:g} %", *stats, verdict, more]
    return "| " + " | ".join(cells) + " |"


def _row(
    r: Requirement,
    flights: Sequence[Mapping[str, Any]],
    recorded: Collection[str],
    confidence: float,
    seed: int,
    n_boot: int,
) -> VerdictRow:
    allowed = 1.0 - r.level
    base = dict(name=r.name, quantity=r.quantity, unit=r.unit, bound=_bound(r), level=r.level)
    missing = [q for q in r.reads if q not in recorded]
    if missing:
        nan = math.nan
        return VerdictRow(
            **base, allowed=allowed, status="not evaluated", n=len(flights), k=0, lacking=0,
            p_hat=nan, lower=nan, upper=nan, margin=nan, margin_lo=nan, margin_hi=nan,
            more_flights=None, note=f"needs {', '.join(missing)} (not recorded)",
        )  # fmt: skip
    m = margin(r, flights)
    n, k, lacking = m.size, int(np.sum(~(m >= 0.0))), int(np.sum(np.isnan(m)))
    lower, upper = clopper_pearson(k, n, confidence)
    status = "demonstrated" if upper <= allowed else "violated" if lower > allowed else "undecided"
    if n == 0:
        status = "undecided"
    lo, hi = bootstrap_ci(m, r.level, derive_seed(seed, 0, f"verdict/{r.name}"), n_boot)
    landed = m[~np.isnan(m)]
    return VerdictRow(
        **base, allowed=allowed, status=status, n=n, k=k, lacking=lacking,
        p_hat=k / n if n else math.nan, lower=lower, upper=upper,
        margin=margin_at_level(m, r.level), margin_lo=lo, margin_hi=hi,
        more_flights=flights_to_decide(k, n, allowed, confidence),
        margin_landed=margin_at_level(landed, r.level) if landed.size else math.nan,
    )  # fmt: skip


def evaluate(
    requirements: Requirements,
    flights: Sequence[Mapping[str, Any]],
    *,
    confidence: float = 0.95,
    seed: int = 0,
    n_boot: int = 1000,
    recorded: Collection[str] | None = None,
) -> Verdict:
    """The verdict of ``requirements`` over ``flights``.

    Parameters
    ----------
    requirements : Requirements
    flights : sequence of mappings
        One per flight: quantity -> value (ft, ft/s, kt, deg, g, lb; ``bounced`` a bool), and
        optionally ``status`` (anything but ``"ok"`` is a failed flight). A failed flight
        without a quantity violates every requirement reading it.
    confidence : float
        One-sided confidence of the Clopper-Pearson bounds (module docstring: repeated looks).
    seed, n_boot : int
        Seed and size of the margin bootstrap (each requirement's seed derived from its name).
    recorded : collection of str, optional
        Quantities the flights' source records; default the recorded :data:`QUANTITIES` and any
        quantity some flight carries. A requirement reading another is ``not evaluated``.
    """
    flights = list(flights)
    if recorded is None:
        recorded = {q for q, spec in QUANTITIES.items() if spec.recorded}
        recorded |= {q for f in flights for q, v in f.items() if v is not None}
    rows = tuple(_row(r, flights, recorded, confidence, seed, n_boot) for r in requirements)
    judged = [r.status for r in rows if r.status != "not evaluated"]
    if "violated" in judged:
        overall = "violated"
    elif judged and all(s == "demonstrated" for s in judged):
        overall = "demonstrated"
    else:
        overall = "undecided"
    failed = sum(1 for f in flights if f.get("status", "ok") != "ok")
    return Verdict(rows, len(flights), confidence, seed, n_boot, failed, overall)
