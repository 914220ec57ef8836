"""`make demo` over several seeds: the main job's result as a distribution, not one run.

The same optimisation run can end differently on another seed (and, before the kernels were
pinned, on another machine: docs/determinism.md), so the README quotes the main job over seeds.
Each seed runs ``python -m sbo.optimize --workers W --seed K --out <out>/seed<K> --quiet``
(the demo's command plus ``--seed``) in its own process; a seed whose ``results.json`` exists
is read, not run again (a killed study resumes by seed; ``--force`` re-runs). The JSON
(``docs/results/demo_seeds.json``) holds per seed the best and nominal loss, the iterations,
simulations, screened candidates, stop reason and wall time, and the commit, simulation version
and package versions of the runs; ``scripts/publish.py`` renders the README row from it.

    python scripts/demo_seeds.py --seeds 0-4 --workers 2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
OUT_JSON = ROOT / "docs" / "results" / "demo_seeds.json"


def parse_seeds(text: str) -> list[int]:
    """``"0-4"`` or ``"0,2,5"`` -> the seeds (each 0 .. 2**31 - 1)."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        seeds += list(range(int(lo), int(hi or lo) + 1))
    if not seeds or min(seeds) < 0 or max(seeds) >= 2**31:
        raise ValueError(f"--seeds: give seeds in 0 .. 2**31 - 1, got {text!r}")
    return seeds


def run_seed(seed: int, workers: int, out: Path, force: bool) -> dict[str, Any]:
    """One seed's demo run (or its stored result): the row of the JSON."""
    run_dir = out / f"seed{seed}"
    results = run_dir / "results.json"
    wall = None
    if force or not results.exists():
        cmd = [sys.executable, "-m", "sbo.optimize", "--workers", str(workers), "--seed",
               str(seed), "--out", str(run_dir), "--quiet", "--overwrite"]  # fmt: skip
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT)
        wall = time.perf_counter() - t0
    r = json.loads(results.read_text())
    return {
        "seed": seed,
        "best_loss": r["best"]["loss"],
        "nominal_loss": r["nominal"]["loss"],
        "iterations": r["iterations"],
        "n_initial": r["n_initial"],
        "n_evaluations": r["n_evaluations"],
        "n_screened": r.get("n_screened", 0),
        "n_failed": r["n_failed"],
        "stop_reason": r["stop_reason"],
        "wall_s": wall,
        "environment": r["environment"],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-4 or 0,3 (default 0-4)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes per run (2)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "demo-seeds", help="runs root")
    ap.add_argument("--json", type=Path, default=OUT_JSON, help="output JSON")
    ap.add_argument("--force", action="store_true", help="re-run seeds already done")
    args = ap.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as exc:
        print(f"demo_seeds: {exc}", file=sys.stderr)
        return 2
    rows = [run_seed(s, args.workers, args.out, args.force) for s in seeds]
    envs = {json.dumps(r.pop("environment"), sort_keys=True) for r in rows}
    if len(envs) != 1:
        print("demo_seeds: the seeds ran on different commits or packages", file=sys.stderr)
        return 1
    env = json.loads(envs.pop())
    doc = {
        "command": "python -m sbo.optimize --workers "
        f"{args.workers} --seed K --out runs/demo-seeds/seedK",
        "seeds": rows,
        "commit": env.get("commit"),
        "clean": env.get("clean"),
        "simulation_version": env.get("simulation_version"),
        "python": env.get("python"),
        "packages": env.get("packages"),
        "kernels": env.get("kernels"),
    }
    args.json.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {args.json} ({len(rows)} seeds)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
