"""ALIP solve time and feasible share over Sobol-sampled in-bounds i-load sets.

Run: ``python benchmarks/bench_alip.py [--n 200] [--seed 0]``. Prints a table; goal: median
solve time ≤ 20 ms.
"""

from __future__ import annotations

import argparse
import collections
import statistics
import time

import numpy as np

import alip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    alip.solve(alip.ILoads.nominal())  # build the casadi functions once (not timed)
    times, reasons = [], collections.Counter()
    for il in alip.ILoads.sobol(args.n, args.seed):
        t0 = time.perf_counter()
        try:
            alip.solve(il)
            reasons["solved"] += 1
        except alip.InfeasibleILoads as exc:
            reasons[exc.condition] += 1
        times.append(time.perf_counter() - t0)
    ms = np.array(times) * 1e3
    print(f"ALIP over {args.n} Sobol i-load sets (seed {args.seed})")
    print(f"| {'metric':<28} | {'value':>10} |")
    print(f"|{'-' * 30}|{'-' * 12}|")
    print(f"| {'median solve time (ms)':<28} | {statistics.median(ms):>10.1f} |")
    print(f"| {'p90 solve time (ms)':<28} | {np.percentile(ms, 90):>10.1f} |")
    print(f"| {'share feasible':<28} | {reasons['solved'] / args.n:>10.1%} |")
    for cond, count in sorted(reasons.items()):
        if cond != "solved":
            print(f"| {'infeasible: ' + cond:<28} | {count / args.n:>10.1%} |")


if __name__ == "__main__":
    main()
