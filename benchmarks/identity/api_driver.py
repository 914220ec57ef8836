"""Drive the public Python API (sbo.Loop & co.) on a user callable, storing to SQLite.

Usage: python api_driver.py OUTDIR
Only names exported by the top-level ``sbo`` package are used, plus ``fingerprint_of`` found
wherever the store/fingerprint module lives (so module moves inside sbo/ do not break it).
"""

import dataclasses
import importlib
import json
import sys
from pathlib import Path

import sbo


def find(name, modules):
    for m in modules:
        try:
            return getattr(importlib.import_module(m), name)
        except (ImportError, AttributeError):
            continue
    raise ImportError(f"{name} not found in {modules}")


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    fingerprint_of = find(
        "fingerprint_of", ["sbo.store", "sbo.fingerprint", sbo.Store.__module__, "sbo.storage"]
    )
    problem = sbo.load_problem(
        "bitid_userprob:rosen", inputs={"a": [-2.0, 2.0], "b": [-1.0, 3.0]}, outputs=["f"]
    )
    objective = sbo.Objective(targets=(0.0,), output_names=("f",))
    cfg = sbo.LoopConfig(n_initial=16, max_iterations=4, seed=3)
    cfg = dataclasses.replace(
        cfg,
        tuning=dataclasses.replace(cfg.tuning, n_trials=0),
        search=dataclasses.replace(cfg.search, starts=20, steps=100),
    )
    with sbo.Store(out / "store.sqlite", fingerprint=fingerprint_of(problem)) as store:
        loop = sbo.Loop(
            problem, objective, cfg, store=store, evaluator=sbo.make_evaluator(workers=1)
        )
        result = loop.run()
    summary = {
        "best_loss": result.best.loss,
        "best_key": result.best.key,
        "best_inputs": [float(v) for v in result.best.inputs]
        if not isinstance(result.best.inputs, dict)
        else result.best.inputs,
        "stop_reason": result.stop_reason,
    }
    (out / "api_summary.json").write_text(json.dumps(summary, indent=1, default=repr))
    print(json.dumps(summary, default=repr))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
