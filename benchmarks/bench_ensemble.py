"""Ensemble method cost: seconds per iteration vs torch threads, and its effect on busy simulations.

Usage: ``python benchmarks/bench_ensemble.py [--n-train 130] [--flights 60] [--problem landing]``
(run by hand; prints two tables, the numbers of docs/ensemble.md "Cores").

1. **Per iteration**: one proposal of ``--method ensemble`` (train the K members together, the
   feasibility classifier when some points failed, the multi-start search, the batch pick) on
   ``--n-train`` evaluated points of the 13-input ``landing-like`` problem, for q = 1 and 4 and
   torch threads 1 and 2; median of ``--repeats`` proposals, wall and process CPU seconds.
2. **Simulations with training alongside**: ``--flights`` flights of ``--problem`` (default the
   landing problem: ALIP + JSBSim twin, ~0.3 s each) on 2 worker processes, alone and while the
   main process trains and searches the ensemble back to back (threads 1 and 2): flights/s and the
   slowdown of the simulations, and how long a proposal takes meanwhile.
"""

from __future__ import annotations

import argparse
import os
import statistics
import threading
import time

os.environ.setdefault("JSBSIM_DEBUG", "0")

import numpy as np  # noqa: E402

from sbo.config import LoopConfig, StopConfig  # noqa: E402
from sbo.evaluators import make_evaluator  # noqa: E402
from sbo.evaluators.base import Task  # noqa: E402
from sbo.landing.standin import LandingLike  # noqa: E402
from sbo.methods.ensemble import EnsembleMethod, EnsembleOptions  # noqa: E402


def method_with_data(n_train: int, batch: int, threads: int) -> EnsembleMethod:
    """An ensemble method whose store holds the nominal + ``n_train - 1`` Sobol points."""
    p = LandingLike()
    stop = StopConfig(tolerances=None, patience=0, repeat_tol=0.0)
    cfg = LoopConfig(n_initial=n_train - 1, max_iterations=1, seed=0, stop=stop)
    opts = EnsembleOptions.from_mapping({"batch": batch, "threads": threads})
    m = EnsembleMethod(p, config=cfg, options=opts)
    for t in m.ask():
        m.tell(t, p.evaluate(np.asarray(t.x)))
    return m


def per_iteration(n_train: int, repeats: int) -> None:
    print(f"\n1. one proposal at {n_train} training points, d = 13 (median of {repeats})")
    print("| q | torch threads | wall s / iteration | CPU s / iteration | train s | search s |")
    print("|---|---|---|---|---|---|")
    for batch in (1, 4):
        for threads in (1, 2):
            m = method_with_data(n_train, batch, threads)
            m.propose_batch(0)  # warm-up (first Adam step imports torch._dynamo)
            walls, cpus, tr, se = [], [], [], []
            for _ in range(repeats):
                t0, c0 = time.perf_counter(), time.process_time()
                _, stats = m.propose_batch(0)
                walls.append(time.perf_counter() - t0)
                cpus.append(time.process_time() - c0)
                tr.append(sum(s["train_s"] for s in stats))
                se.append(sum(s["search_s"] for s in stats))
            med = statistics.median
            print(
                f"| {batch} | {threads} | {med(walls):.2f} | {med(cpus):.2f} | {med(tr):.2f} "
                f"| {med(se):.2f} |"
            )


def build(problem: str):
    if problem == "landing":
        from sbo.landing import build_landing_problem

        return build_landing_problem()
    from sbo.landing.standin import get_problem

    return get_problem(problem)


def flights_per_s(problem, tasks: list[Task], evaluator) -> float:
    t0 = time.perf_counter()
    for _ in evaluator.run(problem, tasks):
        pass
    return len(tasks) / (time.perf_counter() - t0)


def with_training(problem_name: str, n_flights: int, n_train: int) -> None:
    problem = build(problem_name)
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(problem.bounds, float).T
    nominal = np.asarray(getattr(problem, "nominal", (lo + hi) / 2), float)
    tasks = [  # flights next to the nominal (they fly: much of the box is ALIP-infeasible)
        Task(key=f"b/{i}", x=tuple(np.clip(nominal + 0.01 * (hi - lo) * rng.standard_normal(len(lo)), lo, hi)))
        for i in range(n_flights)
    ]  # fmt: skip
    ok = sum(problem.evaluate(np.asarray(t.x)).status == "ok" for t in tasks[:4])
    print(f"\n2. {n_flights} flights of {problem_name} on 2 workers, with the ensemble training")
    print(f"(of the first 4 flights {ok} succeed)")
    print("| main process | flights/s | simulation slowdown | proposals meanwhile | s / proposal |")
    print("|---|---|---|---|---|")
    with make_evaluator(workers=2) as ev:
        flights_per_s(problem, tasks[:2], ev)  # start the workers
        alone = flights_per_s(problem, tasks, ev)
        print(f"| idle | {alone:.2f} | 1.00 | - | - |")
        for threads in (1, 2):
            m = method_with_data(n_train, 1, threads)
            m.propose_batch(0)
            done, times = threading.Event(), []

            def train_loop(m=m, done=done, times=times) -> None:
                while not done.is_set():
                    t0 = time.perf_counter()
                    m.propose_batch(0)
                    times.append(time.perf_counter() - t0)

            th = threading.Thread(target=train_loop)
            th.start()
            rate = flights_per_s(problem, tasks, ev)
            done.set()
            th.join()
            print(
                f"| ensemble, {threads} thread(s) | {rate:.2f} | {alone / rate:.2f} | {len(times)} "
                f"| {statistics.median(times):.2f} |"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-train", type=int, default=130)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--flights", type=int, default=60)
    ap.add_argument("--problem", default="landing")
    args = ap.parse_args()
    print(f"cores: {os.cpu_count()}, load average: {os.getloadavg()[0]:.2f}")
    if args.repeats > 0:
        per_iteration(args.n_train, args.repeats)
    with_training(args.problem, args.flights, args.n_train)


if __name__ == "__main__":
    main()
