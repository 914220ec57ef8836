"""Benchmark of the SBO engine: per-iteration overhead and evaluation throughput.

* Overhead: train a fresh surrogate + run the batch input search (100 starts x 500 steps) on
  400 and 500 points of the 13-input, 3-output ``landing-like`` problem; median of ``--reps``.
  Goal: <= 2 s per iteration on 2 cores.
* Throughput: evaluations per second of a problem that sleeps ``--delay`` s per call
  (a stand-in for a simulation), serially and with 2 worker processes. Goal: >= 1.8x.
  ``--landing`` measures the real landing problem (ALIP + twin) instead.

Usage: ``python benchmarks/bench_sbo.py [--reps 5] [--delay 0.1] [--tasks 40] [--landing] [--no-tuned]``
(portable kernels as in ``sbo.optimize``; ``SBO_KERNELS=native`` in front: the CPU's own, to
measure their cost side by side, docs/determinism.md)
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np


def overhead(n_points: int, reps: int, hyper=None) -> dict[str, float]:
    from sbo.config import LoopConfig
    from sbo.landing.standin import LandingLike
    from sbo.models.surrogate import Surrogate
    from sbo.search.input_search import InputSearch, sobol

    cfg = LoopConfig()
    p = LandingLike()
    X = sobol(n_points, p.bounds, 0)
    Y = np.array([p.f(x) for x in X])
    obj = p.default_objective()
    train, search, cpu = [], [], []
    for r in range(reps):
        c0, t0 = time.process_time(), time.perf_counter()
        s = Surrogate(hyper or cfg.hyper, cfg.train).fit(X, Y, seed=r)
        t1 = time.perf_counter()
        InputSearch(cfg.search).run(s, obj, p.bounds, seed=r, exclude=X)
        t2, c2 = time.perf_counter(), time.process_time()
        train.append(t1 - t0)
        search.append(t2 - t1)
        cpu.append(c2 - c0)
    return {
        "train_s": statistics.median(train),
        "search_s": statistics.median(search),
        "cpu_s": statistics.median(cpu),
    }


def throughput(problem, workers: int, n_tasks: int) -> float:
    from sbo.evaluators import Task, make_evaluator
    from sbo.search.input_search import sobol
    from sbo.store.keys import initial_key

    X = sobol(n_tasks, problem.bounds, 1)
    tasks = [Task(initial_key(i), tuple(x)) for i, x in enumerate(X)]
    ev = make_evaluator(workers=workers)
    try:
        list(ev.run(problem, tasks[:workers]))  # warm-up: start workers, ship the problem
        t0 = time.perf_counter()
        n = sum(1 for _ in ev.run(problem, tasks))
        return n / (time.perf_counter() - t0)
    finally:
        ev.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--delay", type=float, default=0.1, help="sleep per evaluation, s")
    ap.add_argument("--tasks", type=int, default=40)
    ap.add_argument("--landing", action="store_true", help="throughput of the real landing problem")
    ap.add_argument(
        "--no-tuned",
        dest="tuned",
        action="store_false",
        help="skip the rows with Optuna-tuned hyper-parameters (saves ~1 min)",
    )
    args = ap.parse_args()

    from sbo.numerics import kernel_state, pin_kernels

    pin_kernels()  # the product's kernels; SBO_KERNELS=native measures the CPU's own
    import torch

    print(f"# bench_sbo  (torch {torch.__version__}, intra-op threads in fit/search: 1)")
    torch.zeros(1).add_(1)  # dispatch once, so the state below is the effective one
    print(f"kernels: {kernel_state()}")
    print("\n## per-iteration overhead (13 inputs, 3 outputs; median of", args.reps, "runs)\n")
    print("CPU s = process CPU time of train + search: the wall time on an otherwise idle core.")
    print(f"Load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores.\n")
    print("| points | network | train s | search s (100 x 500) | total s | CPU s | goal <= 2 s |")
    print("|---:|---|---:|---:|---:|---:|:---:|")
    rows = [(n, "default", None) for n in (400, 500)]
    if args.tuned:
        from sbo.config import LoopConfig
        from sbo.landing.standin import LandingLike
        from sbo.models.tuning import tune
        from sbo.search.input_search import sobol

        p, cfg = LandingLike(), LoopConfig()
        X = sobol(400, p.bounds, 0)
        t = tune(X, np.array([p.f(x) for x in X]), 0, cfg.tuning, cfg.train)
        h = t.hyper
        label = f"tuned {h.n_layers}x{h.width}, batch {h.batch_size} (study {t.wall_s:.0f} s)"
        rows += [(n, label, h) for n in (400, 500)]
    for n, label, hyper in rows:
        o = overhead(n, args.reps, hyper)
        tot = o["train_s"] + o["search_s"]
        ok = "yes" if min(tot, o["cpu_s"]) <= 2.0 else "no"
        print(
            f"| {n} | {label} | {o['train_s']:.2f} | {o['search_s']:.2f} | {tot:.2f} "
            f"| {o['cpu_s']:.2f} | {ok} |"
        )

    if args.landing:
        from sbo.landing import LandingProblem

        problem, label = LandingProblem(), "landing (ALIP + twin)"
    else:
        from sbo.landing.standin import LandingLike

        problem, label = LandingLike(delay_s=args.delay), f"landing-like, {args.delay} s sleep"
    print(f"\n## evaluation throughput ({label}; {args.tasks} tasks)\n")
    print("| workers | evaluations / s | speed-up | goal >= 1.8x |")
    print("|---:|---:|---:|:---:|")
    base = throughput(problem, 1, args.tasks)
    print(f"| 1 | {base:.2f} | 1.00 | |")
    two = throughput(problem, 2, args.tasks)
    print(f"| 2 | {two:.2f} | {two / base:.2f} | {'yes' if two / base >= 1.8 else 'no'} |")


if __name__ == "__main__":
    main()
