"""Generated blocks of the optimiser comparisons (docs/results/comparison*.json): the per-protocol
tables of docs/benchmarks.md and docs/measurements.md, and the README's two headline tables.

Every table is computed from the JSON's per-protocol summary (levels, overhead, failed queries)
and its per-seed curves (final best: mean ± sd, median and range over the seeds); nothing is
typed by hand. Used by ``scripts/publish.py``.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from docblocks import provenance, stale_note

ROOT = Path(__file__).resolve().parents[1]
COMPARISON = "docs/results/comparison.json"
RECHECK = "docs/results/comparison-landing-recheck.json"
#: Method -> what it is, for the tables (the settings are in the JSON).
LABELS = {
    "ensemble": "ensemble (q = 1, Thompson sampling, trust region)",
    "ensemble-q4": "ensemble-q4 (q = 4)",
    "botorch-composite": "botorch-composite (3-output GP, known objective by MC, × p(ok))",
    "surrogate": "surrogate (the paper's method, the product's default)",
    "botorch-constrained": "botorch-constrained (GP on log loss, LogEI × p(ok))",
    "cmaes-resample": "cmaes-resample",
    "hebo-constrained": "hebo-constrained (HEBO on the successful points, screened by p(ok))",
    "hebo": "hebo (failures get the worst loss)",
    "sobol": "sobol (more points of the design's Sobol sequence)",
    "turbo": "turbo (TuRBO-1: GP Thompson sampling in a trust region, p(ok) >= 0.5)",
    "scbo": "scbo (TuRBO-1 with the failure as a GP-modelled constraint)",
}
#: The labels of the BoTorch methods run with qLogNEI (``acquisition = "qlognei"`` in their
#: settings; the tables flown before issue 23 ran LogEI and say so).
QLOGNEI_LABELS = {
    "botorch-constrained": "botorch-constrained (GP on log loss, qLogNEI × p(ok))",
    "botorch-composite": "botorch-composite (3-output GP, known objective by MC, qLogNEI × p(ok))",
}


def label(method: str, entry: dict) -> str:
    """What ``method`` is, from its block ``entry`` (its settings name the acquisition)."""
    settings = entry.get("settings", {}).get("settings", {})
    if settings.get("acquisition") == "qlognei" and method in QLOGNEI_LABELS:
        return QLOGNEI_LABELS[method]
    return LABELS.get(method, method)


PROTOCOL_TEXT = {
    "scratch": "scratch protocol (the nominal + Sobol points = 2 (d + 1), then 100 queries; "
    "levels in total simulations)",
    "paper": "paper protocol (the nominal + 400 Sobol points, then 30 queries; levels in "
    "queries after the design)",
}


@cache
def load(path: str) -> dict[str, Any]:
    """The JSON document at ``path`` (relative to the repository)."""
    return json.loads((ROOT / path).read_text())


def sources(path: str, problem: str) -> list[str | None]:
    """The simulation versions a table of ``problem`` depends on (none for analytic problems,
    which do not fly the twin)."""
    return [load(path).get("simulation_version")] if problem == "landing" else []


def _finals(doc: dict, problem: str, protocol: str, method: str) -> np.ndarray:
    seeds = doc["per_seed"][problem][protocol]
    return np.array([s["methods"][method]["curve"][-1] for s in seeds], dtype=float)


def _g(v: float) -> str:
    return f"{v:.3g}"


def _level(e: dict, lv: float) -> str:
    q, reached = e["queries_to_level"][str(lv)], e["reached"][str(lv)]
    return f"{q:g} ({reached})" if isinstance(q, int | float) else f"{q} ({reached})"


def _order(block: dict) -> list[str]:
    methods = block["methods"]
    return sorted(methods, key=lambda m: methods[m]["final_best_loss_mean"])


def _footer(path: str, problem: str, current: str) -> list[str]:
    doc = load(path)
    git = doc.get("git", {})
    source = {
        "commit": git.get("commit", ""),
        "clean": git.get("clean"),
        "simulation_version": doc.get("simulation_version") if problem == "landing" else None,
    }
    line = provenance(path, source, doc.get("packages"))
    if problem != "landing":
        line = line.replace("no simulation version", "no twin: no simulation version applies")
    return ["", f"{line} Command: `{doc.get('command', '')}`."]


def protocol_table(path: str, problem: str, protocol: str, current: str) -> str:
    """The table of one problem and protocol: per method the median simulations (queries) to
    each level with the seeds that reach it, the final best over the seeds (mean ± sd, median
    and range), the optimiser's overhead per query and the failed queries."""
    doc = load(path)
    block = doc["problems"][problem][protocol]
    levels = block["levels"]
    n_seeds = len(block["seeds"])
    total = block["budget"] * n_seeds
    stale = stale_note(sources(path, problem), current)
    lines = [stale, ""] if stale else []
    lines += [
        f"{problem}, {PROTOCOL_TEXT[protocol]}, {n_seeds} seeds ({block['seeds'][0]}–"
        f"{block['seeds'][-1]}); methods by final best (mean); a miss counts as budget + 1 "
        "(shown as `>`).",
        "",
        "| method | " + " | ".join(f"to {lv:g}" for lv in levels) + " | final best, mean ± sd | "
        "median [min – max] | overhead s / query | failed queries |",
        "|---|" + "---|" * len(levels) + "---|---|---|---|",
    ]
    for m in _order(block):
        e = block["methods"][m]
        f = _finals(doc, problem, protocol, m)
        lines.append(
            f"| {label(m, e)} | "
            + " | ".join(_level(e, lv) for lv in levels)
            + f" | {_g(e['final_best_loss_mean'])} ± {e['final_best_loss_std']:.2g} | "
            f"{_g(float(np.median(f)))} [{_g(f.min())} – {_g(f.max())}] | "
            f"{e['overhead_s_per_query']:.2f} | {e['failed_queries']} / {total} |"
        )
    return "\n".join(lines + _footer(path, problem, current))


def readme_comparison(current: str) -> str:
    """The README's method comparison: the landing problem from a small start (scratch
    protocol), every method, over the seeds."""
    doc = load(COMPARISON)
    block = doc["problems"]["landing"]["scratch"]
    lv = min(block["levels"])
    stale = stale_note(sources(COMPARISON, "landing"), current)
    budget = block["n_initial_data"] + block["budget"]
    lines = [stale, ""] if stale else []
    lines += [
        f"Landing problem, {block['n_initial_data']} simulations of design then "
        f"{block['budget']} queries, {len(block['seeds'])} seeds:",
        "",
        f"| method | simulations to loss {lv:g} (median, seeds reaching it) | final best loss "
        f"after {budget}, median [min – max] | optimiser s / query |",
        "|---|---|---|---|",
    ]
    for m in _order(block):
        e = block["methods"][m]
        f = _finals(doc, "landing", "scratch", m)
        lines.append(
            f"| `{m}` | {_level(e, lv)} | {_g(float(np.median(f)))} [{_g(f.min())} – "
            f"{_g(f.max())}] | {e['overhead_s_per_query']:.2f} |"
        )
    lines += [
        "",
        f"From `{COMPARISON}` (commit `{doc['git']['commit'][:12]}`, simulation version "
        f"`{doc.get('simulation_version')}`); both protocols, the analytic problems and the "
        "re-check on a later twin: [docs/benchmarks.md](docs/benchmarks.md).",
    ]
    return "\n".join(lines)


def readme_optimisation(
    current: str, table1: dict[str, Any], demo: dict[str, Any] | None = None
) -> str:
    """The README's optimisation headline: the product's default method (``surrogate``) and
    the ensemble under both protocols, final best loss over the seeds; the `make demo` row over
    the seeds of ``demo`` (:data:`DEMO_SEEDS`, scripts/demo_seeds.py), else the studies' Table I
    run, which is one run and says so."""
    doc = load(COMPARISON)
    stale = stale_note(sources(COMPARISON, "landing"), current)
    lines = [stale, ""] if stale else []
    lines += [
        "| method | start | simulations | seeds | final best loss, median [min – max] |",
        "|---|---|---:|---:|---|",
    ]
    for protocol in ("paper", "scratch"):
        block = doc["problems"]["landing"][protocol]
        sims = block["n_initial_data"] + block["budget"]
        start = f"{block['n_initial_data']}-point design"
        for m in ("surrogate", "ensemble"):
            f = _finals(doc, "landing", protocol, m)
            lines.append(
                f"| `{m}` | {start} | {sims} | {len(f)} | {_g(float(np.median(f)))} "
                f"[{_g(f.min())} – {_g(f.max())}] |"
            )
    if demo is not None:  # make demo over seeds (scripts/demo_seeds.py)
        rows = demo["seeds"]
        best = np.array([r["best_loss"] for r in rows], dtype=float)
        sims = int(np.median([r["n_evaluations"] for r in rows]))
        its = [r["iterations"] for r in rows]
        screened = int(np.median([r["n_screened"] for r in rows]))
        d_stale = stale_note([demo.get("simulation_version")], current)
        lines.append(
            f"| `surrogate` (`make demo`) | {rows[0]['n_initial']}-point design | {sims} flown + "
            f"{screened} screened by ALIP (medians; {min(its)}–{max(its)} iterations, stops at "
            f"the goal) | {len(rows)} "
            f"({rows[0]['seed']}–{rows[-1]['seed']}) | {_g(float(np.median(best)))} "
            f"[{_g(best.min())} – {_g(best.max())}] (nominal {_g(rows[0]['nominal_loss'])})"
            f"{' — STALE' if d_stale else ''} |"
        )
        source = (
            f"`make demo` over seeds from `{DEMO_SEEDS}` (commit `{str(demo.get('commit'))[:12]}`, "
            f"simulation version `{demo.get('simulation_version')}`)"
        )
    else:
        data, loop = table1["data"], table1["config"]["loop"]
        t1_stale = stale_note([table1.get("source", {}).get("simulation_version")], current)
        lines.append(
            f"| `surrogate` (`make demo`: the studies' Table I) | {data['n_initial'] + 1}-point "
            f"design | {data['n_evaluations']} | single run, seed {loop['seed']} | "
            f"{_g(data['best_loss'])} (nominal {_g(data['nominal_loss'])})"
            f"{' — STALE' if t1_stale else ''} |"
        )
        source = (
            "the single run from `docs/figures/studies/table1.json` (simulation version "
            f"`{table1.get('source', {}).get('simulation_version')}`)"
        )
    lines += [
        "",
        f"Seeds from `{COMPARISON}` (commit `{doc['git']['commit'][:12]}`, simulation version "
        f"`{doc.get('simulation_version')}`); {source}. Per seed and per level: "
        "[docs/benchmarks.md](docs/benchmarks.md).",
    ]
    return "\n".join(lines)


#: `make demo` over seeds (scripts/demo_seeds.py)
DEMO_SEEDS = "docs/results/demo_seeds.json"

SAMPLE_EFFICIENCY = "docs/figures/sample_efficiency.json"


def sample_efficiency_tables(current: str) -> str:
    """The first sample-efficiency study (4 methods, 400 + 30, docs/benchmarks.md): best loss
    after k queries, queries to f × the initial best, final best per seed. Its JSON records no
    simulation version, so the block says STALE (no simulation version recorded)."""
    doc = load(SAMPLE_EFFICIENCY)
    s, methods, per_seed = doc["summary"], doc["methods"], doc["per_seed"]
    n = len(per_seed)
    note = stale_note([doc.get("simulation_version")], current)
    lines = [note, ""] if note else []
    nominal = float(np.mean([p["nominal_loss"] for p in per_seed]))
    initial = float(np.mean([p["initial_best"] for p in per_seed]))
    lines += [
        f"Nominal loss {nominal:.4g}; best initial loss {initial:.3g} (mean over seeds). Best "
        f"loss so far after k queries, mean ± std over {n} seeds:",
        "",
        "| method | " + " | ".join(f"best@{k}" for k in s["ks"]) + " | final / initial best | "
        "seeds best | reduction vs nominal | failed queries | wall s/seed (median) |",
        "|---|" + "---|" * (len(s["ks"]) + 5),
    ]
    for m in methods:
        e = s["methods"][m]
        cells = [f"{e['best_at'][str(k)]['mean']:.4f} ± {e['best_at'][str(k)]['std']:.4f}"
                 for k in s["ks"]]  # fmt: skip
        rel, red = e["relative_final"], e["reduction_vs_nominal"]
        failed = sum(p["n_failed"][m] for p in per_seed)
        queries = sum(p["n_queries"][m] for p in per_seed)
        wall = float(np.median([p["wall_s"][m] for p in per_seed]))
        lines.append(
            f"| {m} | " + " | ".join(cells) + f" | {rel['mean']:.3f} ± {rel['std']:.3f} | "
            f"{e['wins']}/{n} | {red['mean']:.1f} ± {red['std']:.1f} % | {failed}/{queries} | "
            f"{wall:.1f} |"
        )
    fracs = list(next(iter(s["methods"].values()))["to_fraction"])
    lines += [
        "",
        "Queries to bring the loss down to f × each seed's initial best (median over seeds; a "
        f"miss counts as {doc['iterations'] + 1}, `>` when that makes the median a lower bound; "
        "the seeds that got there):",
        "",
        "| method | " + " | ".join(f"f = {f}" for f in fracs) + " |",
        "|---|" + "---|" * len(fracs),
    ]
    for m in methods:
        cells = []
        for f in fracs:
            t = s["methods"][m]["to_fraction"][f]
            med = f">{doc['iterations']}" if t["median_censored"] else f"{t['median']:g}"
            cells.append(f"{med} ({t['reached']}/{n})")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    rnd = s.get("random_to_fraction") or {}
    if rnd:
        cells = [f"{rnd[f]['median']:.0f}" if rnd[f]["median"] is not None else "–" for f in fracs]
        lines.append(
            "| i.i.d. random search, expected 1/p (median over seeds) | " + " | ".join(cells) + " |"
        )
    lines += [
        "",
        "Final best loss per seed (bold: the lowest, when below the initial best):",
        "",
        "| seed | initial best | " + " | ".join(methods) + " |",
        "|---|---|" + "---|" * len(methods),
    ]
    for seed, p in zip(doc["seeds"], per_seed, strict=True):
        finals = [p["curves"][m][-1] for m in methods]
        lo = min(finals)
        cells = [
            f"**{v:.4f}**" if v == lo and v < p["initial_best"] else f"{v:.4f}" for v in finals
        ]
        lines.append(f"| {seed} | {p['initial_best']:.4f} | " + " | ".join(cells) + " |")
    git = doc["git"]
    source = {"commit": git.get("commit", ""), "dirty": bool(git.get("dirty"))}
    lines += ["", provenance(SAMPLE_EFFICIENCY, source, doc.get("packages"))]
    return "\n".join(lines)


INITIAL_DESIGN = "docs/results/initial_design.json"


def initial_design_table(problem: str) -> str:
    """The fixed against adaptive initial designs of one problem (docs/ensemble.md, "Small
    start"): final best mean and median over the seeds, simulations to each level, design size.
    Analytic problems: no simulation version applies."""
    doc = load(INITIAL_DESIGN)
    p = doc["problems"][problem]
    levels = p["levels"]
    lines = [
        f"| {problem} ({p['total_simulations']} simulations) | final best, mean | median | "
        + " | ".join(f"to {lv:g}" for lv in levels)
        + " | design |",
        "|---|---:|---:|" + "---:|" * len(levels) + "---|",
    ]
    for key, v in p.items():
        if ":" not in key:
            continue
        kind, value = key.split(":")
        n = v["n_design"]
        label = f"fixed {n[0]}" if kind == "fixed" else f"adaptive, tol {value}"
        size = f"{min(n)}" if min(n) == max(n) else f"{min(n)}–{max(n)}"
        cells = [
            f"{q:g}" if isinstance(q, int | float) else str(q)
            for q in (v["sims_to_level"][str(lv)] for lv in levels)
        ]
        lines.append(
            f"| {label} | {v['final_best_mean']:.3g} | {v['final_best_median']:.3g} | "
            + " | ".join(cells)
            + f" | {size} |"
        )
    git = doc["git"]
    source = {"commit": git.get("commit", ""), "clean": git.get("clean")}
    line = provenance(INITIAL_DESIGN, source, doc.get("packages"))
    line = line.replace("no simulation version", "analytic problem: no simulation version applies")
    return "\n".join([*lines, "", line])
