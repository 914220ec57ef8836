"""Figures of the design analyses (feasible share, Table I inputs, landscape, search paths,
iteration history, re-design), drawn from their JSON numbers (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from sbo.landing.studies.plots_model import _save, pyplot

__all__ = [
    "plot_data",
    "plot_history",
    "plot_inputs",
    "plot_landscape",
    "plot_paths",
    "plot_redesign",
]


def plot_data(data: dict[str, Any], path: Path) -> None:
    """Share of each status in the design, the Table I design and the test set."""
    plt = pyplot()
    sets = list(data["shares"])
    statuses = sorted(
        {s for v in data["shares"].values() for s in v["counts"]},
        key=lambda s: (s != "ok", s != "infeasible", s),
    )
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    left = np.zeros(len(sets))
    colours = plt.get_cmap("tab10")
    for k, st in enumerate(statuses):
        w = np.array([data["shares"][s]["shares"].get(st, 0.0) for s in sets])
        ax.barh(sets, w, left=left, color=colours(k % 10), label=st)
        left += w
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the flights")
    ax.set_yticks(range(len(sets)), [f"{s} ({data['shares'][s]['n']})" for s in sets])
    ax.set_title(
        "Outcome of Sobol i-loads over the box (infeasible: ALIP finds no reference)", fontsize=9
    )
    ax.legend(
        fontsize=7, ncol=min(len(statuses), 4), loc="upper center", bbox_to_anchor=(0.5, -0.22)
    )
    _save(fig, path)


def plot_inputs(inputs: list[dict[str, Any]], path: Path) -> None:
    """Nominal and optimised i-loads, normalised to their bounds (0 = lower, 1 = upper)."""
    plt = pyplot()
    names = [r["input"] for r in inputs]
    y = np.arange(len(names))[::-1]
    fig, ax = plt.subplots(figsize=(6.4, 0.3 * len(names) + 1.4))
    for key, marker in (("nominal", "o"), ("optimised", "s")):
        u = [
            (r[key] - r["lo"]) / (r["hi"] - r["lo"]) if r[key] is not None else np.nan
            for r in inputs
        ]
        ax.plot(u, y, marker, label=key)
    ax.axvline(0, color="k", lw=0.8)
    ax.axvline(1, color="k", lw=0.8)
    ax.set_yticks(y, [f"{r['input']} [{r['lo']:g}, {r['hi']:g}]" for r in inputs], fontsize=7)
    ax.set_xlim(-0.05, 1.05)
    ax.set_xlabel("position in the bounds (0 = lower, 1 = upper)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="x")
    _save(fig, path)


def _norm(values: list[np.ndarray]) -> Any:
    from matplotlib.colors import LogNorm

    v = np.concatenate([np.ravel(a) for a in values])
    v = v[np.isfinite(v) & (v > 0)]
    lo, hi = (float(v.min()), float(v.max())) if len(v) else (1e-2, 1.0)
    return LogNorm(vmin=max(lo, 1e-3), vmax=max(hi, lo * 1.01, 1e-3 * 1.01))


def _grid_axes(ax: Any, land: dict[str, Any]) -> None:
    ax.set_xlabel(land["inputs"][0])
    ax.set_ylabel(land["inputs"][1])
    base = land["base"]
    ax.plot(
        base[land["free"][0]],
        base[land["free"][1]],
        "*",
        color="w",
        mec="k",
        ms=12,
        label="Table I optimum",
    )


def plot_landscape(land: dict[str, Any], path: Path) -> None:
    """Surrogate-predicted and twin-measured loss side by side, one colour scale."""
    plt = pyplot()
    a, b = (np.asarray(v) for v in land["axes"])
    pred = np.asarray(land["predicted"], dtype=float)
    meas = np.asarray(land["measured"], dtype=float)
    p_ok = np.asarray(land["p_ok"], dtype=float)
    norm = _norm([pred, meas])
    fig, axes = plt.subplots(1, 2, figsize=(11.5, 4.6), sharey=True)
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.82")  # failed flights: grey
    for ax, grid, title in (
        (axes[0], pred, "surrogate prediction"),
        (axes[1], meas, "twin (measured)"),
    ):
        shown = np.ma.masked_invalid(np.clip(grid, norm.vmin, None))
        m = ax.pcolormesh(a, b, shown.T, norm=norm, shading="nearest", cmap=cmap)
        ax.set_title(title)
        _grid_axes(ax, land)
    if np.any(p_ok < 0.5) and min(len(a), len(b)) > 1:
        axes[0].contourf(a, b, p_ok.T, levels=[0, 0.5], colors="none", hatches=["///"])
        axes[0].contour(a, b, p_ok.T, levels=[0.5], colors="r", linewidths=1)
    bad = np.argwhere(~np.isfinite(meas))
    axes[1].plot(a[bad[:, 0]], b[bad[:, 1]], "x", color="r", ms=5, label="failed flight (grey)")
    axes[0].plot([], [], color="r", label="classifier p(ok) = 0.5 (hatched: < 0.5)")
    for ax in axes:
        ax.legend(fontsize=7, loc="upper right")
    fig.colorbar(m, ax=axes, label="objective loss (log scale)")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    pyplot().close(fig)


def plot_paths(data: dict[str, Any], land: dict[str, Any], path: Path) -> None:
    """Search paths over the surrogate's search objective: start red, end green, winner white."""
    plt = pyplot()
    a, b = (np.asarray(v) for v in land["axes"])
    pred = np.asarray(land["predicted"], dtype=float)
    p_ok = np.clip(np.asarray(land["p_ok"], dtype=float), 1e-12, 1.0)
    search = pred - land["feasibility_weight"] * np.log(p_ok)
    norm = _norm([search])
    fig, ax = plt.subplots(figsize=(6.8, 5.2))
    m = ax.pcolormesh(a, b, search.T, norm=norm, shading="nearest", cmap="viridis")
    fig.colorbar(m, ax=ax, label="surrogate loss + feasibility penalty (log scale)")
    ax.add_patch(
        plt.Rectangle(
            (a[0], b[0]),
            a[-1] - a[0],
            b[-1] - b[0],
            fill=False,
            ec="orange",
            lw=1.5,
            ls="--",
            label="bounds",
        )
    )
    for q in sorted(data["paths"], key=lambda q: q["winner"]):
        xy = np.asarray(q["path"])
        win = q["winner"]
        ax.plot(xy[:, 0], xy[:, 1], color="w" if win else "k", lw=1.4 if win else 0.7, alpha=0.8)
    for q in data["paths"]:
        ax.plot(*q["path"][0], "o", color="tab:red", ms=5, mec="k", mew=0.5)
        ax.plot(
            *q.get("best", q["path"][-1]),
            "o",
            color="tab:green",
            ms=6 if q["winner"] else 5,
            mec="k",
            mew=0.5,
        )
    ax.plot([], [], "o", color="tab:red", label="start")
    ax.plot([], [], "o", color="tab:green", label="end (best point visited, kept)")
    ax.plot([], [], color="w", label="winner")
    wa, wb = (a[-1] - a[0]) * 0.04, (b[-1] - b[0]) * 0.04
    ax.set_xlim(a[0] - wa, a[-1] + wa)
    ax.set_ylim(b[0] - wb, b[-1] + wb)
    ax.set_xlabel(land["inputs"][0])
    ax.set_ylabel(land["inputs"][1])
    ax.set_title(
        f"{len(data['paths'])} of {data['starts']} search paths ({data['steps']} steps)", fontsize=9
    )
    ax.legend(fontsize=7, loc="upper right", facecolor="0.8")
    _save(fig, path)


def plot_history(runs: dict[str, dict[str, Any]], path: Path) -> None:
    """Loss of each query and best so far over the iterations (paper Fig. 8), per run."""
    plt = pyplot()
    titles = {"table1": "still air (Table I run)", "redesign": "perturbed vehicle, from scratch"}
    fig, axes = plt.subplots(1, len(runs), figsize=(5.6 * len(runs), 3.8))
    for ax, (name, run) in zip(np.atleast_1d(axes), runs.items(), strict=True):
        h = run["history"]
        it = np.array([r["iteration"] for r in h], dtype=float) + 1
        loss = np.array([r["loss"] if r["loss"] is not None else np.nan for r in h], dtype=float)
        best = np.array(
            [r["best_loss"] if r["best_loss"] is not None else np.nan for r in h], dtype=float
        )
        ax.plot(it, loss, "o", label="queried point (twin)")
        pred = [r["predicted_loss"] if r.get("predicted_loss") is not None else np.nan for r in h]
        ax.plot(it, pred, "v", color="0.55", ms=4, label="its surrogate prediction")
        ax.step(
            np.r_[0, it],
            np.r_[run["initial_best_loss"] or np.nan, best],
            where="post",
            color="k",
            label="best so far",
        )
        fail = ~np.isfinite(loss)
        if fail.any():
            top = np.nanmax(np.r_[loss, best, run["initial_best_loss"] or np.nan])
            ax.plot(it[fail], np.full(fail.sum(), top), "x", color="r", label="failed query")
        if run["nominal_loss"] is not None and math.isfinite(run["nominal_loss"]):
            ax.axhline(run["nominal_loss"], color="0.5", ls="--", lw=1, label="nominal")
        ax.set_yscale("log")
        ax.set_xlabel("iteration (0: initial design)")
        ax.set_ylabel("objective loss")
        ax.set_title(f"{titles.get(name, name)}: {run['stop_reason']}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    _save(fig, path)


def plot_redesign(data: dict[str, Any], path: Path) -> None:
    """Best loss against simulations on the perturbed vehicle: scratch vs warm starts."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.8, 4.2))
    labels = {
        "scratch": "from scratch",
        "warm_points": "warm start (points)",
        "warm_finetune": "warm start (fine-tuned)",
    }
    for key, lab in labels.items():
        curve = np.asarray(
            [[k, v if v is not None else np.nan] for k, v in data[key]["curve"]], dtype=float
        )
        ax.step(curve[:, 0], curve[:, 1], where="post", label=f"{lab}: {data[key]['stop_reason']}")
    prev = next((r for r in data["rows"] if r["row"] == "previous"), None)
    if prev and prev["loss"] is not None:
        ax.axhline(prev["loss"], color="0.4", ls="--", lw=1, label="previous optimum")
    if data.get("common_level"):
        ax.axhline(
            data["common_level"], color="tab:red", ls=":", lw=1, label="level all runs reach"
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("simulations on the perturbed vehicle")
    ax.set_ylabel("best objective loss so far")
    ax.set_title(f"Re-design for {data['perturbation']}", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    _save(fig, path)
