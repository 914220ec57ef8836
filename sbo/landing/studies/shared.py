"""The shared twin data (analysis ``data``) and what the model analyses take from it.

* the **design**: the scrambled-Sobol sequence of the Table I run's initial design (same seed,
  :func:`sbo.methods.proposal.derive_seed` ``(loop seed, -1, "initial")``), flown on until it holds
  enough successful flights for the data-size sweep and the sensitivity fits;
* the **test set**: another scrambled-Sobol sequence (seed ``(study seed, 0, "studies/test")``),
  never trained on, flown until it holds ``n_test`` successful flights.

``run_data`` reports the share of the i-load box that lands: ALIP-infeasible i-loads (no
consistent reference) against twin failures by status, over the design, the Table I run's first
``n_initial`` points and the test set.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from sbo.config import HyperParams
from sbo.landing.studies.context import Study
from sbo.landing.studies.data import Dataset, grow_sobol, run_fingerprint, status_shares
from sbo.seeds import derive_seed
from sbo.store.keys import LATEST_HYPER
from sbo.store.store import Store

__all__ = [
    "DATA_RUN",
    "TABLE1_RUN",
    "datasets",
    "design_seed",
    "product_hyper",
    "run_data",
    "test_seed",
]

#: store run of the design and the test set
DATA_RUN = "data"
#: store run of the Table I optimisation (the product's loop)
TABLE1_RUN = "table1"
#: status of i-loads for which ALIP finds no consistent reference
ALIP_INFEASIBLE = "infeasible"


def design_seed(study: Study) -> int:
    """Seed of the design: the seed of the Table I loop's initial design."""
    return derive_seed(study.loop_config().seed, -1, "initial")


def test_seed(study: Study) -> int:
    """Seed of the held-out test set."""
    return derive_seed(study.config.seed, 0, "studies/test")


def datasets(study: Study) -> tuple[Dataset, Dataset]:
    """The design and the test set, flown where the store lacks them (cached per invocation)."""
    if "datasets" in study.cache:
        return study.cache["datasets"]
    cfg, p = study.config, study.problems.still
    fp = run_fingerprint(
        p, study=DATA_RUN, design_seed=design_seed(study), test_seed=test_seed(study)
    )
    common = {"fingerprint": fp, "progress": study.progress}
    t0 = time.perf_counter()
    n0 = _stored(study)
    design = grow_sobol(
        p,
        study.store_path,
        DATA_RUN,
        study.evaluator,
        prefix="design/",
        seed=design_seed(study),
        min_ok=cfg.n_design_ok,
        chunk=cfg.design_chunk,
        cap=cfg.design_cap,
        source="initial",
        **common,
    )
    test = grow_sobol(
        p,
        study.store_path,
        DATA_RUN,
        study.evaluator,
        prefix="test/",
        seed=test_seed(study),
        min_ok=cfg.n_test,
        chunk=cfg.design_chunk,
        cap=cfg.test_cap,
        source="baseline",
        **common,
    )
    flown = len(design) + len(test) - n0
    study.cache["flown"] = (flown, time.perf_counter() - t0)
    n_out = len(p.output_names)
    study.cache["datasets"] = (Dataset.of(design, n_out), Dataset.of(test, n_out))
    study.cache["wall_by_status"] = _wall_by_status(design + test)
    return study.cache["datasets"]


def _stored(study: Study) -> int:
    if not study.store_path.exists():
        return 0
    try:
        with Store(study.store_path, run_id=DATA_RUN, create=False) as store:
            return len(store)
    except Exception:  # noqa: BLE001 - no such run yet
        return 0


def _wall_by_status(records: list) -> dict[str, float]:
    out: dict[str, list[float]] = {}
    for r in records:
        out.setdefault(r.status, []).append(r.wall_s)
    return {k: float(np.mean(v)) for k, v in sorted(out.items())}


def product_hyper(study: Study) -> HyperParams:
    """The hyper-parameters the Table I run tuned (Optuna), or the configured ones untuned.

    The model analyses all use them, so they measure the network the product trains.
    """
    study.need("table1")
    with Store(study.store_path, run_id=TABLE1_RUN, create=False) as store:
        tuned = store.get_meta(LATEST_HYPER)
    return HyperParams(**tuned) if tuned else study.loop_config().hyper


def _failure_split(shares: dict[str, Any]) -> dict[str, Any]:
    counts = shares["counts"]
    n = max(shares["n"], 1)
    twin = {k: v for k, v in counts.items() if k not in ("ok", ALIP_INFEASIBLE)}
    return {
        "ok": counts.get("ok", 0) / n,
        "alip_infeasible": counts.get(ALIP_INFEASIBLE, 0) / n,
        "twin_failed": sum(twin.values()) / n,
        "twin_failures": twin,
    }


def run_data(study: Study) -> dict[str, Any]:
    """Analysis ``data``: fly the design and the test set; the feasible share of the box."""
    from sbo.landing.studies.plots_design import plot_data

    design, test = datasets(study)
    n_init = study.loop_config().n_initial
    sets = {
        "design": design.status,
        "table1_design": design.status[:n_init],
        "test": test.status,
    }
    shares = {k: status_shares(v) for k, v in sets.items()}
    flown, wall = study.cache.get("flown", (0, 0.0))
    bounds = np.asarray(study.problems.still.bounds, dtype=float)
    rows = [
        {"set": k, "status": status, "count": c, "share": c / max(s["n"], 1)}
        for k, s in shares.items()
        for status, c in s["counts"].items()
    ]
    data = {
        "n_design": len(design),
        "n_design_ok": design.n_ok,
        "n_test": len(test),
        "n_test_ok": test.n_ok,
        "n_initial": n_init,
        "shares": shares,
        "split": {k: _failure_split(s) for k, s in shares.items()},
        "bounds": {n: list(b) for n, b in zip(study.names, bounds, strict=True)},
        "wall_by_status_s": study.cache.get("wall_by_status", {}),
        "flown_now": flown,
        "flights_per_s": flown / wall if flown and wall > 0 else None,
        "workers": study.workers,
        "csv": {"": rows},
    }
    plot_data(data, study.figure("data"))
    return data
