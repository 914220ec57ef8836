"""ALIP solve time and feasible share over Sobol-sampled in-bounds i-load sets.

Run: ``python benchmarks/bench_alip.py [--n 200] [--seed 0]``. Prints a table; goal: median
solve time ≤ 20 ms for the sets that solve. Sets that fail early (no junction, speedbrake
authority) stop in a fraction of that, so the median over all sets is given separately.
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
    times, solved, reasons = [], [], collections.Counter()
    for il in alip.ILoads.sobol(args.n, args.seed):
        t0 = time.perf_counter()
        try:
            alip.solve(il)
            reasons["solved"] += 1
            ok = True
        except alip.InfeasibleILoads as exc:
            reasons[exc.condition] += 1
            ok = False
        times.append(time.perf_counter() - t0)
        solved.append(ok)
    ms = np.array(times) * 1e3
    ok_ms, bad_ms = ms[np.array(solved)], ms[~np.array(solved)]
    print(f"ALIP over {args.n} Sobol i-load sets (seed {args.seed})")
    print(f"| {'metric':<28} | {'value':>10} |")
    print(f"|{'-' * 30}|{'-' * 12}|")
    print(f"| {'median, all sets (ms)':<28} | {statistics.median(ms):>10.1f} |")
    print(f"| {'p90, all sets (ms)':<28} | {np.percentile(ms, 90):>10.1f} |")
    if ok_ms.size:
        print(f"| {'median, solved sets (ms)':<28} | {statistics.median(ok_ms):>10.1f} |")
        print(f"| {'p90, solved sets (ms)':<28} | {np.percentile(ok_ms, 90):>10.1f} |")
    if bad_ms.size:
        print(f"| {'median, infeasible (ms)':<28} | {statistics.median(bad_ms):>10.1f} |")
    print(f"| {'share feasible':<28} | {reasons['solved'] / args.n:>10.1%} |")
    for cond, count in sorted(reasons.items()):
        if cond != "solved":
            print(f"| {'infeasible: ' + cond:<28} | {count / args.n:>10.1%} |")


if __name__ == "__main__":
    main()
