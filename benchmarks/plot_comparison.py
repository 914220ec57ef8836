"""Best-loss-so-far curves of a comparison study (mean ± 0.5 σ over seeds, the paper's form).

Reads the JSON of ``benchmarks/study_comparison.py`` (or of ``merge_comparison.py``) and writes,
per problem and protocol, ``<stem>-<problem>-<protocol>.png`` and a ``.csv`` of the same
numbers (one row per x: mean and σ per method)::

    python benchmarks/plot_comparison.py docs/results/comparison.json --out docs/figures/comparison

x is the total number of simulations (design + queries) in the scratch protocol and the number
of queries after the shared design in the paper protocol; y is the best loss so far (log scale),
with the protocol's loss levels drawn as dotted lines.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: one colour per method in every figure (tab10 order), the rest after them
ORDER = (
    "sobol",
    "cmaes-resample",
    "botorch-constrained",
    "surrogate",
    "botorch-composite",
    "ensemble",
    "ensemble-q4",
    "botorch",
    "cmaes",
    "hebo",
    "hebo-constrained",
)


def _colour(name: str, names: list[str]) -> str:
    known = list(ORDER) + sorted(n for n in names if n not in ORDER)
    return f"C{known.index(name) % 10}"


def plot_block(block: dict, title: str, png: Path) -> Path:
    """One protocol block -> PNG + CSV; returns the PNG path."""
    scratch = block.get("level_unit") == "total simulations"
    offset = block["n_initial_data"] if scratch else 0
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    columns: dict[str, list[float]] = {}
    for name, m in block["methods"].items():
        mean = np.asarray(m["curve_mean"], float)
        std = np.asarray(m["curve_std"], float)
        x = offset + np.arange(len(mean))
        c = _colour(name, list(block["methods"]))
        ax.plot(x, mean, label=name, lw=1.6, color=c)
        lo = np.maximum(mean - 0.5 * std, 1e-6)
        ax.fill_between(x, lo, mean + 0.5 * std, alpha=0.15, color=c)
        columns["x"] = x.tolist()
        columns[f"{name}_mean"], columns[f"{name}_std"] = mean.tolist(), std.tolist()
    for lv in block["levels"]:
        ax.axhline(lv, color="0.6", ls=":", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("simulations in total" if scratch else "queries after the shared design")
    ax.set_ylabel("best loss so far")
    ax.set_title(f"{title}: {len(block['seeds'])} seeds, mean ± 0.5 σ")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    with png.with_suffix(".csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        names = list(columns)
        w.writerow(names)
        for row in zip(*(columns[n] for n in names), strict=True):
            w.writerow([f"{v:.6g}" for v in row])
    return png


def main(argv: list[str] | None = None) -> list[Path]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("json", help="comparison JSON")
    ap.add_argument("--out", default="docs/figures/comparison", help="path stem of the figures")
    args = ap.parse_args(argv)
    doc = json.loads(Path(args.json).read_text())
    out = []
    for pname, protos in doc["problems"].items():
        for protocol, block in protos.items():
            png = Path(f"{args.out}-{pname}-{protocol}.png")
            out.append(plot_block(block, f"{pname}, {protocol} protocol", png))
            print(png)
    return out


if __name__ == "__main__":
    main()
