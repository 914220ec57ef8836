"""docs/robust.md from the numbers of scripts/robust_study.py (docs/robust.json)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

DESIGNS = ("nominal", "still-air optimum", "robust optimum")


def _block(name: str, lines: list[str]) -> list[str]:
    """``lines`` between the markers of the generated block ``name`` (scripts/docblocks.py;
    ``python scripts/publish.py`` re-renders them with their provenance and STALE note)."""
    return [f"<!-- BEGIN GENERATED: {name} -->", *lines, f"<!-- END GENERATED: {name} -->"]


def _f(v: Any, digits: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def _loss_table(doc: dict) -> list[str]:
    rows = [
        "| i-loads | flights | failed | loss mean | loss σ | loss p50 | loss p95 | loss p97.5 | "
        "**loss p99** | CVaR 90 % | P(leave tolerances) | landed p99 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in DESIGNS:
        s = doc["heldout"][name]["loss"]
        rows.append(
            f"| {name} | {s['n']} | {s['failed']} | {_f(s['mean'])} | {_f(s['std'])} | "
            f"{_f(s['p50'])} | {_f(s['p95'])} | {_f(s['p975'])} | **{_f(s['p99'])}** | {_f(s['cvar90'])} | "
            f"{_f(s['p_leave_tolerances'])} | {_f(s['landed_p99'])} |"
        )
    return rows


def _output_table(doc: dict) -> list[str]:
    names = list(doc["heldout"]["nominal"]["outputs"])
    rows = ["| output | " + " | ".join(f"{d} mean / σ / p99" for d in DESIGNS) + " |"]
    rows.append("|---" * (len(DESIGNS) + 1) + "|")
    for out in names:
        cells = []
        for d in DESIGNS:
            s = doc["heldout"][d]["outputs"][out]
            cells.append(f"{_f(s['mean'])} / {_f(s['std'])} / {_f(s['p99'])}")
        rows.append(f"| `{out}` | " + " | ".join(cells) + " |")
    return rows


def _exceedance_table(doc: dict) -> list[str]:
    names = list(doc["heldout"]["nominal"]["exceedance"])
    rows = ["| exceedance | " + " | ".join(DESIGNS) + " |", "|---" * (len(DESIGNS) + 1) + "|"]
    for e in names:
        vals = [_f(doc["heldout"][d]["exceedance"][e]) for d in DESIGNS]
        rows.append(f"| {e} | " + " | ".join(vals) + " |")
    rows.append("| statuses | " + " | ".join(
        ", ".join(f"{k} {v}" for k, v in sorted(doc["heldout"][d]["statuses"].items()))
        for d in DESIGNS) + " |")  # fmt: skip
    return rows


def _verdict(doc: dict) -> str:
    still = doc["heldout"]["still-air optimum"]["loss"]
    rob = doc["heldout"]["robust optimum"]["loss"]
    d = still["p99"] - rob["p99"]
    rel = d / still["p99"] if still["p99"] else 0.0
    if d > 0:
        return (
            f"**The robust optimum beats the still-air optimum on the held-out 99 % quantile of "
            f"the loss by {d:.3g} ({100 * rel:.1f} %): {rob['p99']:.3g} against "
            f"{still['p99']:.3g}.** Its held-out CVaR 90 % is {rob['cvar90']:.3g} against "
            f"{still['cvar90']:.3g}, and {rob['failed']} of {rob['n']} flights failed against "
            f"{still['failed']}."
        )
    text = (
        f"**The robust optimum does not beat the still-air optimum on the held-out 99 % "
        f"quantile of the loss** ({rob['p99']:.3g} against {still['p99']:.3g})."
    )
    if min(rob["failed"], still["failed"]) > 0.01 * rob["n"]:
        text += (
            f" Both fail on more than 1 % of the held-out days ({rob['failed']} and "
            f"{still['failed']} of {rob['n']} flights), so both 99 % quantiles are the failure "
            f"loss ({rob['failure_loss']:.3g}, one value for the three sets: above every landed "
            "flight of any of them); the 99 % quantile cannot separate them until the twin fails "
            "on fewer than 1 % of the days (issue 9 §3). Below it the robust optimum is better: "
            f"failures {rob['failed']} against {still['failed']}, CVaR 90 % "
            f"{rob['cvar90']:.3g} against {still['cvar90']:.3g}, 97.5 % quantile "
            f"{rob['p975']:.3g} against {still['p975']:.3g}, 95 % quantile {rob['p95']:.3g} "
            f"against {still['p95']:.3g}, mean {rob['mean']:.3g} against {still['mean']:.3g}."
        )
    return text


def _compare(doc: dict) -> list[str]:
    rows = doc["surrogate_comparison"]
    if not rows:
        return ["(not run)"]
    out = [
        "| surrogate target | loop seed | best robust loss (optimisation draws) | initial-design "
        "best | held-out CVaR 90 % | held-out loss p99 | wall, s |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        h = r.get("heldout") or {}
        out.append(
            f"| `{r['target']}` | {r['seed']} | {_f(r['best_robust_loss'])} | "
            f"{_f(r['initial_best_loss'])} | {_f(h.get('cvar90'))} | {_f(h.get('p99'))} | "
            f"{r['wall_s']:.0f} |"
        )
    for target in ("loss", "stats"):
        sel = [r for r in rows if r["target"] == target]
        best = _mean([r["best_robust_loss"] for r in sel])
        held = [r["heldout"]["cvar90"] for r in sel if r.get("heldout")]
        p99 = [r["heldout"]["p99"] for r in sel if r.get("heldout")]
        hs = f"{_mean(held):.3g} | {_mean(p99):.3g}" if held else "– | –"
        out.append(f"| **`{target}` mean** | | {best:.3g} | | {hs} | |")
    return out


def _version_warning(doc: dict) -> list[str]:
    versions = doc.get("simulation_versions") or {}
    if len(set(versions.values())) <= 1:
        return []
    steps = ", ".join(f"`{k}` {v}" for k, v in sorted(versions.items()))
    return [
        "> **Caveat: the twin changed while this study ran** (work in progress on the guidance), "
        "so its steps were flown with different simulation versions: " + steps + ". The "
        "numbers show the machinery and the trend, not a like-for-like comparison; delete "
        "`runs/robust_study` and rerun the script on a fixed twin to regenerate them.",
        "",
    ]


def render(doc: dict) -> str:
    b = doc["budget"]
    opt = doc["optimisation"]
    cfg = doc["robust_config"]
    lines = [
        "# Robust i-load design",
        "",
        "Regenerate with `.venv/bin/python scripts/robust_study.py --workers "
        f"{b['workers']}` (numbers in [robust.json](robust.json); commit `{doc['commit'][:12]}`, "
        f"simulation version `{doc.get('simulation_version', '?')}`).",
        "",
        *_version_warning(doc),
        "## What `--robust N` does",
        "",
        "`python -m sbo.optimize --robust N` (or a `[robust]` table) flies every query's i-loads "
        "through N dispersion draws: draws `0 .. N-1` of `robust.seed` (common random numbers, "
        "the same N days for every query) of the default dispersion set at `robust.turbulence` "
        "(or `robust.dispersions`, a file or table; docs/dispersions.md). The loop sees one task "
        "per query, as always; an `sbo.evaluators.expansion.ExpandingEvaluator` between the loop and the "
        "evaluator (processes or Dask) expands it into N flight tasks `<query>/draw/<j>`, runs "
        "them all in parallel, stores each flight as it lands in the run `<run_id>/flights` of "
        "the same store file, and once a query's N flights are stored gives the loop their "
        "aggregate, which the loop stores as the query's record. `--resume` reads stored flights "
        "back instead of flying them (kill -9 repeats none and loses none; "
        "tests/sbo/landing/test_robust.py).",
        "",
        "The query's loss is a statistic of the per-flight landing loss "
        "(`sbo.landing.landing_objective()`): `mean`, `mean_std` (mean + k·σ), `cvar` (default, "
        "β = 0.9: the mean of the worst 10 %) or `exceedance` (the share of flights leaving the "
        "goal tolerances). **A failed flight counts as the worst case**: its loss is "
        "max(`failure_loss` = 10, the query's worst landed loss + 1); 10 is about the loss of a "
        "landing at the structural sink-rate limit, so a failure is never better than any landed "
        "flight, and the rule depends only on the query's own stored flights (deterministic, the "
        "same on resume). A query whose every flight fails is a failed query (the loop's failure "
        "policy handles it). With N = 1 and `twin.Dispersions.none()` the robust loss equals the "
        "still-air objective bit for bit.",
        "",
        "## Budget",
        "",
        f"* optimisation draws: N = {b['robust']}, seed {b['draw_seed']}, turbulence "
        f"`{b['turbulence']}` (full MIL-spec), default dispersion set; statistic "
        f"`{cfg['statistic']}` β = {cfg['beta']}, surrogate target `{cfg['surrogate']}`;",
        f"* both optimisations: `--initial {b['initial']} --iterations {b['iterations']} "
        f"--workers {b['workers']} --seed 0` (default tuning and search);",
        f"* held-out: {b['heldout']} draws of seed {b['heldout_seed']} (never used in the "
        "optimisation) per i-load set, `python -m sbo.montecarlo --seed "
        f"{b['heldout_seed']} --n {b['heldout']} --turbulence {b['turbulence']}`.",
        "",
        *_block(
            "robust-runs",
            [
                "| run | evaluations | flights | wall, s | best loss | stop |",
                "|---|---|---|---|---|---|",
                f"| still air | {opt['still']['n_evaluations']} | {opt['still']['n_evaluations']} | "
                f"{opt['still']['wall_s']:.0f} | {_f(opt['still']['best']['loss'])} (one still-air "
                f"flight) | {opt['still']['stop_reason']} |",
                f"| robust | {opt['robust']['n_evaluations']} | "
                f"{opt['robust']['n_evaluations'] * b['robust']} | {opt['robust']['wall_s']:.0f} | "
                f"{_f(opt['robust']['best']['loss'])} (CVaR over the N draws) | "
                f"{opt['robust']['stop_reason']} |",
            ],
        ),
        "",
        "## Held-out comparison",
        "",
        *_block(
            "robust-heldout",
            [
                _verdict(doc),
                "",
                "Per-flight landing loss (failures at the worst-case loss, column `failed`):",
                "",
                *_loss_table(doc),
            ],
        ),
        "",
        "Touchdown outputs over the landed flights (`sbo.landing.montecarlo` summary):",
        "",
        *_block("robust-outputs", _output_table(doc)),
        "",
        "Exceedance probabilities (`sbo.landing.montecarlo` summary):",
        "",
        *_block("robust-exceedance", _exceedance_table(doc)),
        "",
        "## Surrogate target (`robust.surrogate`)",
        "",
        "`loss` (default): the network learns the scalar robust loss. `stats`: it learns the "
        "robust loss and, as auxiliary outputs of the same network, the mean and σ of every "
        "landing output over the landed flights (weight 0 in the objective: the search and the "
        "ranking use the robust loss). Same draws, budget "
        f"`--robust {b['compare_n']} --initial {b['compare_initial']} --iterations "
        f"{b['compare_iterations']}`, loop seeds {b['compare_seeds']}, held-out "
        f"{b['compare_heldout']} draws of seed {b['heldout_seed']}:",
        "",
        *_block("robust-surrogate", [*_compare(doc), "", *_choice(doc)]),
        "",
    ]
    return "\n".join(lines)


def _mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else float("nan")


def _choice(doc: dict) -> list[str]:
    """The measured comparison of the surrogate targets in words (from the rows, not fixed)."""
    rows = doc["surrogate_comparison"]
    if not rows:
        return ["Choice: `loss` is the default (the comparison was not run)."]
    by = {t: [r for r in rows if r["target"] == t] for t in ("loss", "stats")}
    opt = {t: _mean([r["best_robust_loss"] for r in v]) for t, v in by.items()}
    held = {
        t: _mean([r["heldout"]["cvar90"] for r in v if r.get("heldout")]) for t, v in by.items()
    }
    stuck = {
        t: sum(r["best_robust_loss"] >= r["initial_best_loss"] for r in v) for t, v in by.items()
    }
    n = len(by["loss"])
    better_opt = "loss" if opt["loss"] <= opt["stats"] else "stats"
    better_held = "loss" if held["loss"] <= held["stats"] else "stats"
    text = (
        f"Measured over {n} loop seeds: on the optimisation draws `{better_opt}` finds the lower "
        f"robust loss (mean {opt['loss']:.3g} with `loss`, {opt['stats']:.3g} with `stats`); "
        f"on the held-out draws `{better_held}`'s optimum has the lower CVaR 90 % "
        f"({held['loss']:.3g} against {held['stats']:.3g}). `loss` did not improve on its "
        f"initial design's best in {stuck['loss']} of {n} seeds, `stats` in {stuck['stats']} "
        f"of {n}."
    )
    if better_opt != better_held:
        text += (
            f" The two disagree: what `{better_opt}` gains on the "
            f"{doc['budget'].get('compare_n', 'N')} optimisation draws it loses on new days, so "
            "on this budget the optimiser fits the draws it is given (a larger N, or fresh draws "
            "for the final pick, is the cure to try)."
        )
    if better_opt == better_held == "loss":
        text += " Choice: `loss` stays the default: it is ahead on both."
    elif better_opt == better_held == "stats":
        text += (
            f" `stats` is ahead on both here. The default stays `loss` for now: {n} loop seeds "
            "are few, and the order of the two has changed between runs of this study (on "
            "earlier twin versions `loss` found the lower robust loss on the optimisation "
            'draws); `robust.surrogate = "stats"` selects the other, and a comparison over '
            "more seeds is the open step."
        )
    else:
        text += (
            " Choice: `loss` stays the default; the scalar target needs no assumption about how "
            "the output statistics combine into the tail statistic."
        )
    text += (
        " The third option of issue 9 (per-flight outputs with the draw as an input) is not "
        "implemented."
    )
    return [text]


if __name__ == "__main__":
    path = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/robust.json")
    print(render(json.loads(path.read_text())))
