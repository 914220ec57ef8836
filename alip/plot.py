"""Plot of a reference trajectory (matplotlib, Agg) with a CSV of the same numbers."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from alip.reference import Reference

__all__ = ["plot_reference", "sample_reference"]

_SEGMENTS = ("steep glide", "circular flare", "exponential decay", "final flare")


def sample_reference(ref: Reference, n: int = 600) -> dict[str, np.ndarray]:
    """The reference sampled on ``n`` points from x_start to touchdown (units in the keys)."""
    g = ref.geometry
    x = np.linspace(ref.x_start_ft, ref.touchdown.x_ft, n)
    segment = np.select(
        [x < g.x_tangent_ft, x < g.x_exp_ft, x < g.x_final_flare_ft], [0, 1, 2], default=3
    )
    return {
        "x_ft": x,
        "h_ft": ref.altitude_ft(x),
        "gamma_deg": ref.flight_path_deg(x),
        "v_keas": ref.speed_keas(x),
        "speedbrake_deg": ref.speedbrake_deg(x),
        "gear": ref.gear_fraction(x),
        "time_s": ref.time_s(x),
        "segment": segment,
    }


def plot_reference(ref: Reference, path: str | Path) -> Path:
    """Altitude vs downrange with coloured segments; speed and speedbrake below. Writes PNG + CSV."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    data = sample_reference(ref)
    with path.with_suffix(".csv").open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(data))
        for row in zip(*data.values(), strict=True):
            w.writerow([f"{v:.6g}" for v in row])
    fig = plt.figure(figsize=(10, 10))
    grid = fig.add_gridspec(4, 1, height_ratios=[2, 1.4, 1, 1])
    ax_h = fig.add_subplot(grid[0])
    ax_zoom = fig.add_subplot(grid[1])
    ax_v = fig.add_subplot(grid[2], sharex=ax_h)
    ax_sb = fig.add_subplot(grid[3], sharex=ax_h)
    colors = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    g = ref.geometry
    zoom = data["x_ft"] >= g.x_gear_ft - 1500.0
    for k, (label, color) in enumerate(zip(_SEGMENTS, colors, strict=True)):
        m = data["segment"] == k
        ax_h.plot(data["x_ft"][m], data["h_ft"][m], color=color, lw=2, label=label)
        ax_zoom.plot(data["x_ft"][m & zoom], data["h_ft"][m & zoom], color=color, lw=2)
    marks = ((g.x_flare_ft, "h_flare"), (g.x_gear_ft, "gear"), (g.x_final_flare_ft, "final flare"))
    for x, label in marks:
        for ax in (ax_h, ax_v, ax_sb):
            ax.axvline(x, color="grey", lw=0.6, ls=":")
        ax_h.annotate(label, (x, 0.8 * g.h_start_ft), rotation=90, fontsize=8, color="grey")
    ax_zoom.axhline(0.0, color="k", lw=0.8)
    ax_zoom.set_ylabel("h (ft), last part")
    ax_h.set_ylabel("main-gear height h (ft)")
    ax_h.legend(loc="upper right")
    ax_h.set_title(
        f"ALIP reference: touchdown x={ref.touchdown.x_ft:.0f} ft, {ref.touchdown.v_keas:.1f} KEAS, "
        f"sink {-ref.touchdown.hdot_fps:.1f} ft/s"
    )
    ax_v.plot(data["x_ft"], data["v_keas"], color="k")
    ax_v.set_ylabel("speed (KEAS)")
    ax_sb.plot(data["x_ft"], data["speedbrake_deg"], color="tab:purple", label="speedbrake")
    ax_sb.plot(data["x_ft"], 80 * data["gear"], color="tab:brown", ls="--", label="gear (x80)")
    ax_sb.set_ylabel("speedbrake (deg)")
    ax_sb.set_xlabel("downrange x from threshold (ft)")
    ax_sb.legend(loc="upper left")
    for ax in (ax_h, ax_zoom, ax_v, ax_sb):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
