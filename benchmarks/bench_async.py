"""Whole-run throughput of asynchronous proposals (``--async``) on the real landing problem.

One optimisation run, design and queries together, timed from the loop's start to its end
(lane start-up included, interpreter start-up not), in three set-ups side by side, repeated
A B C A B C:

* ``sync, 1 worker``: the synchronous loop, one simulation at a time;
* ``sync, 2 workers``: the design's flights in parallel, then one query at a time;
* ``async N, 2 workers``: the same design, then N proposals computed at once (``--async N``;
  ``--lanes 2,3`` measures N = 2 and 3).

Each row: wall s, simulations (flown; ALIP-screened candidates apart), simulations per second,
the ratio to ``sync, 1 worker`` (goal: >= 1.8 with 2 workers) and the best loss: the result per
simulation, against the synchronous run (one seed per repetition: a direction; the comparison
study measures quality over seeds). Writes ``--json`` with provenance.

Usage: ``python benchmarks/bench_async.py [--method ensemble] [--initial 27] [--iterations 60]
[--reps 2] [--seed 5] [--json FILE]`` (the machine should be otherwise idle: the ratio is
a share of its 2 cores)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

SYNC = (("sync, 1 worker", 1, 1), ("sync, 2 workers", 2, 1))


def setups(lanes: list[int]) -> tuple[tuple[str, int, int], ...]:
    """The synchronous set-ups and one ``async N, 2 workers`` per N of ``lanes``."""
    return SYNC + tuple((f"async {n}, 2 workers", 2, n) for n in lanes)


def one_run(method: str, n_initial: int, iterations: int, seed: int, workers: int, lanes: int):
    """Time one run on a fresh in-memory store; its figures."""
    from sbo.config import LoopConfig, StopConfig
    from sbo.evaluators import make_evaluator
    from sbo.landing import LandingProblem
    from sbo.methods import make_method

    problem = LandingProblem()
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)  # every run its full budget
    cfg = LoopConfig(n_initial=n_initial, max_iterations=iterations, seed=seed, stop=stop)
    ev = make_evaluator(workers)
    try:
        loop = make_method(method, problem, config=cfg, evaluator=ev, lanes=lanes)
        t0 = time.perf_counter()
        res = loop.run()
        wall = time.perf_counter() - t0
    finally:
        ev.close()
    return {
        "wall_s": wall,
        "simulations": res.n_evaluations,
        "screened": res.n_screened,
        "iterations": res.iterations,
        "best_loss": None if res.best is None else res.best.loss,
        "stop_reason": res.stop_reason,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="ensemble", choices=("ensemble", "surrogate"))
    ap.add_argument("--initial", type=int, default=27, help="Sobol design points (+ nominal)")
    ap.add_argument("--iterations", type=int, default=60, help="queries after the design")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--seed", type=int, default=5, help="loop seed of the first repetition")
    ap.add_argument("--json", type=Path, help="write the figures here")
    ap.add_argument("--lanes", default="2", help="comma list of --async N to measure (default 2)")
    args = ap.parse_args()
    set_ups = setups([int(n) for n in args.lanes.split(",")])

    from sbo.numerics import pin_kernels

    pin_kernels()
    import torch

    from sbo.provenance import environment
    from twin.version import source_state

    print(
        f"# bench_async ({args.method}, {args.initial} + nominal design, {args.iterations} queries)"
    )
    load_start = os.getloadavg()[0]
    print(f"torch {torch.__version__}; load average at start {load_start:.2f}\n")
    runs: dict[str, list[dict]] = {name: [] for name, _, _ in set_ups}
    for rep in range(args.reps):
        for name, workers, lanes in set_ups:
            r = one_run(args.method, args.initial, args.iterations, args.seed + rep, workers, lanes)
            r["seed"] = args.seed + rep
            runs[name].append(r)
            print(f"  rep {rep} {name}: {r['wall_s']:.1f} s, {r['simulations']} simulations")
    base = statistics.median(r["simulations"] / r["wall_s"] for r in runs[set_ups[0][0]])
    print("\n| set-up | wall s (median) | simulations | simulations / s | ratio | goal >= 1.8 "
          "| best loss by seed |")  # fmt: skip
    print("|---|---:|---:|---:|---:|:---:|---|")
    rows = []
    for name, workers, lanes in set_ups:
        rs = runs[name]
        rate = statistics.median(r["simulations"] / r["wall_s"] for r in rs)
        ratio = rate / base
        goal = "" if workers == 1 else ("yes" if ratio >= 1.8 else "no")
        best = ", ".join(f"{r['seed']}: {r['best_loss']:.4g}" for r in rs)
        wall = statistics.median(r["wall_s"] for r in rs)
        sims = statistics.median(r["simulations"] for r in rs)
        print(f"| {name} | {wall:.1f} | {sims:.0f} | {rate:.3f} | {ratio:.2f} | {goal} | {best} |")
        rows.append({"setup": name, "workers": workers, "lanes": lanes, "runs": rs,
                     "simulations_per_s": rate, "ratio": ratio})  # fmt: skip
    if args.json:
        out = {
            "method": args.method,
            "n_initial": args.initial,
            "iterations": args.iterations,
            "reps": args.reps,
            "rows": rows,
            "load_average": {"start": load_start, "end": os.getloadavg()[0]},
            "command": "python benchmarks/bench_async.py "
            + f"--method {args.method} --initial {args.initial} --iterations {args.iterations} "
            + f"--reps {args.reps} --seed {args.seed} --lanes {args.lanes} --json {args.json}",
            "source": source_state(),
            "packages": environment()["packages"],
            "environment": {k: v for k, v in environment().items() if k != "packages"},
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
