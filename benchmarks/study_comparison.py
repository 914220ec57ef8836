"""Every optimiser of the product on the same footing: two protocols, many seeds, one JSON.

Every method runs through the product's own code (:func:`sbo.methods.make_method`: the loop's
initial design, store, evaluator and resume), so what is compared is what a user gets from
``python -m sbo.optimize --method NAME``. Per problem, protocol and seed one run in one store
(``--out``/<problem>-<protocol>.sqlite, run ``seed<k>``): the shared initial data (nominal + Sobol
design, keys ``nominal``/``initial/*``) is simulated once and every method continues from it
under its own keys (``iter/*`` for the surrogate, ``baseline/<method>/*``), with the goal,
no-improvement and repeat stops off so that every method gets the whole budget.

Protocols (issue 10; a candidate the problem's screen rejects is no query):

* ``paper``: the shared design of ``--paper-initial`` (400) points + the nominal, then
  ``--paper-budget`` (30) queries; levels are counted in queries after the design.
* ``scratch``: a small shared design, 2 (d + 1) simulations in all (the nominal + 2d + 1 Sobol
  points: 28 for d = 13), then ``--scratch-budget`` (100) queries; levels are counted in
  **total simulations** (design + queries; a level the design already reaches costs the design).

The budget counts queries: a batch method (``ensemble-q4``: ``--method ensemble --batch 4``, see
:data:`VARIANTS`) runs budget / q iterations of q queries. Each method's start time is kept in the
store's metadata (``study/start_utc``) so that ``benchmarks/plot_wallclock.py`` can plot the best
loss against wall-clock time from the stored records' times.

Writes ``--json`` (default docs/results/comparison.json)::

    {"protocols": {"paper": {"problem", "budget", "seeds", "levels", "methods": {name: {
        "queries_to_level": {level: median}, "reached": {level: "k/S"},
        "final_best_loss_mean", "final_best_loss_std", "overhead_s_per_query", "wall_s",
        "curve_mean", "curve_std", "settings"}}}, "scratch": {...}},
     "problems": {problem: {"paper": {...}, "scratch": {...}}},   # every problem studied
     "per_seed": {problem: {protocol: [{"seed", "n_initial_data", "methods": {name: {"curve",
        "n_failed", "n_screened", "wall_s", "overhead_s_per_query", "settings"}}}]}},
     "problem_sets": {problem: {seed: "tuning" | "evaluation" | "undeclared"}},
     "git": {"commit", "clean", "dirty"}, "simulation_version", "command", "date_utc"}

Studies of disjoint seeds (``--seed-list``, e.g. two processes) are combined by
``benchmarks/merge_comparison.py`` from their ``per_seed`` blocks. A (problem, seed) of the
tuning set (``benchmarks/problem_sets.py``: where defaults were chosen) is refused (exit 2)
unless ``--allow-tuning-set``. ``protocols`` holds the first ``--problems`` entry (the landing
problem in the full study). Medians count a seed that missed a level as budget + 1 (then the
median is a lower bound, reported as ``">N"``). Smoke run (analytic problems, tiny budgets)::

    python benchmarks/study_comparison.py --problems landing-like-failing,ackley10 --seeds 2 \\
        --paper-initial 40 --paper-budget 4 --scratch-budget 8 --trials 2 --starts 16 \\
        --steps 60 --fast-acq --allow-tuning-set --out runs/study_smoke \\
        --json runs/study_smoke/comparison.json
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from curves import best_so_far, queries_to_reach  # noqa: E402
from problem_sets import membership, tuning_refusal  # noqa: E402
from testfunctions import STUDY_PROBLEMS  # noqa: E402

from sbo.config import LoopConfig, SearchConfig, StopConfig, TuningConfig  # noqa: E402
from sbo.methods import METHODS, make_method  # noqa: E402
from sbo.store.keys import NOMINAL, initial_index, is_screen_key  # noqa: E402
from sbo.store.store import Store, fingerprint_of  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: study names that are a method with options: name -> (method, options)
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "ensemble-q4": ("ensemble", {"batch": 4}),
    "ensemble-adaptive": ("ensemble", {"initial_rule": "adaptive"}),  # its extra design: queries
}
DEFAULT_METHODS = [m for m in METHODS if m != "botorch-exclude"] + ["ensemble-q4"]
LANDING_LEVELS = (0.3, 0.15, 0.1, 0.05)
FAST_ACQ = {"num_restarts": 2, "raw_samples": 64, "maxiter": 30}
PROTOCOLS = ("paper", "scratch")


def build_problem(name: str) -> Any:
    if name == "landing":
        from sbo.landing import LandingProblem

        return LandingProblem()
    if name in STUDY_PROBLEMS:
        return STUDY_PROBLEMS[name]()
    from sbo.landing.standin import get_problem

    return get_problem(name)


def levels_of(problem: Any, name: str) -> tuple[float, ...]:
    return tuple(getattr(problem, "levels", ())) or LANDING_LEVELS


#: CMA-ES-resample step size per protocol, from measured sweeps (docs/benchmarks.md, "CMA-ES
#: step size"): a local refinement around the best of 400 points vs. a search from 28 points
CMAES_SIGMA0 = {"paper": 0.05, "scratch": 0.2}


def method_options(name: str, args: argparse.Namespace, protocol: str) -> dict[str, Any]:
    opts: dict[str, Any] = dict(VARIANTS[name][1]) if name in VARIANTS else {}
    if name == "cmaes-resample":
        opts["sigma0"] = CMAES_SIGMA0[protocol]
    if args.fast_acq and name.startswith("botorch"):
        opts.update(FAST_ACQ, **({"mc_samples": 32} if name == "botorch-composite" else {}))
    for item in args.option:  # NAME:KEY=VALUE
        m, _, kv = item.partition(":")
        k, _, v = kv.partition("=")
        if m == name:
            opts[k] = json.loads(v)
    return opts


def loop_config(args: argparse.Namespace, n_initial: int, budget: int, seed: int) -> LoopConfig:
    base = LoopConfig()
    tuning = base.tuning if args.trials is None else TuningConfig(n_trials=args.trials)
    search = SearchConfig(
        starts=args.starts or base.search.starts, steps=args.steps or base.search.steps
    )
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    return base.replace(
        n_initial=n_initial,
        max_iterations=budget,
        seed=seed,
        tuning=tuning,
        search=search,
        stop=stop,
    )


def split_records(records: list, n_initial: int) -> tuple[list, list]:
    """(shared design, the rest as queries) of a method's key-ordered records.

    The shared design is the nominal and the first ``n_initial`` design points; the queries are
    a grown design's extra points (the adaptive rule's: they use query budget) and then the
    method's own queries. Screened-out candidates (no simulation) are neither.
    """
    init, extra, queries = [], [], []
    for r in (r for r in records if not is_screen_key(r.key)):
        j = initial_index(r.key)
        if r.key == NOMINAL or (j is not None and j < n_initial):
            init.append(r)
        elif j is not None:
            extra.append(r)
        else:
            queries.append(r)
    return init, extra + queries


def run_seed(problem, pname, protocol, n_initial, budget, seed, args, evaluator, log) -> dict:
    """One seed of one protocol: the shared design, then every method; curves and times."""
    objective = problem.default_objective()
    extra = problem.fingerprint_extra() if hasattr(problem, "fingerprint_extra") else {}
    fp = fingerprint_of(problem, objective=objective.to_dict(), n_initial=n_initial, **extra)
    path = args.out / f"{pname}-{protocol}.sqlite"
    out: dict[str, Any] = {"seed": seed, "methods": {}}
    with Store(path, run_id=f"seed{seed}", fingerprint=fp) as store:
        walls = store.get_meta("study/wall_s", {}) or {}
        starts = store.get_meta("study/start_utc", {}) or {}
        for name in args.methods:
            opts = method_options(name, args, protocol)
            q = int(opts.get("batch", 1))  # the budget counts queries
            cfg = loop_config(args, n_initial, budget // q, seed)
            method = make_method(
                VARIANTS.get(name, (name,))[0], problem, objective, cfg, options=opts,
                store=store, evaluator=evaluator,
            )  # fmt: skip
            n0, t0, t0_utc = len(store), time.perf_counter(), time.time()
            res = method.run()
            if len(store) > n0 or name not in walls:  # a pure replay keeps the stored time
                walls[name] = walls.get(name, 0.0) + time.perf_counter() - t0
                store.put_meta("study/wall_s", walls)
            if len(store) > n0 and name not in starts:  # (a resumed method keeps its start)
                starts[name] = t0_utc
                store.put_meta("study/start_utc", starts)
            init, queries = split_records(method.records, n_initial)
            init_best = min((method.loss(r) for r in init), default=math.inf)
            curve = best_so_far(init_best, [method.loss(r) for r in queries][:budget], budget)
            sim_s = sum(r.wall_s for r in queries)
            out["n_initial_data"] = len(init)
            out["methods"][name] = {
                "curve": curve.tolist(),
                "n_failed": sum(not r.ok for r in queries),
                "n_screened": sum(is_screen_key(r.key) for r in method.records),
                "wall_s": walls[name],
                "overhead_s_per_query": max(walls[name] - sim_s, 0.0) / max(len(queries), 1),
                "settings": res.method,
            }
            log(f"{pname} {protocol} seed {seed}: {name:<20} best {curve[-1]:.4g}")
    return out


def _median_to_level(counts: list[int | None], miss: int) -> tuple[Any, str]:
    vals = sorted(miss if c is None else c for c in counts)
    med = float(np.median(vals))
    reached = sum(c is not None for c in counts)
    censored = med >= miss
    return (f">{miss - 1}" if censored else med), f"{reached}/{len(counts)}"


def summarize(per_seed: list[dict], protocol: str, levels, budget: int, problem: str) -> dict:
    """The issue's per-protocol block from the per-seed curves."""
    methods = {}
    for name in per_seed[0]["methods"]:
        curves = np.asarray([s["methods"][name]["curve"] for s in per_seed], dtype=float)
        finals = curves[:, -1]
        q_to, reached = {}, {}
        for lv in levels:
            counts = []
            for s, c in zip(per_seed, curves, strict=True):
                q = queries_to_reach(c, lv)
                if q is not None and protocol == "scratch":
                    q = s["n_initial_data"] + q  # total simulations (design + queries)
                counts.append(q)
            miss = budget + 1 + (per_seed[0]["n_initial_data"] if protocol == "scratch" else 0)
            q_to[str(lv)], reached[str(lv)] = _median_to_level(counts, miss)
        std = curves.std(axis=0, ddof=1) if len(curves) > 1 else np.zeros(curves.shape[1])
        methods[name] = {
            "queries_to_level": q_to,
            "reached": reached,
            "final_best_loss_mean": float(finals.mean()),
            "final_best_loss_std": float(finals.std(ddof=1)) if len(finals) > 1 else 0.0,
            "overhead_s_per_query": float(
                np.median([s["methods"][name]["overhead_s_per_query"] for s in per_seed])
            ),
            "wall_s": float(np.median([s["methods"][name]["wall_s"] for s in per_seed])),
            "failed_queries": int(sum(s["methods"][name]["n_failed"] for s in per_seed)),
            "curve_mean": curves.mean(axis=0).tolist(),
            "curve_std": std.tolist(),
            "settings": per_seed[0]["methods"][name]["settings"],
        }
    unit = "total simulations" if protocol == "scratch" else "queries after the design"
    return {
        "problem": problem,
        "budget": budget,
        "n_initial_data": per_seed[0]["n_initial_data"],
        "seeds": [s["seed"] for s in per_seed],
        "levels": list(levels),
        "level_unit": unit,
        "methods": methods,
    }


def git_state() -> dict[str, Any]:
    def git(*a: str) -> str:
        try:
            r = subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True, timeout=10)
            return r.stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    dirty = git("status", "--porcelain").splitlines()
    return {"commit": git("rev-parse", "HEAD"), "clean": not dirty, "dirty": dirty}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a = p.add_argument
    a("--problems", default="landing,ackley10,styblinski-tang10", help="comma list")
    a("--protocols", default="paper,scratch")
    a("--seeds", type=int, default=10)
    a("--analytic-seeds", type=int, default=None, help="seeds of the non-landing problems")
    a(
        "--seed-list",
        type=parse_seed_list,
        default=None,
        help="seeds to run, e.g. 5-9 or 0,3 (overrides the counts)",
    )
    known = [*METHODS, *VARIANTS]
    a("--methods", default=",".join(DEFAULT_METHODS), help="comma list of " + ",".join(known))
    a("--paper-initial", type=int, default=400)
    a("--paper-budget", type=int, default=30)
    a("--scratch-budget", type=int, default=100)
    a("--trials", type=int, default=None, help="surrogate: Optuna trials (default: product's)")
    a("--starts", type=int, default=None)
    a("--steps", type=int, default=None)
    a("--workers", type=int, default=2)
    a("--fast-acq", action="store_true", help="small BoTorch acquisition optimisation (smoke)")
    a("--allow-tuning-set", action="store_true", help="run (problem, seed)s of the tuning set")
    a("--option", action="append", default=[], help="METHOD:KEY=JSON, e.g. cmaes:sigma0=0.1")
    a("--out", default=str(ROOT / "runs" / "study"), help="store directory")
    a("--json", default=str(ROOT / "docs" / "results" / "comparison.json"))
    args = p.parse_args(argv)
    args.problems = [s for s in args.problems.split(",") if s]
    args.protocols = [s for s in args.protocols.split(",") if s]
    args.methods = [s for s in args.methods.split(",") if s]
    bad = sorted(set(args.methods) - set(known)) + sorted(set(args.protocols) - set(PROTOCOLS))
    if bad:
        p.error(f"unknown method/protocol {bad}")
    analytic = args.seeds if args.analytic_seeds is None else args.analytic_seeds
    args.runs = {  # problem -> its seeds; benchmarks/problem_sets.py declares which set each is
        n: args.seed_list or list(range(args.seeds if n == "landing" else analytic))
        for n in args.problems
    }
    if (msg := tuning_refusal(args.runs)) and not args.allow_tuning_set:
        p.exit(2, f"study: {msg}\n")
    hebos = [m for m in args.methods if m.startswith("hebo")]
    if hebos:
        from sbo.methods.baselines.hebo_search import hebo_available

        if not hebo_available():
            print(f"study: HEBO not installed, {', '.join(hebos)} left out", file=sys.stderr)
            args.methods = [m for m in args.methods if m not in hebos]
    args.out = Path(args.out)
    return args


def parse_seed_list(text: str) -> list[int]:
    """``"5-9"`` -> [5, 6, 7, 8, 9]; ``"0,3,7-8"`` -> [0, 3, 7, 8] (argparse type)."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        if not lo.isdigit() or not (hi or lo).isdigit() or int(hi or lo) < int(lo):
            raise argparse.ArgumentTypeError(
                f"bad seed list {text!r}: use seeds >= 0 and ranges lo-hi, e.g. 5-9 or 0,3,7-8"
            )
        seeds.extend(range(int(lo), int(hi or lo) + 1))
    return sorted(set(seeds))


def main(argv: list[str] | None = None) -> dict:
    from sbo.evaluators import make_evaluator
    from sbo.numerics import pin_kernels

    pin_kernels()  # before any torch computation: the same kernels on every machine

    args = parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    def log(msg: str) -> None:
        print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)

    git0, t0 = git_state(), time.perf_counter()
    by_problem: dict[str, dict] = {}
    raw: dict[str, dict] = {}  # per-seed blocks, so that studies of disjoint seeds can be merged
    sim_version = None
    with make_evaluator(workers=args.workers) as evaluator:
        for pname in args.problems:
            problem = build_problem(pname)
            if pname == "landing":
                from sbo.landing import simulation_version

                sim_version = simulation_version()
            d, seed_list = len(problem.input_names), args.runs[pname]
            by_problem[pname], raw[pname] = {}, {}
            for protocol in args.protocols:
                n_init, budget = (
                    (args.paper_initial, args.paper_budget)
                    if protocol == "paper"
                    else (2 * (d + 1) - 1, args.scratch_budget)  # + the nominal = 2 (d + 1)
                )
                per_seed = [
                    run_seed(problem, pname, protocol, n_init, budget, s, args, evaluator, log)
                    for s in seed_list
                ]
                raw[pname][protocol] = per_seed
                levels = levels_of(problem, pname)
                by_problem[pname][protocol] = summarize(per_seed, protocol, levels, budget, pname)
    first = args.problems[0]
    results = {
        "protocols": by_problem[first],
        "problems": by_problem,
        "per_seed": raw,
        "problem_sets": membership(args.runs),  # each (problem, seed): tuning/evaluation/undeclared
        "git": git0,
        "git_end": git_state(),
        "simulation_version": sim_version,
        "command": "python benchmarks/study_comparison.py " + " ".join(argv or sys.argv[1:]),
        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "wall_s_total": time.perf_counter() - t0,
    }
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(results, indent=1, allow_nan=True) + "\n")
    print_tables(results)
    return results


def print_tables(results: dict) -> None:
    for pname, protos in results["problems"].items():
        for protocol, block in protos.items():
            lv = block["levels"]
            print(
                f"\n{pname} / {protocol}: {block['n_initial_data']} initial + {block['budget']} "
                f"queries, seeds {len(block['seeds'])}; to level in {block['level_unit']}"
            )
            head = ["method", *[f"to {v}" for v in lv], "final best", "overhead s/q", "failed"]
            print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
            for m, e in block["methods"].items():
                cells = [f"{e['queries_to_level'][str(v)]} ({e['reached'][str(v)]})" for v in lv]
                fin = f"{e['final_best_loss_mean']:.4g} ± {e['final_best_loss_std']:.2g}"
                row = [m, *cells, fin, f"{e['overhead_s_per_query']:.2f}", str(e["failed_queries"])]
                print("| " + " | ".join(row) + " |")
    g = results["git"]
    print(f"\ngit {g['commit'][:10]} clean={g['clean']}")


if __name__ == "__main__":
    main()
