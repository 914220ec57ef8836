"""Monte Carlo speed: dispersion set-up cost per flight, and flights/s with 1 and 2 workers.

Usage: ``python benchmarks/bench_montecarlo.py [--flights 200] [--turbulence moderate]``.
Goals: set-up (draw + flight inputs + sensor-noise table) <= 5 % of a flight; 2 workers
>= 1.8x one. Prints a table.

Throughput is the steady state of a run: each evaluator first flies a warm-up batch (two
flights per worker, draws after the timed ones), so the worker processes' start and imports
(once per run, reported on their own line) do not count against the flights.
"""

from __future__ import annotations

import os
import time

from cli_common import OneLineParser, positive_int
from twin.disturbances import TURBULENCE_LEVELS

os.environ.setdefault("JSBSIM_DEBUG", "0")


def main() -> None:
    ap = OneLineParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flights", type=positive_int, default=200, help="timed flights (>= 1)")
    ap.add_argument("--turbulence", default="moderate", choices=tuple(TURBULENCE_LEVELS))
    args = ap.parse_args()

    import alip
    import twin
    from sbo.evaluators import make_evaluator
    from sbo.evaluators.base import Task
    from sbo.landing.dispersed import DispersedFlight
    from twin.dispersions import Dispersions, flight_inputs
    from twin.runway import Runway
    from twin.sensor_model import SensorModel

    ref = alip.solve(alip.ILoads.nominal())
    d = Dispersions.default(args.turbulence)
    t0 = time.perf_counter()
    for i in range(1000):
        _, dist = flight_inputs(d.draw(0, i), twin.Vehicle(), ref.touchdown.time_s)
        if dist.sensors is not None:
            SensorModel(dist.sensors, 3000)
    setup_s = (time.perf_counter() - t0) / 1000
    problem = DispersedFlight.montecarlo(ref, twin.Vehicle(), d, 0, args.flights, Runway())
    tasks = [Task(f"mc/{i:06d}", problem.vector(i)) for i in range(args.flights)]
    rates, start_s, flight_s = {}, {}, None
    for workers in (1, 2):
        n = args.flights
        warm = [Task(f"mc/{i:06d}", problem.vector(i)) for i in range(n, n + 2 * workers)]
        t0 = time.perf_counter()
        ev = make_evaluator(workers)
        try:
            list(ev.run(problem, warm))
            start_s[workers] = time.perf_counter() - t0
            t0 = time.perf_counter()
            outs = list(ev.run(problem, tasks))
            wall = time.perf_counter() - t0
        finally:
            ev.close()
        rates[workers] = len(outs) / wall
        if workers == 1:
            flight_s = wall / len(outs)
    print(f"Monte Carlo, {args.flights} flights, {args.turbulence} turbulence")
    print("| metric | value | goal |")
    print("|---|---:|---|")
    print(f"| dispersion set-up per flight | {setup_s * 1e3:.2f} ms | |")
    print(f"| flight (1 worker) | {flight_s * 1e3:.0f} ms | |")
    print(f"| set-up / flight | {100 * setup_s / flight_s:.2f} % | <= 5 % |")
    print(f"| start + warm-up batch, 1 / 2 workers | {start_s[1]:.2f} / {start_s[2]:.2f} s | |")
    print(f"| flights/s, 1 worker | {rates[1]:.1f} | |")
    print(f"| flights/s, 2 workers | {rates[2]:.1f} ({rates[2] / rates[1]:.2f}x) | >= 1.8x |")


if __name__ == "__main__":
    main()
