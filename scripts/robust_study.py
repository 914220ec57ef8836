"""Regenerate docs/robust.md and docs/robust.json: still-air vs robust i-load design, held out.

1. ``python -m sbo.optimize`` still air, and ``python -m sbo.optimize --robust N`` (draws
   ``0 .. N-1`` of seed ``--draw-seed``), with the same loop budget and seed;
2. the nominal i-loads, the still-air optimum and the robust optimum, each flown through the
   same **held-out** draws (``python -m sbo.montecarlo --seed HELDOUT``; a seed the optimiser
   never used): mean, sigma, 99 % quantile of the per-flight landing loss and of every output,
   and the exceedance probabilities;
3. the surrogate-target comparison behind ``robust.surrogate``: ``loss`` vs ``stats`` on a
   smaller budget over a few loop seeds, scored by the robust loss found and on held-out draws.

Every step runs the real command lines in subprocesses and resumes what a previous call of this
script left (``--resume``), so an interrupted study continues. Usage::

    .venv/bin/python scripts/robust_study.py --workers 2            # the numbers in docs/robust.md
    .venv/bin/python scripts/robust_study.py --workers 2 --quick    # a smoke run (minutes)
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sbo.landing.montecarlo.summary import OUTPUTS as MONTECARLO_OUTPUTS  # noqa: E402
from sbo.landing.robust_config import RobustConfig  # noqa: E402
from sbo.landing.spec import LANDING_OUTPUTS, LANDING_TOLERANCES, landing_objective  # noqa: E402
from sbo.problems.protocol import Outcome  # noqa: E402
from sbo.problems.robust import flight_losses, statistic_of  # noqa: E402
from twin.version import source_state  # noqa: E402

ENV = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
MC_OUTPUTS = MONTECARLO_OUTPUTS


def _run(cmd: list[str], log: Path) -> float:
    t0 = time.perf_counter()
    with open(log, "a") as fh:
        fh.write("$ " + " ".join(cmd) + "\n")
        fh.flush()
        subprocess.run(cmd, check=True, cwd=ROOT, env=ENV, stdout=fh, stderr=fh)
    return time.perf_counter() - t0


def optimise(out: Path, args: argparse.Namespace, robust: dict | None, seed: int, budget) -> dict:
    """Run (or resume) one ``sbo.optimize``; its results.json and wall time."""
    n_initial, iterations = budget
    if (out / "results.json").exists() and (out / "wall.json").exists():
        return {
            "results": json.loads((out / "results.json").read_text()),
            "wall_s": json.loads((out / "wall.json").read_text())["wall_s"],
        }
    out.mkdir(parents=True, exist_ok=True)
    cmd = [sys.executable, "-m", "sbo.optimize", "--out", str(out), "--seed", str(seed)]
    cmd += ["--initial", str(n_initial), "--iterations", str(iterations)]
    cmd += ["--workers", str(args.workers), "--quiet"]
    if robust is not None:
        cfg = out / "robust.toml"
        cfg.write_text(
            "[robust]\n" + "".join(f"{k} = {json.dumps(v)}\n" for k, v in robust.items())
        )
        cmd += ["--config", str(cfg)]
    if (out / "store.sqlite").exists():
        cmd.append("--resume")
    wall = _run(cmd, out / "log.txt")
    (out / "wall.json").write_text(json.dumps({"wall_s": wall, "command": cmd}))
    return {"results": json.loads((out / "results.json").read_text()), "wall_s": wall}


def montecarlo(out: Path, iloads: dict | None, args: argparse.Namespace, n: int) -> dict:
    """Fly ``iloads`` (None: nominal) through ``n`` held-out draws; summary + per-flight data."""
    out.mkdir(parents=True, exist_ok=True)
    wall = 0.0
    if not (out / "summary.json").exists():
        arg = "nominal"
        if iloads is not None:
            (out / "iloads.json").write_text(json.dumps({"iloads": iloads}, indent=1))
            arg = str(out / "iloads.json")
        cmd = [sys.executable, "-m", "sbo.montecarlo", "--iloads", arg, "--n", str(n)]
        cmd += ["--seed", str(args.heldout_seed), "--turbulence", args.turbulence]
        cmd += ["--workers", str(args.workers), "--out", str(out), "--quiet"]
        if (out / "store.sqlite").exists():
            cmd.append("--resume")
        wall = _run(cmd, out / "log.txt")
    con = sqlite3.connect(f"file:{out / 'store.sqlite'}?mode=ro", uri=True)
    rows = con.execute(
        "select key, outputs, status from evaluations where key like 'mc/%' order by key"
    ).fetchall()
    con.close()
    flights = []
    for _key, outputs, status in rows[:n]:
        y = None if outputs is None else dict(zip(MC_OUTPUTS, json.loads(outputs), strict=True))
        flights.append((status, y))
    return {"summary": json.loads((out / "summary.json").read_text()), "flights": flights,
            "wall_s": wall}  # fmt: skip


def loss_statistics(flights: list, failure_loss: float = 10.0, beta: float = 0.9) -> dict:
    """Held-out statistics of the per-flight landing loss (failures: the worst case)."""
    outcomes = []
    for status, y in flights:
        vec = None if y is None else tuple(y[k] for k in LANDING_OUTPUTS)
        if status == "ok" and vec is not None:
            outcomes.append(Outcome(vec))
        else:
            outcomes.append(Outcome.failure(status if status != "ok" else "error", ""))
    tol = tuple(LANDING_TOLERANCES[k] for k in LANDING_OUTPUTS)
    losses, failed, exceeded = flight_losses(outcomes, landing_objective(), tol, failure_loss)
    landed = losses[~failed]
    return {
        "n": len(losses),
        "failed": int(failed.sum()),
        "failure_loss": float(losses[failed][0]) if failed.any() else None,
        "mean": float(losses.mean()),
        "std": float(losses.std()),
        "p50": float(np.quantile(losses, 0.50)),
        "p95": float(np.quantile(losses, 0.95)),
        "p975": float(np.quantile(losses, 0.975)),
        "p99": float(np.quantile(losses, 0.99)),
        "cvar90": statistic_of(losses, exceeded, "cvar", beta=beta),
        "p_leave_tolerances": float(exceeded.mean()),
        "landed_mean": float(landed.mean()) if landed.size else None,
        "landed_p99": float(np.quantile(landed, 0.99)) if landed.size else None,
    }


def compare_targets(args: argparse.Namespace, base: Path) -> list[dict]:
    """``robust.surrogate`` loss vs stats, same budget and draws, several loop seeds."""
    rows = []
    for seed in args.compare_seeds:
        for target in ("loss", "stats"):
            robust = {"n": args.compare_n, "seed": args.draw_seed, "surrogate": target,
                      "turbulence": args.turbulence}  # fmt: skip
            run = optimise(
                base / f"{target}-seed{seed}",
                args,
                robust,
                seed,
                (args.compare_initial, args.compare_iterations),
            )
            res = run["results"]
            row = {"target": target, "seed": seed, "wall_s": run["wall_s"],
                   "best_robust_loss": res["best"]["loss"],
                   "initial_best_loss": res["extra"]["initial_best_loss"],
                   "iterations": res["iterations"], "stop_reason": res["stop_reason"]}  # fmt: skip
            if args.compare_heldout:
                mc = montecarlo(base / f"{target}-seed{seed}" / "heldout", res["best"]["inputs"],
                                args, args.compare_heldout)  # fmt: skip
                row["heldout"] = loss_statistics(mc["flights"])
            rows.append(row)
    return rows


def _versions(out: Path) -> dict[str, str]:
    """The simulation version each step's store was written with (from its fingerprint)."""
    found = {}
    for path in sorted(out.rglob("store.sqlite")):
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        for run_id, fp in con.execute("select run_id, fingerprint from runs"):
            if fp and not run_id.endswith("/flights"):
                found[str(path.parent.relative_to(out))] = json.loads(fp).get("simulation_version")
        con.close()
    return found


def _commit() -> str:
    return str(source_state()["commit"])


def _seed_list(text: str) -> list[int]:
    """Comma-separated loop seeds >= 0; empty skips the comparison (argparse type: a one-line
    error otherwise)."""
    try:
        seeds = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma list of integers: {text!r}") from None
    if any(v < 0 for v in seeds):
        raise argparse.ArgumentTypeError(f"seeds must be >= 0, got {text!r}")
    return seeds


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a = p.add_argument
    a("--workers", type=int, default=2)
    a("--robust", type=int, default=16, help="flights per robust query")
    a("--initial", type=int, default=60)
    a("--iterations", type=int, default=15)
    a("--draw-seed", type=int, default=0, help="seed of the optimisation's draws")
    a("--heldout-seed", type=int, default=1000, help="seed of the held-out draws")
    a("--heldout", type=int, default=1000, help="held-out flights per i-load set")
    a("--turbulence", default="moderate")
    a("--compare-seeds", type=_seed_list, default=[0, 1, 2, 3, 4, 5], help="e.g. 0,1,2")
    a("--compare-n", type=int, default=8)
    a("--compare-initial", type=int, default=40)
    a("--compare-iterations", type=int, default=10)
    a("--compare-heldout", type=int, default=200)
    a("--out", default="runs/robust_study")
    a("--docs", default=str(ROOT / "docs"))
    a("--quick", action="store_true", help="tiny budgets (smoke test of the script)")
    args = p.parse_args(argv)
    if args.quick:
        args.robust, args.initial, args.iterations, args.heldout = 4, 8, 2, 40
        args.compare_seeds, args.compare_n, args.compare_initial = [0], 2, 8
        args.compare_iterations, args.compare_heldout = 2, 20
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from sbo.landing import simulation_version

    version = simulation_version()
    budget = (args.initial, args.iterations)
    robust = {"n": args.robust, "seed": args.draw_seed, "turbulence": args.turbulence}
    still = optimise(out / "still", args, None, 0, budget)
    rob = optimise(out / "robust", args, robust, 0, budget)
    designs = {
        "nominal": None,
        "still-air optimum": still["results"]["best"]["inputs"],
        "robust optimum": rob["results"]["best"]["inputs"],
    }
    heldout, flown = {}, {}
    for name, iloads in designs.items():
        flown[name] = montecarlo(out / "heldout" / name.split()[0], iloads, args, args.heldout)
    # one failure loss for the three sets: above every landed flight of any of them
    common = max(loss_statistics(mc["flights"])["failure_loss"] or 0.0 for mc in flown.values())
    for name, iloads in designs.items():
        mc = flown[name]
        heldout[name] = {
            "iloads": iloads,
            "loss": loss_statistics(mc["flights"], failure_loss=max(10.0, common)),
            "outputs": mc["summary"]["outputs"],
            "exceedance": mc["summary"]["exceedance"],
            "statuses": mc["summary"]["statuses"],
            "wall_s": mc["wall_s"],
        }
    compare = compare_targets(args, out / "compare")
    doc = {
        "commit": _commit(),
        "simulation_version": version,
        "simulation_version_at_end": simulation_version(),
        "simulation_versions": _versions(out),
        "budget": {k: getattr(args, k) for k in ("workers", "robust", "initial", "iterations",
                   "draw_seed", "heldout_seed", "heldout", "turbulence", "compare_seeds",
                   "compare_n", "compare_initial", "compare_iterations", "compare_heldout")},
        "robust_config": RobustConfig(**robust).to_dict(),
        "optimisation": {
            "still": {"wall_s": still["wall_s"], "best": still["results"]["best"],
                      "n_evaluations": still["results"]["n_evaluations"],
                      "stop_reason": still["results"]["stop_reason"]},
            "robust": {"wall_s": rob["wall_s"], "best": rob["results"]["best"],
                       "n_evaluations": rob["results"]["n_evaluations"],
                       "stop_reason": rob["results"]["stop_reason"]},
        },
        "heldout": heldout,
        "surrogate_comparison": compare,
    }  # fmt: skip
    docs = Path(args.docs)
    (docs / "robust.json").write_text(json.dumps(doc, indent=1) + "\n")
    from robust_report import render  # scripts/robust_report.py

    (docs / "robust.md").write_text(render(doc))
    print(f"wrote {docs / 'robust.md'} and {docs / 'robust.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
