"""Figure of one twin flight (matplotlib, Agg): path, speed, speedbrake, elevon, Nz, flex, slosh."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_flight"]


def plot_flight(reference: Any, touchdown: Any, path: str | Path) -> Path:
    """Draw the flight of ``touchdown.log`` against ``reference`` into ``path`` (PNG).

    The same numbers are written beside it as ``<stem>.csv`` (the flight log).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    log = touchdown.log
    if log is None:
        raise ValueError("plot_flight needs a flight flown with log=True")
    t = log["t_s"]
    fig, ax = plt.subplots(3, 2, figsize=(12, 10), constrained_layout=True)
    a = ax[0, 0]
    xr = np.linspace(reference.x_start_ft, reference.touchdown.x_ft, 800)
    a.plot(xr, reference.altitude_ft(xr), "k--", lw=1, label="ALIP reference")
    a.plot(log["x_ft"], log["h_ft"], lw=1.2, label="twin (main gear)")
    a.set_xlabel("downrange x (ft)")
    a.set_ylabel("main-gear height (ft)")
    a.set_title(
        f"{touchdown.status}: sink {touchdown.sink_rate_fps:.2f} ft/s, "
        f"{touchdown.keas:.1f} KEAS, x {touchdown.downrange_ft:.0f} ft"
    )
    a.legend()
    ins = a.inset_axes([0.45, 0.45, 0.5, 0.45])
    m = log["h_ft"] < 400
    ins.plot(xr, reference.altitude_ft(xr), "k--", lw=1)
    ins.plot(log["x_ft"][m], log["h_ft"][m], lw=1.2)
    ins.set_xlim(log["x_ft"][m].min() if m.any() else xr[0], log["x_ft"][-1] + 200)
    ins.set_ylim(-5, 400)
    a = ax[0, 1]
    a.plot(t, log["keas_ref"], "k--", lw=1, label="reference")
    a.plot(t, log["keas"], lw=1.2, label="twin")
    a.set_ylabel("equivalent airspeed (KEAS)")
    a.legend()
    a = ax[1, 0]
    a.plot(t, log["speedbrake_ref_deg"], "k--", lw=1, label="ALIP schedule")
    a.plot(t, log["speedbrake_deg"], lw=1.2, label="speedbrake")
    a.plot(t, 80 * log["gear_norm"], lw=1, label="gear x 80")
    a.set_ylabel("deg")
    a.legend()
    a = ax[1, 1]
    a.plot(t, log["elevon_deg"], lw=1.2, label="elevon")
    a.plot(t, log["alpha_deg"], lw=1, label="alpha")
    a.plot(t, log["theta_deg"], lw=1, label="pitch")
    a.set_ylabel("deg")
    a.legend()
    a = ax[2, 0]
    a.plot(t, log["nz_cmd_g"], "k--", lw=1, label="command")
    a.plot(t, log["nz_g"], lw=1.2, label="Nz (CG)")
    a.set_ylabel("load factor (g)")
    a.set_xlabel("time (s)")
    a.legend()
    a = ax[2, 1]
    a.plot(t, 12 * log["flex_eta_ft"], lw=1, label="bending at nose (in)")
    a.plot(t, log["slosh_xi_ft"], lw=1, label="slosh mass offset (ft)")
    a.set_xlabel("time (s)")
    a.legend()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    log.to_csv(path.with_suffix(".csv"))
    return path
