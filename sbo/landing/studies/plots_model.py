"""Figures of the model analyses (data size, accuracy, epochs, sensitivity), drawn from their JSON
numbers (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "LABELS",
    "UNITS",
    "plot_accuracy",
    "plot_datasize",
    "plot_epochs",
    "plot_sensitivity",
    "pyplot",
]

#: axis labels and units of the landing outputs (other problems: their names)
LABELS = {
    "sink_rate_fps": "sink rate",
    "horizontal_velocity_kt": "horizontal velocity",
    "downrange_ft": "downrange",
}
UNITS = {"sink_rate_fps": "ft/s", "horizontal_velocity_kt": "kt", "downrange_ft": "ft"}


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def label(name: str) -> str:
    """``"sink rate (ft/s)"`` for a landing output, else the name."""
    unit = UNITS.get(name)
    return f"{LABELS.get(name, name)} ({unit})" if unit else name


def _save(fig: Any, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    fig.clf()
    pyplot().close(fig)


def plot_datasize(data: dict[str, Any], path: Path) -> None:
    """Normalised held-out loss per output and total against successful training points."""
    plt = pyplot()
    summary = data["summary"]
    n = np.array([s["n_train"] for s in summary], dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for o in data["outputs"]:
        m = np.array([s[f"nmae_{o}"] for s in summary])
        e = np.array([s[f"nmae_{o}_std"] for s in summary])
        ax.errorbar(n, m, yerr=e, marker="o", ms=4, capsize=3, label=LABELS.get(o, o))
    tot = np.array([s["total"] for s in summary])
    ax.errorbar(
        n,
        tot,
        yerr=[s["total_std"] for s in summary],
        color="k",
        lw=2.2,
        marker="s",
        capsize=3,
        label="total (mean)",
    )
    if data.get("knee"):
        ax.axvline(data["knee"], color="0.4", ls="--", lw=1)
        ax.text(
            data["knee"], ax.get_ylim()[1] * 0.95, f" knee {data['knee']:.0f}", va="top", fontsize=8
        )
    if data.get("table1_design_ok"):
        ax.axvline(data["table1_design_ok"], color="tab:red", ls=":", lw=1)
        ax.text(
            data["table1_design_ok"],
            ax.get_ylim()[0],
            f" {data['table1_design']}-pt design",
            color="tab:red",
            fontsize=8,
            va="bottom",
        )
    ax.set_xscale("log", base=2)
    ax.set_xticks(n, [f"{v:.0f}" for v in n])
    ax.minorticks_off()
    ax.set_xlabel("successful training flights")
    ax.set_ylabel("held-out MAE / mean abs. deviation")
    ax.set_title(f"Surrogate loss vs training-set size ({data['n_test']} held-out flights)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_accuracy(data: dict[str, Any], path: Path) -> None:
    """Predicted against actual per output (held out) and the classifier's calibration."""
    plt = pyplot()
    outs = data["outputs"]
    fig, axes = plt.subplots(1, len(outs) + 1, figsize=(4.0 * (len(outs) + 1), 4.0))
    m = data["metrics"]
    for k, o in enumerate(outs):
        ax = axes[k]
        a = np.array([p[f"actual_{o}"] for p in data["points"]])
        pr = np.array([p[f"predicted_{o}"] for p in data["points"]])
        ax.scatter(a, pr, s=6, alpha=0.5)
        lo, hi = float(min(a.min(), pr.min())), float(max(a.max(), pr.max()))
        ax.plot([lo, hi], [lo, hi], "k--", lw=1)
        unit = UNITS.get(o, "")
        ax.set_title(
            f"{LABELS.get(o, o)}: MAE {m['mae'][k]:.3g} {unit}, r = {m['r'][k]:.2f}", fontsize=9
        )
        ax.set_xlabel(f"twin {label(o)}")
        ax.set_ylabel(f"surrogate {label(o)}")
        ax.grid(alpha=0.3)
    ax = axes[-1]
    clf = data["classifier"]
    if clf.get("fitted"):
        cal = [c for c in clf["calibration"] if c["n"]]
        ax.plot([0, 1], [0, 1], "k--", lw=1)
        ax.plot([c["mean_p"] for c in cal], [c["observed"] for c in cal], "o-")
        for c in cal:
            ax.annotate(
                str(c["n"]),
                (c["mean_p"], c["observed"]),
                fontsize=7,
                xytext=(3, -8),
                textcoords="offset points",
            )
        cm = clf["confusion"]
        ax.set_title(
            f"classifier: accuracy {clf['accuracy']:.2f}, Brier {clf['brier']:.3f}", fontsize=9
        )
        ax.text(
            0.02,
            0.97,
            f"ok->ok {cm['ok_predicted_ok']}  ok->fail {cm['ok_predicted_fail']}\nfail->ok {cm['fail_predicted_ok']}  fail->fail {cm['fail_predicted_fail']}",
            transform=ax.transAxes,
            va="top",
            fontsize=7,
            family="monospace",
        )
    else:
        ax.text(0.5, 0.5, clf.get("reason", "no classifier"), ha="center", fontsize=8)
    ax.set_xlabel("predicted p(ok)")
    ax.set_ylabel("observed ok share (flights per bin)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    _save(fig, path)


def plot_epochs(data: dict[str, Any], path: Path) -> None:
    """Validation-split and held-out MAE per output over the epochs, physical units."""
    plt = pyplot()
    outs = data["outputs"]
    fig, axes = plt.subplots(1, len(outs), figsize=(4.2 * len(outs), 3.8))
    ep = np.array([h["epoch"] for h in data["history"]])
    for k, o in enumerate(outs):
        ax = axes[k]
        ax.plot(ep, [h[f"val_mae_{o}"] for h in data["history"]], label="validation split")
        ax.plot(ep, [h[f"test_mae_{o}"] for h in data["history"]], label="held-out test")
        ax.axvline(data["product_kept_epoch"], color="k", ls=":", lw=1, label="kept epoch")
        ax.axvline(
            data["product_stop_epoch"], color="tab:red", ls="--", lw=1, label="product stops"
        )
        ax.set_yscale("log")
        ax.set_xlabel("epoch")
        ax.set_ylabel(f"MAE, {UNITS.get(o, '')}")
        ax.set_title(LABELS.get(o, o))
        ax.grid(alpha=0.3, which="both")
        if k == 0:
            ax.legend(fontsize=7)
    _save(fig, path)


def plot_sensitivity(data: dict[str, Any], path: Path) -> None:
    """Leave-one-out loss increase, the model-free index and the feasibility index per input."""
    plt = pyplot()
    rows = sorted(data["inputs"], key=lambda r: r["loo_rank"])
    names = [r["input"] for r in rows]
    y = np.arange(len(rows))[::-1]
    fig, axes = plt.subplots(1, 3, figsize=(13, 0.32 * len(rows) + 1.6), sharey=True)
    axes[0].barh(
        y,
        [r["loo_increase"] for r in rows],
        xerr=[r["loo_increase_std"] for r in rows],
        color="tab:blue",
        capsize=2,
    )
    axes[0].set_xlabel("held-out normalised loss increase when left out")
    axes[0].set_title(f"leave one input out (all inputs: {data['base_total']:.3f})", fontsize=9)
    axes[1].barh(y, [r["binned_index"] for r in rows], color="tab:green")
    axes[1].set_xlabel("first-order index (binned), mean over outputs")
    axes[1].set_title("model-free, on the twin flights", fontsize=9)
    axes[2].barh(y, [r["feasibility_index"] for r in rows], color="tab:red")
    axes[2].set_xlabel("first-order index of success (ok = 1)")
    axes[2].set_title("what decides feasibility", fontsize=9)
    axes[0].set_yticks(y, names, fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3, axis="x")
        ax.axvline(0, color="k", lw=0.8)
    _save(fig, path)
