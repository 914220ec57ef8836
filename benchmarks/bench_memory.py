"""Memory over many consecutive digital-twin flights in one process (RSS must stay flat).

Flies ``--flights`` landings (default 1,000) with ``twin.fly``, cycling through a few ALIP
references and turbulence seeds, and samples the resident set size every ``--every`` flights.
Prints a table, the growth after warm-up and the least-squares slope, and optionally JSON.

Usage::

    .venv/bin/python benchmarks/bench_memory.py [--flights 1000] [--every 50] [--json]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import sys
import time

import numpy as np


def rss_mib() -> float:
    """Resident set size of this process, MiB (from /proc, no dependency)."""
    with open(f"/proc/{os.getpid()}/statm") as fh:
        pages = int(fh.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def references() -> list:
    """A handful of distinct, feasible ALIP references (nominal and small perturbations)."""
    import alip

    nominal = alip.ILoads.nominal().to_dict()
    variants = [{}, {"qbar_ref_psf": 300.0}, {"v_land_keas": 190.0}, {"h_flare_ft": 2100.0}]
    refs = []
    for change in variants:
        try:
            refs.append(alip.solve(alip.ILoads.from_dict({**nominal, **change})))
        except alip.InfeasibleILoads:
            continue
    return refs


def measure(flights: int, every: int) -> dict:
    """Fly ``flights`` times; RSS samples and summary numbers."""
    import twin

    refs = references()
    samples: list[tuple[int, float]] = [(0, rss_mib())]
    statuses: dict[str, int] = {}
    t0 = time.perf_counter()
    for i in range(1, flights + 1):
        dist = twin.Disturbances(turbulence="light", seed=i) if i % 2 else twin.Disturbances()
        td = twin.fly(refs[i % len(refs)], disturbances=dist)
        statuses[td.status] = statuses.get(td.status, 0) + 1
        del td
        if i % every == 0 or i == flights:
            gc.collect()
            samples.append((i, rss_mib()))
    wall = time.perf_counter() - t0
    n = np.array([s[0] for s in samples], dtype=float)
    r = np.array([s[1] for s in samples])
    warm = n >= min(100, flights // 10)  # after warm-up (caches, JIT-like first-use allocations)
    slope = float(np.polyfit(n[warm], r[warm], 1)[0]) if warm.sum() >= 2 else float("nan")
    first_warm = float(r[warm][0]) if warm.any() else float(r[0])
    return {
        "flights": flights,
        "wall_s": wall,
        "s_per_flight": wall / flights,
        "samples": samples,
        "rss_start_mib": float(r[0]),
        "rss_warm_mib": first_warm,
        "rss_end_mib": float(r[-1]),
        "rss_peak_mib": float(r.max()),
        "growth_after_warmup_mib": float(r[-1] - first_warm),
        "slope_kib_per_flight": slope * 1024,
        "statuses": statuses,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--flights", type=int, default=1000)
    p.add_argument("--every", type=int, default=50)
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    args = p.parse_args(argv)
    if args.flights < 1 or args.every < 1:
        p.error("--flights and --every must be >= 1")
    res = measure(args.flights, args.every)
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"{'flights':>8} {'RSS MiB':>9}")
    for i, mib in res["samples"]:
        print(f"{i:>8} {mib:>9.1f}")
    print(
        f"\n{res['flights']} flights in {res['wall_s']:.0f} s ({res['s_per_flight']:.3f} s/flight); "
        f"statuses {res['statuses']}\n"
        f"RSS start {res['rss_start_mib']:.1f} MiB, after warm-up {res['rss_warm_mib']:.1f} MiB, "
        f"end {res['rss_end_mib']:.1f} MiB, peak {res['rss_peak_mib']:.1f} MiB\n"
        f"growth after warm-up {res['growth_after_warmup_mib']:+.1f} MiB, "
        f"slope {res['slope_kib_per_flight']:+.2f} KiB/flight"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
