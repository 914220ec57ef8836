"""Sample efficiency: the surrogate loop against Sobol search, BoTorch GP and CMA-ES.

Run (the study in docs/benchmarks.md)::

    python benchmarks/bench_sample_efficiency.py                       # landing problem, 5 seeds
    python benchmarks/bench_sample_efficiency.py --problem landing-like --initial 100 \\
        --iterations 20 --seeds 3 --no-figures                         # quick analytic run

Protocol (every method gets the same initial data and the same query budget). Per seed, in one
store file (``--out``/store.sqlite, one run ``seed<k>`` per seed):

1. the nominal and the scrambled-Sobol initial design of ``--initial`` points are evaluated once
   (by :class:`sbo.Loop`, keys ``nominal``/``initial/*``, ``--workers`` processes) and shared by
   every method: the dominant cost is paid once per seed;
2. ours: :class:`sbo.Loop` runs ``--iterations`` surrogate iterations (keys ``iter/*``) with the
   product's default LoopConfig (including its failure policy) except that the goal and no-improvement stops are disabled so
   every method gets the same budget (a loop that stops because its proposal repeats keeps its
   best, flat);
3. every baseline continues from the same initial records for the same budget, one query per
   iteration, keys ``baseline/<method>/*``, source ``baseline``: the product's ``--method``
   (:func:`sbo.methods.make_method`) with every stop but the budget disabled.

Then curves (best loss so far against queries after the initial design) are computed from the
stored records and summarised (``benchmarks/curves.py``): best loss after k queries mean ±
std over seeds, the paper's speed-up at the level Sobol search reaches after ``--n-speedup``
queries, the final loss reduction against the nominal, and wall time per method (proposal +
simulation, excluding the shared initial design). Results go to ``--out``/sample_efficiency.json
and, unless ``--no-figures``, to docs/figures/sample_efficiency.{json,csv,png}
(scripts/sample_efficiency_figures.py). A re-run with ``--resume`` reuses every stored evaluation.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from curves import curves_from_records, summarize  # noqa: E402

from sbo.config import (  # noqa: E402
    FAILURE_POLICIES,
    LoopConfig,
    SearchConfig,
    StopConfig,
    TuningConfig,
    to_dict,
)
from sbo.methods import make_method  # noqa: E402
from sbo.methods.surrogate import Loop  # noqa: E402
from sbo.store.keys import ITERATION_PREFIX, NOMINAL, baseline_prefix, initial_key  # noqa: E402
from sbo.store.store import Store, fingerprint_of  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
METHODS = ("ours", "sobol", "botorch", "cmaes")


def build_problem(name: str) -> Any:
    """``landing`` (i-loads -> ALIP -> twin) or an analytic problem of :mod:`sbo.problems`."""
    if name == "landing":
        from sbo.landing import LandingProblem

        return LandingProblem()
    from sbo.landing.standin import get_problem

    return get_problem(name)


def loop_config(args: argparse.Namespace, seed: int) -> LoopConfig:
    """The product's LoopConfig with the benchmark's sizes; goal/no-improvement stops off."""
    base = LoopConfig()
    return base.replace(
        n_initial=args.initial,
        max_iterations=args.iterations,
        seed=seed,
        failure_policy=args.failure_policy,
        tuning=TuningConfig(
            **{**base.tuning.__dict__, **({} if args.trials is None else {"n_trials": args.trials})}
        ),
        search=SearchConfig(
            **{
                **base.search.__dict__,
                **({} if args.starts is None else {"starts": args.starts}),
                **({} if args.steps is None else {"steps": args.steps}),
            }
        ),
        stop=StopConfig(tolerances=None, patience=0, repeat_tol=base.stop.repeat_tol),
    )


def baseline_config(args: argparse.Namespace, seed: int) -> LoopConfig:
    """The loop's configuration for a baseline: the budget is its only stop."""
    return loop_config(args, seed).replace(
        stop=StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    )


def baseline_options(name: str, args: argparse.Namespace) -> dict[str, Any]:
    """``[method]`` options of one baseline (its seed is derived from the run's by
    :func:`sbo.methods.make_method`: Sobol search continues the initial design's sequence)."""
    if name == "sobol":
        return {}
    if name == "botorch":
        return {"failure_policy": args.gp_failure_policy}
    if name == "cmaes":
        return {"sigma0": args.sigma0}
    raise ValueError(f"unknown method {name!r}")


def _initial_done(loop: Loop) -> bool:
    keys = {r.key for r in loop.records}
    return NOMINAL in keys and all(initial_key(j) in keys for j in range(loop.config.n_initial))


def _drive(loop: Any, evaluator: Any, initial: bool) -> None:
    """Ask/evaluate/tell a method through its initial design (initial=True) or to its end."""
    while not (initial and _initial_done(loop)):
        tasks = loop.ask()
        if not tasks:
            return
        for task, outcome in evaluator.run(loop.problem, tasks):
            loop.tell(task, outcome)


def run_seed(args, problem, objective, store_path: Path, seed: int, evaluator, log) -> dict:
    """Initial design, ours and every baseline for one seed; wall times per method."""
    fp = fingerprint_of(
        problem,
        objective=objective.to_dict(),
        n_initial=args.initial,
        failure_policy=args.failure_policy,
        **(problem.fingerprint_extra() if hasattr(problem, "fingerprint_extra") else {}),
    )
    walls: dict[str, float] = {}
    with Store(store_path, run_id=f"seed{seed}", fingerprint=fp) as store:
        stored = store.get_meta("bench/wall_s", {}) or {}
        loop = Loop(problem, objective, loop_config(args, seed), store=store)

        def wall(name: str, t0: float, n_before: int) -> float:
            # on --resume: a phase that simulated nothing new keeps its stored time (a replay
            # re-derives proposals, which is not the method's cost); otherwise time is added
            if len(store) == n_before and name in stored:
                return stored[name]
            return stored.get(name, 0.0) + (time.perf_counter() - t0)

        t0, n0 = time.perf_counter(), len(store)
        _drive(loop, evaluator, initial=True)
        walls["initial"] = wall("initial", t0, n0)
        log(f"seed {seed}: initial design ({args.initial} + nominal) {walls['initial']:.1f} s")
        for m in args.methods:
            t0, n0 = time.perf_counter(), len(store)
            if m == "ours":
                _drive(loop, evaluator, initial=False)
            else:
                cfg, opts = baseline_config(args, seed), baseline_options(m, args)
                method = make_method(m, problem, objective, cfg, options=opts, store=store)
                _drive(method, evaluator, initial=False)
            walls[m] = wall(m, t0, n0)
            store.put_meta("bench/wall_s", {**stored, **walls})
            log(f"seed {seed}: {m:<8} {walls[m]:8.1f} s")
        records = store.records()
    sims = {
        m: sum(r.wall_s for r in records if r.key.startswith(p))
        for m, p in (("ours", ITERATION_PREFIX), *((b, baseline_prefix(b)) for b in METHODS[1:]))
    }
    res = curves_from_records(records, objective, args.iterations, args.methods)
    res["wall_s"] = walls
    res["simulate_s"] = sims
    res["stop_reason"] = loop.stop_reason
    return res


def _fmt(x: float | None, spec: str = ".4f") -> str:
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def table(summary: dict, per_seed: list[dict], methods: list[str]) -> str:
    """The Markdown result table."""
    ks, n = summary["ks"], summary["n"]
    head = [
        "method",
        *[f"best@{k}" for k in ks],
        f"q→Sobol@{n} (mean curve)",
        "speed-up",
        "per-seed speed-up (median, reached)",
        "final / initial best",
        "seeds best",
        "reduction vs nominal",
        "random-search queries to the same level",
        "failed queries",
        "wall s/seed (median)",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in methods:
        e = summary["methods"][m]
        cells = [m]
        cells += [f"{_fmt(e['best_at'][k]['mean'])} ± {_fmt(e['best_at'][k]['std'])}" for k in ks]
        sp = e.get("speedup_mean_curve", {})
        q = sp.get("q_method")
        cells.append(f"{'—' if q is None else q} (Sobol: {sp.get('q_reference')})")
        cells.append(_fmt(sp.get("ratio"), ".1f") + "×" if sp.get("ratio") else "—")
        ps = e.get("speedup_per_seed", {})
        cells.append(f"{_fmt(ps.get('median'), '.1f')}× ({ps.get('reached')}/{len(per_seed)})")
        rel = e["relative_final"]
        cells.append(f"{_fmt(rel['mean'], '.3f')} ± {_fmt(rel['std'], '.3f')}")
        cells.append(f"{e['wins']}/{len(per_seed)}")
        red = e["reduction_vs_nominal"]
        cells.append(f"{_fmt(red['mean'], '.1f')} ± {_fmt(red['std'], '.1f')} %")
        rs = e.get("random_search_equivalent")
        if rs is None:
            cells.append("—")
        elif rs["queries"] is None:
            cells.append(f"> {rs['n']} (0/{rs['n']} samples)")
        else:
            cells.append(f"{rs['queries']:.0f} ({rs['hits']}/{rs['n']} samples)")
        failed = sum(s["n_failed"][m] for s in per_seed)
        cells.append(f"{failed}/{sum(s['n_queries'][m] for s in per_seed)}")
        walls = sorted(s["wall_s"].get(m, math.nan) for s in per_seed)
        cells.append(_fmt(float(np.median(walls)), ".1f"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def load_figures_module():
    """scripts/sample_efficiency_figures.py as a module (scripts/ is not a package)."""
    path = ROOT / "scripts" / "sample_efficiency_figures.py"
    spec = importlib.util.spec_from_file_location("sample_efficiency_figures", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--problem", default="landing", help="landing | landing-like | quadratic | ...")
    p.add_argument("--seeds", type=int, default=5, help="repetitions (seeds 0..N-1)")
    p.add_argument("--initial", type=int, default=400, help="Sobol initial-design size")
    p.add_argument("--iterations", type=int, default=30, help="queries per method after it")
    p.add_argument(
        "--methods", default=",".join(METHODS), help="comma list of " + ",".join(METHODS)
    )
    p.add_argument("--workers", type=int, default=2, help="processes evaluating the simulations")
    p.add_argument(
        "--failure-policy",
        default=LoopConfig().failure_policy,
        choices=FAILURE_POLICIES,
        help=f"the loop's failure policy (default: the product's, {LoopConfig().failure_policy})",
    )
    p.add_argument(
        "--gp-failure-policy",
        default="penalty",
        choices=("exclude", "penalty"),
        help="BoTorch GP: failed points get the worst observed loss (penalty) or are excluded",
    )
    p.add_argument("--sigma0", type=float, default=0.05, help="CMA-ES step size (unit cube)")
    p.add_argument("--trials", type=int, default=None, help="override Optuna trials of ours")
    p.add_argument("--starts", type=int, default=None, help="override search starts of ours")
    p.add_argument("--steps", type=int, default=None, help="override search steps of ours")
    p.add_argument("--n-speedup", type=int, default=30, help="Sobol horizon of the speed-up level")
    p.add_argument(
        "--out", default=None, help="directory (default runs/sample_efficiency/<problem>)"
    )
    p.add_argument("--resume", action="store_true", help="reuse the store in --out")
    p.add_argument("--figures", default=str(ROOT / "docs" / "figures"), help="figure directory")
    p.add_argument("--no-figures", action="store_true", help="do not write docs/figures")
    p.add_argument(
        "--figure-name", default="sample_efficiency", help="stem of the figure/CSV/JSON files"
    )
    p.add_argument(
        "--from-json",
        default=None,
        help="re-summarise a finished study's sample_efficiency.json (no simulation)",
    )
    args = p.parse_args(argv)
    names = {m.strip() for m in args.methods.split(",") if m.strip()}
    # "ours" runs first: a Loop built on a run that already holds baseline records would count
    # them in its best record (see docs/benchmarks.md, "Known limitations")
    args.methods = [m for m in METHODS if m in names]
    unknown = sorted(names - set(METHODS))
    if unknown or not args.methods:
        p.error(f"--methods: unknown {unknown}; known {METHODS}")
    if args.seeds < 1 or args.initial < 2 or args.iterations < 1:
        p.error("--seeds >= 1, --initial >= 2 and --iterations >= 1 are required")
    args.out = Path(args.out or ROOT / "runs" / "sample_efficiency" / args.problem)
    return args


def run_study(args: argparse.Namespace, argv: list[str] | None) -> dict[str, Any]:
    """Run every seed (initial design, ours, baselines) and return the results mapping."""
    from sbo.evaluators import make_evaluator

    problem = build_problem(args.problem)
    objective = problem.default_objective()
    store_path = args.out / "store.sqlite"
    if store_path.exists() and not args.resume:
        for f in args.out.glob("store.sqlite*"):
            f.unlink() if f.is_file() else shutil.rmtree(f)
    args.out.mkdir(parents=True, exist_ok=True)

    def log(msg: str) -> None:
        print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)

    git_start = _git_state()  # the code the workers import; compared with the end below
    t_all = time.perf_counter()
    per_seed = []
    with make_evaluator(workers=args.workers) as evaluator:
        for seed in range(args.seeds):
            per_seed.append(run_seed(args, problem, objective, store_path, seed, evaluator, log))
    results = {
        "command": "python benchmarks/bench_sample_efficiency.py "
        + " ".join(sys.argv[1:] if argv is None else argv),
        "problem": args.problem,
        "seeds": list(range(args.seeds)),
        "n_initial": args.initial,
        "iterations": args.iterations,
        "methods": args.methods,
        "failure_policy": args.failure_policy,
        "gp_failure_policy": args.gp_failure_policy,
        "sigma0": args.sigma0,
        "n_speedup": args.n_speedup,
        "loop_config": {k: v for k, v in to_dict(loop_config(args, 0)).items() if k != "seed"},
        "wall_s_total": time.perf_counter() - t_all,
        "per_seed": per_seed,
        "store": str(store_path),
        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "git": git_start,
        "git_end": _git_state(),
    }
    return json.loads(json.dumps(results, default=_json_default, allow_nan=True))


def report(results: dict[str, Any]) -> dict[str, Any]:
    """(Re)compute the summary from the per-seed curves, print the tables; results + summary."""
    per_seed, methods = results["per_seed"], results["methods"]
    curves = {m: np.asarray([s["curves"][m] for s in per_seed], dtype=float) for m in methods}
    results["summary"] = summarize(
        curves,
        [s["nominal_loss"] for s in per_seed],
        reference="sobol",
        n=results.get("n_speedup", 30),
        random_losses=[v for s in per_seed for v in s["sobol_losses"]],
    )
    print(
        f"Sample efficiency on {results['problem']!r}: {len(per_seed)} seeds × "
        f"({results['n_initial']} initial + {results['iterations']} queries per method); "
        f"total wall {results['wall_s_total']:.0f} s; git {results['git']['commit'][:10]}"
        + (" (dirty)" if results["git"]["dirty"] else "")
    )
    if results.get("git_end") and results["git_end"] != results["git"]:
        print(f"WARNING: the checkout changed during the study (end: {results['git_end']})")
    print(
        f"initial best loss {np.mean([s['initial_best'] for s in per_seed]):.4f}, nominal "
        f"{np.mean([s['nominal_loss'] for s in per_seed]):.4f} (mean over seeds)\n"
    )
    print(table(results["summary"], per_seed, methods))
    fracs = list(next(iter(results["summary"]["methods"].values()))["to_fraction"])
    print(
        "\nqueries to bring the loss down to f × each seed's initial best: median over seeds "
        "(misses count as budget + 1; '>' = lower bound), seeds that got there\n"
    )
    print("| method | " + " | ".join(f"f = {f}" for f in fracs) + " |")
    print("|" + "---|" * (len(fracs) + 1))
    for m in methods:
        cells = []
        for f in fracs:
            t = results["summary"]["methods"][m]["to_fraction"][f]
            mark = ">" if t["median_censored"] else ""
            med = results["iterations"] if t["median_censored"] else t["median"]
            cells.append(f"{mark}{med:g} ({t['reached']}/{len(per_seed)})")
        print(f"| {m} | " + " | ".join(cells) + " |")
    rnd = results["summary"].get("random_to_fraction")
    if rnd:
        cells = []
        for f in fracs:
            qs = rnd[f]["queries"]
            cells.append(
                f"{rnd[f]['median']:.0f}"
                if rnd[f]["median"] is not None
                else f"> {rnd[f]['n_samples']} ({sum(q is None for q in qs)} levels unsampled)"
            )
        print("| i.i.d. random search: expected 1/p (median) | " + " | ".join(cells) + " |")
    print("\nfinal best loss per seed (bold: lowest, if below the initial best):\n")
    print("| seed | initial best | " + " | ".join(methods) + " |")
    print("|" + "---|" * (len(methods) + 2))
    for seed, sd in zip(results["seeds"], per_seed, strict=True):
        finals = [sd["curves"][m][-1] for m in methods]
        lo = min(finals)
        cells = [
            f"**{v:.4f}**" if v == lo and v < sd["initial_best"] else f"{v:.4f}" for v in finals
        ]
        print(f"| {seed} | {sd['initial_best']:.4f} | " + " | ".join(cells) + " |")
    return results


def main(argv: list[str] | None = None) -> dict:
    args = parse_args(argv)
    if args.from_json:
        results = json.loads(Path(args.from_json).read_text())
    else:
        results = run_study(args, argv)
    results = report(results)
    text = json.dumps(results, indent=1, allow_nan=True)
    if not args.from_json:
        (args.out / "sample_efficiency.json").write_text(text)
    if not args.no_figures:
        figs = load_figures_module()
        written = figs.write_all(json.loads(text), Path(args.figures), args.figure_name)
        print("\nwrote " + ", ".join(str(p) for p in written))
    return results


def _git_state() -> dict[str, Any]:
    """Commit of the checkout and whether the simulation code differs from it."""
    import subprocess

    def git(*a: str) -> str:
        try:
            return subprocess.run(
                ["git", *a], cwd=ROOT, capture_output=True, text=True, timeout=10
            ).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    return {
        "commit": git("rev-parse", "HEAD"),
        "dirty": git("status", "--short", "--", "alip", "twin", "aircraft", "sbo").splitlines(),
    }


def _json_default(o: Any) -> Any:
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    if hasattr(o, "__dataclass_fields__"):
        return o.__dict__
    raise TypeError(f"not JSON-serialisable: {type(o).__name__}")


if __name__ == "__main__":
    main()
