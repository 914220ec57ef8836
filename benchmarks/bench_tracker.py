"""Tracker analysis: where the touchdown sink rate comes from, and the load-factor loop's step.

Usage::

    python benchmarks/bench_tracker.py gusts [--flights 40] [--turbulence moderate] [--json F]
    python benchmarks/bench_tracker.py step [--kn 0.10,0.20,0.35] [--json F]

* ``gusts``: the nominal i-loads flown through turbulence alone (full MIL-spec intensity, every
  other source off, turbulence seeds 0 .. N-1) and in still air. Prints the touchdown sink-rate
  quantiles (ft/s) and the Spearman rank correlation of the sink rate with what the last seconds
  before main-gear contact hold: the mean load-factor shortfall n_z - n_c over the last 1.5 s (g),
  the airspeed lost in that time (KEAS), and the sink rate 1.5 s and 3 s before contact (ft/s).
* ``step``: a +0.1 g step added to the outer loop's load-factor command (and with it the
  pitch-rate feed-forward) when the main gear passes a height (204 ft: the shallow glide; 33 ft:
  the final flare), in still air, nominal i-loads, for each K_N (rad/s per g). Prints the CG load
  factor's response as a fraction of the step (the difference to the same flight without the
  step) 0.2 .. 1.5 s after it. A negative first value is the elevon's wrong-way (non-minimum
  phase) response.

The numbers are quoted in docs/dispersions.md ("Where the sink rate comes from"). ``--json F``
writes ``{"what", "result", "source"}``: the printed numbers and the commit, clean flag and
simulation version they were measured at.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np

os.environ.setdefault("JSBSIM_DEBUG", "0")

STEP_G = 0.1
STEP_TIMES_S = (0.2, 0.4, 0.6, 0.8, 1.0, 1.5)
STEP_HEIGHTS_FT = (204.0, 33.0)
WINDOW_S = 1.5


def _reference():
    import alip

    return alip.solve(alip.ILoads.nominal())


def _window_features(td) -> dict[str, float]:
    """Features of the last seconds before contact from a logged flight (ft/s, g, KEAS)."""
    log = td.log
    t = log["t_s"]
    t_td = td.time_s

    def at(name: str, before_s: float) -> float:
        return float(np.interp(t_td - before_s, t, log[name]))

    last = (t >= t_td - WINDOW_S) & (t <= t_td)
    shortfall = log["nz_g"][last] - log["nz_cmd_g"][last]
    return {
        "nz_shortfall_g": float(np.mean(shortfall)),
        "keas_lost": at("keas", WINDOW_S) - at("keas", 0.0),
        "sink_1p5s_fps": -at("hdot_fps", 1.5),
        "sink_3s_fps": -at("hdot_fps", 3.0),
    }


def gusts(flights: int, turbulence: str) -> dict:
    """Turbulence-only flights of the nominal i-loads: sink quantiles and their drivers."""
    from scipy.stats import spearmanr
    from tqdm import tqdm

    import twin

    ref = _reference()
    still = twin.fly(ref)
    rows = []
    for seed in tqdm(range(flights), desc=f"{turbulence} turbulence", leave=False):
        td = twin.fly(
            ref, disturbances=twin.Disturbances(turbulence=turbulence, seed=seed), log=True
        )
        row = {"seed": seed, "status": td.status, "sink_rate_fps": td.sink_rate_fps}
        if np.isfinite(td.time_s) and np.isfinite(td.sink_rate_fps):
            row.update(_window_features(td))
        rows.append(row)
    landed = [r for r in rows if "nz_shortfall_g" in r]
    sink = np.array([r["sink_rate_fps"] for r in landed])
    rho = {
        k: float(spearmanr(sink, [r[k] for r in landed]).statistic)
        for k in ("nz_shortfall_g", "keas_lost", "sink_1p5s_fps", "sink_3s_fps")
    }
    lost = np.array([r["keas_lost"] for r in landed])
    return {
        "turbulence": turbulence,
        "flights": flights,
        "ok": sum(r["status"] == "ok" for r in rows),
        "statuses": {s: sum(r["status"] == s for r in rows) for s in {r["status"] for r in rows}},
        "still_air_sink_fps": still.sink_rate_fps,
        "sink_fps": {
            "p50": float(np.percentile(sink, 50)),
            "p90": float(np.percentile(sink, 90)),
            "max": float(sink.max()),
        },
        "keas_lost_mean": float(lost.mean()),
        "keas_lost_std": float(lost.std()),
        "spearman_rho_with_sink": rho,
        "flights_detail": rows,
    }


def _stepped_tracker(height_ft: float):
    """A Tracker whose outer loop adds ``STEP_G`` to its command below ``height_ft``."""
    from twin.guidance import Tracker
    from twin.guidance.outer_loop import OuterLoop

    class SteppedOuterLoop(OuterLoop):
        stepped = False  # set at the first cycle at or below height_ft, then kept

        def dnz(self, phase, i, f, x_ft, h_ft, hdot_fps, vg_fps, vt_fps):
            dnz = super().dnz(phase, i, f, x_ft, h_ft, hdot_fps, vg_fps, vt_fps)
            self.stepped = self.stepped or h_ft <= height_ft
            return dnz + STEP_G if self.stepped else dnz

    class StepTracker(Tracker):
        outer_loop_class = SteppedOuterLoop

    return StepTracker


def _fly_with(ref, tracker_cls, kn: float):
    import twin
    import twin.flight as flight
    from twin.guidance import inner_loop

    saved = flight.Tracker, inner_loop.K_N
    flight.Tracker, inner_loop.K_N = tracker_cls, kn
    try:
        return twin.fly(ref, log=True)
    finally:
        flight.Tracker, inner_loop.K_N = saved


def step(kns: list[float]) -> dict:
    """Load-factor step responses (fraction of the step) per K_N and trigger height."""
    from twin.guidance import Tracker

    ref = _reference()
    out: dict[str, dict] = {}
    for kn in kns:
        base = _fly_with(ref, Tracker, kn).log
        for height in STEP_HEIGHTS_FT:
            stepped = _fly_with(ref, _stepped_tracker(height), kn).log
            t, h = stepped["t_s"], stepped["h_ft"]
            t0 = float(t[np.argmax(h <= height)])  # the first cycle at or below the height
            keas0 = float(np.interp(t0, t, stepped["keas"]))
            frac = []
            for dt in STEP_TIMES_S:
                d = np.interp(t0 + dt, t, stepped["nz_g"]) - np.interp(
                    t0 + dt, base["t_s"], base["nz_g"]
                )
                frac.append(float(d / STEP_G))
            out[f"K_N={kn:g} h={height:g}ft"] = {
                "K_N": kn,
                "height_ft": height,
                "keas": keas0,
                "fraction_of_step": dict(zip([str(x) for x in STEP_TIMES_S], frac, strict=True)),
            }
    return out


def _gains(text: str) -> list[float]:
    """``"0.1,0.2"`` -> [0.1, 0.2] (argparse type: every K_N a finite number > 0)."""
    try:
        kns = [float(x) for x in text.split(",")]
    except ValueError:
        kns = []
    if not kns or not all(0 < k < math.inf for k in kns):
        raise argparse.ArgumentTypeError(
            f"bad K_N list {text!r}: comma-separated gains > 0 (rad/s per g), e.g. 0.1,0.2"
        )
    return kns


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    g = sub.add_parser("gusts")
    g.add_argument("--flights", type=int, default=40)
    g.add_argument("--turbulence", default="moderate", choices=("light", "moderate", "severe"))
    g.add_argument("--json", default=None)
    s = sub.add_parser("step")
    s.add_argument(
        "--kn", type=_gains, default="0.10,0.20,0.35", help="comma list of K_N > 0, rad/s per g"
    )
    s.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.what == "gusts":
        if args.flights < 2:
            ap.error("--flights must be at least 2")
        res = gusts(args.flights, args.turbulence)
        print(f"{res['flights']} flights, {res['turbulence']} turbulence alone, nominal i-loads")
        print("| metric | value |\n|---|---:|")
        print(f"| ok | {res['ok']} / {res['flights']} {res['statuses']} |")
        print(f"| still-air sink rate, ft/s | {res['still_air_sink_fps']:.2f} |")
        for k, v in res["sink_fps"].items():
            print(f"| sink rate {k}, ft/s | {v:.2f} |")
        print(
            f"| KEAS lost in the last 1.5 s | {res['keas_lost_mean']:.1f} ± {res['keas_lost_std']:.1f} |"
        )
        for k, v in res["spearman_rho_with_sink"].items():
            print(f"| Spearman rho(sink, {k}) | {v:+.2f} |")
    else:
        res = step(args.kn)
        head = " | ".join(f"{x:g} s" for x in STEP_TIMES_S)
        print(f"+{STEP_G:g} g step response of the CG load factor, fraction of the step\n")
        print(f"| K_N | at | KEAS | {head} |\n|---|---|---:|" + "---:|" * len(STEP_TIMES_S))
        for e in res.values():
            cells = " | ".join(f"{v:+.2f}" for v in e["fraction_of_step"].values())
            print(f"| {e['K_N']:.2f} | {e['height_ft']:g} ft | {e['keas']:.0f} | {cells} |")
    if args.json:
        from twin.version import source_state  # commit, clean tree, simulation version

        out = {"what": args.what, "result": res, "source": source_state()}
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return res


if __name__ == "__main__":
    main()
