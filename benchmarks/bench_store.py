"""Persistence and execution overhead: Store writes/s and evaluator throughput, 1 vs 2 workers.

Usage::

    .venv/bin/python benchmarks/bench_store.py [--tasks 24] [--json]

Prints (1) durable ``Store.add`` rate (WAL, ``synchronous=FULL``), (2) per-task overhead of the
process pool with an instant simulation, (3) evaluations/s with 1 and 2 persistent workers for
simulations of 0.1, 0.2 and 0.3 s (sleeping, so the figure isolates the evaluator's own cost),
with the speed-up ratio; medians of ``--repeats`` runs.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from sbo.evaluators import ProcessEvaluator, SerialEvaluator, Task
from sbo.problems.analytic import Quadratic
from sbo.store.store import EvaluationRecord, Store


def store_rate(n: int = 300) -> float:
    with tempfile.TemporaryDirectory() as d, Store(Path(d) / "s.sqlite") as s:
        t0 = time.perf_counter()
        for i in range(n):
            s.add(
                EvaluationRecord(
                    f"k{i}", "default", 0, "surrogate", 0, (i, 0.5) * 7, (1.0,) * 3, "ok", "", 0.1
                )
            )
        return n / (time.perf_counter() - t0)


def throughput(workers: int, delay_s: float, tasks: int) -> float:
    problem = Quadratic(delay_s=delay_s)  # importable, so workers can unpickle it
    batch = [Task(f"t{i}", (i / tasks, 0.5)) for i in range(tasks)]
    ev = ProcessEvaluator(workers, timeout_s=60) if workers else SerialEvaluator()
    with ev:
        list(ev.run(problem, batch[: max(workers, 1)]))  # start workers, ship the problem
        t0 = time.perf_counter()
        n = sum(1 for _ in ev.run(problem, batch))
        return n / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tasks", type=int, default=24)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    med = statistics.median
    res: dict = {"store_adds_per_s": med(store_rate() for _ in range(args.repeats))}
    inst = med(throughput(1, 0.0, 200) for _ in range(args.repeats))
    res["pool_overhead_ms_per_task"] = 1e3 / inst
    res["throughput"] = []
    for delay in (0.1, 0.2, 0.3):
        one = med(throughput(1, delay, args.tasks) for _ in range(args.repeats))
        two = med(throughput(2, delay, args.tasks) for _ in range(args.repeats))
        res["throughput"].append({"sim_s": delay, "w1": one, "w2": two, "ratio": two / one})
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"durable Store.add: {res['store_adds_per_s']:.0f} records/s")
    print(
        f"process-pool overhead: {res['pool_overhead_ms_per_task']:.2f} ms/task (instant simulation)"
    )
    print(f"\n{'sim s':>6} {'1 worker ev/s':>14} {'2 workers ev/s':>15} {'ratio':>6}")
    for row in res["throughput"]:
        print(f"{row['sim_s']:>6.1f} {row['w1']:>14.2f} {row['w2']:>15.2f} {row['ratio']:>6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
