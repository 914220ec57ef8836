"""Regenerate docs/figures/sample_efficiency.{json,csv,png} from a sample-efficiency study.

The study itself is ``benchmarks/bench_sample_efficiency.py`` (it calls :func:`write_all` at the
end). This script re-renders the figure and the CSV from its JSON without re-running anything::

    python scripts/sample_efficiency_figures.py                      # from docs/figures/*.json
    python scripts/sample_efficiency_figures.py --results runs/sample_efficiency/landing/sample_efficiency.json

Figure (paper style, Ruff et al. Fig. "lowest loss"): best loss so far against simulation queries
after the shared initial design, mean over seeds, mean ± 0.5 sigma shaded, one line per method.
CSV: one row per (method, query) with the mean, the std and every seed's value.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "figures"
LABELS = {
    "ours": "surrogate NN loop (ours)",
    "sobol": "Sobol quasi-random search",
    "botorch": "BoTorch GP + LogEI",
    "cmaes": "CMA-ES",
}
COLORS = {"ours": "tab:blue", "sobol": "tab:orange", "botorch": "tab:green", "cmaes": "tab:red"}


def curves_of(results: dict[str, Any]) -> dict[str, np.ndarray]:
    """Per method, the (S, budget + 1) array of curves from the study's JSON."""
    return {
        m: np.asarray([s["curves"][m] for s in results["per_seed"]], dtype=float)
        for m in results["methods"]
    }


def write_csv(results: dict[str, Any], path: Path) -> Path:
    """Rows ``method, query, mean, std, seed_<k>...`` (std: sample std over seeds)."""
    seeds = results["seeds"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["method", "query", "mean", "std", *[f"seed_{s}" for s in seeds]])
        for m, c in curves_of(results).items():
            mean = c.mean(axis=0)
            std = c.std(axis=0, ddof=1) if len(c) > 1 else np.zeros(c.shape[1])
            for k in range(c.shape[1]):
                w.writerow(
                    [m, k, f"{mean[k]:.6g}", f"{std[k]:.6g}", *[f"{v:.6g}" for v in c[:, k]]]
                )
    return path


def write_png(results: dict[str, Any], path: Path) -> Path:
    """Best loss so far vs queries, mean ± 0.5 sigma shaded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11.5, 4.2), dpi=130)
    for m, c in curves_of(results).items():
        rel = c / c[:, :1]
        k = np.arange(c.shape[1])
        mean = rel.mean(axis=0)
        std = rel.std(axis=0, ddof=1) if len(rel) > 1 else np.zeros(rel.shape[1])
        color = COLORS.get(m)
        ax2.plot(k, mean, label=LABELS.get(m, m), color=color, lw=1.8, drawstyle="steps-post")
        ax2.fill_between(
            k, mean - 0.5 * std, mean + 0.5 * std, color=color, alpha=0.18, lw=0, step="post"
        )
    ax2.set_xlabel("simulation queries after the shared initial design")
    ax2.set_ylabel("best loss so far / best initial loss (per seed)")
    ax2.set_title("relative to each seed's initial best; mean ± 0.5σ", fontsize=10)
    ax2.grid(alpha=0.3)
    for m, c in curves_of(results).items():
        k = np.arange(c.shape[1])
        mean = c.mean(axis=0)
        std = c.std(axis=0, ddof=1) if len(c) > 1 else np.zeros(c.shape[1])
        color = COLORS.get(m)
        ax.plot(k, mean, label=LABELS.get(m, m), color=color, lw=1.8, drawstyle="steps-post")
        ax.fill_between(
            k, mean - 0.5 * std, mean + 0.5 * std, color=color, alpha=0.18, lw=0, step="post"
        )
    summ = results["summary"]
    ref = summ["methods"].get(summ["reference"], {}).get("speedup_mean_curve")
    if ref and ref["level"] is not None and math.isfinite(ref["level"]):
        ax.axhline(ref["level"], color="0.4", ls=":", lw=1)
        ax.text(
            0.99,
            ref["level"],
            f" Sobol level after {summ['n']} queries",
            transform=ax.get_yaxis_transform(),
            ha="right",
            va="bottom",
            fontsize=8,
            color="0.3",
        )
    ax.set_xlabel("simulation queries after the shared initial design")
    ax.set_ylabel("best loss so far")
    ax.set_title(
        f"{results['problem']}: {len(results['seeds'])} seeds, {results['n_initial']} initial "
        f"points; mean ± 0.5σ",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_all(
    results: dict[str, Any], outdir: Path = FIGURES, name: str = "sample_efficiency"
) -> list[Path]:
    """Write ``<name>.json``, ``.csv`` and ``.png`` into ``outdir``; the paths written."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    js = outdir / f"{name}.json"
    js.write_text(json.dumps(results, indent=1, allow_nan=True))
    return [
        js,
        write_csv(results, outdir / f"{name}.csv"),
        write_png(results, outdir / f"{name}.png"),
    ]


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", default=str(FIGURES / "sample_efficiency.json"))
    p.add_argument("--out", default=str(FIGURES))
    p.add_argument("--name", default=None, help="file stem (default: that of --results)")
    args = p.parse_args(argv)
    results = json.loads(Path(args.results).read_text())
    for path in write_all(results, Path(args.out), args.name or Path(args.results).stem):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
