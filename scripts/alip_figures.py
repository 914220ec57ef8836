"""Regenerate docs/figures/alip_nominal.{png,csv} and docs/figures/alip_feasibility.json.

Run: ``python scripts/alip_figures.py``.
"""

from __future__ import annotations

import collections
import json
from pathlib import Path

import alip
from alip.plot import plot_reference
from twin.version import source_state

OUT = Path(__file__).resolve().parent.parent / "docs" / "figures"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    ref = alip.solve(alip.ILoads.nominal())
    plot_reference(ref, OUT / "alip_nominal.png")
    counts: collections.Counter[str] = collections.Counter()
    n = 512
    for il in alip.ILoads.sobol(n, seed=0):
        try:
            alip.solve(il)
            counts["solved"] += 1
        except alip.InfeasibleILoads as exc:
            counts[exc.condition] += 1
    share = {k: v / n for k, v in sorted(counts.items())}
    (OUT / "alip_feasibility.json").write_text(
        json.dumps({"n": n, "seed": 0, "share": share, "source": source_state()}, indent=2)
    )
    print(json.dumps(share, indent=2))


if __name__ == "__main__":
    main()
