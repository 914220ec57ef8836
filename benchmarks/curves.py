"""Sample-efficiency curves and the benchmark's summary numbers.

The protocol: every method continues from the same initial data (the nominal and the Sobol
initial design of one seed) for the same budget of simulation queries, one query per iteration
(``benchmarks/bench_sample_efficiency.py`` runs it). Benchmark code, not the product's: the
scripts in ``benchmarks/`` import it as ``from curves import ...`` (their directory on
``sys.path``).

A *curve* is the best loss so far against the number of simulation queries made after the shared
initial design: ``curve[0]`` is the best loss of the initial data (nominal + Sobol design),
``curve[k]`` the best after ``k`` more queries, shape (budget + 1,). A method that stopped early
keeps its last best (its curve is flat). Curves of ``S`` seeds stack to (S, budget + 1).

Summary numbers:

* ``band``: mean and sample standard deviation (ddof = 1) over seeds at every k (the figure
  shades mean ± 0.5 sigma as the paper does);
* ``queries_to_reach(curve, level)``: the first k with ``curve[k] <= level`` (None if never);
* ``speedup``: the paper's "0.16 -> 0.13" comparison. The level is what the reference method
  (Sobol search) reaches after ``n`` queries; the ratio is the queries the reference needs to
  reach it over the queries the method needs. Computed on the seed-mean curves (the paper's
  figure) and per seed (its median is reported with how many seeds reached the level);
* ``reduction_vs_nominal``: ``1 - best / nominal loss``, in percent (the paper's "74 % lower");
* ``queries_to_fraction``: per seed, the queries needed to bring the loss down to ``f`` x that
  seed's initial best (f = 0.81 is the paper's 0.16 -> 0.13), ``None`` if not within the budget;
  summarised as the number of seeds that got there and the median over all seeds with the
  misses counted as ``budget + 1`` (a lower bound, marked ``>`` when it is one);
* ``random_search_queries(level, losses)``: a low-variance estimate of what quasi-random search
  needs to reach a level: ``1 / p`` with ``p`` the share of Sobol-sampled evaluations (every
  initial design and every Sobol-search query of the study; failures count as misses) whose loss
  is ``<= level`` -- the mean of the geometric number of draws for independent uniform sampling.
  With 30 queries after a 400-point design, Sobol search improves on the initial best in only a
  few seeds (expected share ~ 30 / 430), so its own curve is a noisy reference.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from sbo.methods.baselines.common import initial_records, record_loss
from sbo.objective import Objective
from sbo.store.keys import INITIAL_PREFIX, ITERATION_PREFIX, NOMINAL, baseline_prefix
from sbo.store.records import EvaluationRecord

__all__ = [
    "METHOD_PREFIXES",
    "band",
    "best_so_far",
    "curves_from_records",
    "queries_to_reach",
    "queries_to_fraction",
    "random_search_queries",
    "reduction_vs_nominal",
    "speedup",
    "summarize",
]

#: Store key prefix of each method's queries ("ours" is the surrogate loop).
METHOD_PREFIXES: dict[str, str] = {
    "ours": ITERATION_PREFIX,
    "sobol": baseline_prefix("sobol"),
    "botorch": baseline_prefix("botorch"),
    "cmaes": baseline_prefix("cmaes"),
}


def best_so_far(initial_best: float, losses: Sequence[float], budget: int) -> np.ndarray:
    """Best loss after 0..budget queries, shape (budget + 1,); padded flat past ``losses``."""
    if len(losses) > budget:
        raise ValueError(f"{len(losses)} losses exceed the budget {budget}")
    seq = np.full(budget + 1, float(initial_best))
    if len(losses):
        seq[1 : len(losses) + 1] = np.asarray(losses, dtype=float)
        seq[len(losses) + 1 :] = math.inf
    return np.minimum.accumulate(seq)


def curves_from_records(
    records: Iterable[EvaluationRecord],
    objective: Objective,
    budget: int,
    methods: Sequence[str] = tuple(METHOD_PREFIXES),
) -> dict[str, Any]:
    """Curves of one run (one seed) from its stored records.

    Returns
    -------
    dict
        ``nominal_loss`` (float), ``initial_best`` (float), ``n_initial_data`` (int, nominal +
        design), ``sobol_losses`` (losses of the initial design and the Sobol-search queries,
        inf for failures) and ``curves``/``n_queries``/``n_failed``: per method, the curve (budget + 1,),
        the number of queries it made and how many failed.
    """
    records = sorted(records, key=lambda r: r.key)
    init = initial_records(records)
    init_losses = [record_loss(r, objective) for r in init]
    nominal = [record_loss(r, objective) for r in init if r.key == NOMINAL]
    initial_best = min(init_losses, default=math.inf)
    out: dict[str, Any] = {
        "nominal_loss": nominal[0] if nominal else math.inf,
        "initial_best": initial_best,
        "n_initial_data": len(init),
        "curves": {},
        "n_queries": {},
        "n_failed": {},
        "sobol_losses": [
            record_loss(r, objective)
            for r in records
            if r.key.startswith((INITIAL_PREFIX, METHOD_PREFIXES["sobol"]))
        ],
    }
    for m in methods:
        prefix = METHOD_PREFIXES.get(m, baseline_prefix(m))
        own = [r for r in records if r.key.startswith(prefix)][:budget]
        out["curves"][m] = best_so_far(
            initial_best, [record_loss(r, objective) for r in own], budget
        )
        out["n_queries"][m] = len(own)
        out["n_failed"][m] = sum(1 for r in own if not r.ok)
    return out


def band(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and sample std (ddof = 1; 0 for one seed) over seeds of (S, K) curves; each (K,)."""
    c = np.asarray(curves, dtype=float)
    mean = c.mean(axis=0)
    std = c.std(axis=0, ddof=1) if len(c) > 1 else np.zeros(c.shape[1])
    return mean, std


def queries_to_reach(curve: Sequence[float], level: float) -> int | None:
    """First k with ``curve[k] <= level`` (None when the curve never gets there)."""
    hits = np.flatnonzero(np.asarray(curve, dtype=float) <= level)
    return int(hits[0]) if len(hits) else None


def speedup(reference: Sequence[float], curve: Sequence[float], n: int) -> dict[str, Any]:
    """The paper's ratio at the level the reference curve reaches after ``n`` queries.

    Returns ``level``, ``q_reference`` (queries the reference needs to reach it, <= n),
    ``q_method`` (None if never) and ``ratio = q_reference / q_method`` (None when undefined:
    the method never reaches the level, or the reference did not improve on the initial best,
    so there is nothing to reach).
    """
    reference = np.asarray(reference, dtype=float)
    n = min(int(n), len(reference) - 1)
    level = float(reference[n])
    q_ref = queries_to_reach(reference, level)
    q = queries_to_reach(curve, level)
    ratio = None
    if q_ref and q:  # both > 0: the reference improved and the method got there
        ratio = q_ref / q
    return {"level": level, "q_reference": q_ref, "q_method": q, "ratio": ratio}


def reduction_vs_nominal(nominal_loss: float, best_loss: float) -> float:
    """``100 (1 - best / nominal)``, percent (nan when the nominal loss is 0 or not finite)."""
    if not (math.isfinite(nominal_loss) and nominal_loss > 0):
        return math.nan
    return 100.0 * (1.0 - best_loss / nominal_loss)


def queries_to_fraction(curves: np.ndarray, fraction: float) -> dict[str, Any]:
    """Queries to reach ``fraction`` x the initial best, per seed, for (S, budget + 1) curves.

    Returns ``fraction``, ``queries`` (per seed, None when not reached), ``reached`` (seeds) and
    ``median`` (over all seeds, misses as ``budget + 1``) with ``median_censored`` true when that
    median is a miss (then it is only a lower bound).
    """
    c = np.asarray(curves, dtype=float)
    budget = c.shape[1] - 1
    q = [queries_to_reach(row, fraction * row[0]) for row in c]
    filled = sorted(budget + 1 if v is None else v for v in q)
    med = float(np.median(filled))
    return {
        "fraction": float(fraction),
        "queries": q,
        "reached": sum(v is not None for v in q),
        "median": med,
        "median_censored": med > budget,
    }


def random_search_queries(level: float, losses: Sequence[float]) -> dict[str, Any]:
    """Expected quasi-random queries to reach ``level``: ``1 / p`` (see module docstring).

    Returns ``level``, ``hits`` and ``n`` (sampled losses <= level, and all of them) and
    ``queries`` (``n / hits``; None when no sample reached the level: then more than ``n``).
    """
    L = np.asarray(losses, dtype=float)
    hits = int(np.sum(L <= level))
    return {
        "level": float(level),
        "hits": hits,
        "n": len(L),
        "queries": len(L) / hits if hits else None,
    }


def _stat(values: Sequence[float]) -> dict[str, float]:
    v = [float(x) for x in values]
    return {
        "mean": statistics.fmean(v),
        "std": statistics.stdev(v) if len(v) > 1 else 0.0,
        "median": statistics.median(v),
    }


def summarize(
    curves: Mapping[str, np.ndarray],
    nominal_losses: Sequence[float],
    ks: Sequence[int] = (5, 10, 20, 30, 50),
    reference: str = "sobol",
    n: int = 30,
    random_losses: Sequence[float] | None = None,
    fractions: Sequence[float] = (0.9, 0.81, 0.7, 0.5),
) -> dict[str, Any]:
    """Per-method summary of (S, budget + 1) curves over S seeds.

    Returns
    -------
    dict
        ``ks`` (the k used: those < budget, then the budget), ``random_to_fraction`` (with
        ``random_losses``: per seed, :func:`random_search_queries` at ``f`` x its initial best,
        and their median over seeds, a never-sampled level counting as infinite -- None when
        that makes the median infinite), ``n`` (the speed-up horizon actually used) and per
        method: ``best_at`` {k: {mean, std, median}}, ``final`` {mean, std, median},
        ``relative_final`` (final / initial best per seed: {mean, std, median}),
        ``to_fraction`` ({str(f): :func:`queries_to_fraction`} for ``fractions``), ``wins`` (seeds
        where its final best is strictly the lowest of all methods and below the initial best),
        ``reduction_vs_nominal`` {mean, std, median} (percent, per seed then averaged),
        ``speedup_mean_curve`` (see :func:`speedup` on the seed-mean curves) and
        ``speedup_per_seed`` {``ratios`` per seed (None: undefined), ``median`` of the defined
        ones, ``reached`` seeds whose curve reached their own level} and, when
        ``random_losses`` (every Sobol-sampled loss of the study) is given,
        ``random_search_equivalent``: :func:`random_search_queries` at the seed-mean final best.
    """
    budget = next(iter(curves.values())).shape[1] - 1
    ks = [k for k in ks if k < budget] + [budget]
    n = min(n, budget)
    nominal_losses = [float(v) for v in nominal_losses]
    ref = np.asarray(curves[reference], dtype=float) if reference in curves else None
    out: dict[str, Any] = {
        "ks": ks,
        "n": n,
        "budget": budget,
        "reference": reference,
        "methods": {},
    }
    if random_losses is not None:  # expected i.i.d. random queries to f x each seed's initial best
        c0 = np.asarray(next(iter(curves.values())), dtype=float)[:, 0]
        out["random_to_fraction"] = {}
        for f in fractions:
            per = [random_search_queries(f * v, random_losses)["queries"] for v in c0]
            med = statistics.median([math.inf if q is None else q for q in per])
            out["random_to_fraction"][f"{f:g}"] = {
                "queries": per,
                "median": med if math.isfinite(med) else None,
                "n_samples": len(random_losses),
            }
    finals = np.stack([np.asarray(c, dtype=float)[:, -1] for c in curves.values()])  # (M, S)
    for j, (m, c) in enumerate(curves.items()):
        c = np.asarray(c, dtype=float)
        others = np.delete(finals, j, axis=0)
        wins = (c[:, -1] < c[:, 0]) & np.all(c[:, -1] < others, axis=0) if len(others) else []
        entry: dict[str, Any] = {
            "relative_final": _stat(c[:, -1] / c[:, 0]),
            "to_fraction": {f"{f:g}": queries_to_fraction(c, f) for f in fractions},
            "wins": int(np.sum(wins)),
            "best_at": {k: _stat(c[:, k]) for k in ks},
            "final": _stat(c[:, -1]),
            "reduction_vs_nominal": _stat(
                [
                    reduction_vs_nominal(nl, b)
                    for nl, b in zip(nominal_losses, c[:, -1], strict=True)
                ]
            ),
        }
        if ref is not None:
            entry["speedup_mean_curve"] = speedup(ref.mean(axis=0), c.mean(axis=0), n)
            per = [speedup(r, s, n) for r, s in zip(ref, c, strict=True)]
            ratios = [p["ratio"] for p in per]
            defined = [r for r in ratios if r is not None]
            entry["speedup_per_seed"] = {
                "ratios": ratios,
                "median": statistics.median(defined) if defined else None,
                "reached": sum(1 for p in per if p["q_method"] is not None),
            }
        if random_losses is not None:
            entry["random_search_equivalent"] = random_search_queries(
                float(c[:, -1].mean()), random_losses
            )
        out["methods"][m] = entry
    return out
