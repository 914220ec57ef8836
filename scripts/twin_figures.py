"""Regenerate docs/figures/twin_nominal.{png,csv,json}: the nominal i-loads flown by the twin.

Run: ``python scripts/twin_figures.py``. Flex and slosh on, still air (the defaults).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import alip
import twin
from twin.plot import plot_flight
from twin.version import source_state

OUT = Path(__file__).resolve().parent.parent / "docs" / "figures"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    ref = alip.solve(alip.ILoads.nominal())
    touchdown = twin.fly(ref, log=True)
    plot_flight(ref, touchdown, OUT / "twin_nominal.png")
    summary = {
        k: v
        for k, v in dataclasses.asdict(touchdown).items()
        if isinstance(v, (str, int, float, bool))
    }
    summary["alip_prediction"] = dataclasses.asdict(ref.touchdown)
    summary["source"] = source_state()  # commit, clean tree, simulation version
    (OUT / "twin_nominal.json").write_text(json.dumps(summary, indent=2))
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
