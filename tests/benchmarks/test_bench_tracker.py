"""The tracker analysis reproduces the load-factor loop's wrong-way step response."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from twin.guidance import inner_loop

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"
_spec = importlib.util.spec_from_file_location("bench_tracker", BENCH / "bench_tracker.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


def test_step_response_dips_the_wrong_way_then_follows_the_command():
    kn0 = inner_loop.K_N
    res = bench.step([0.10])
    assert inner_loop.K_N == kn0  # the gain patch is undone
    for height in bench.STEP_HEIGHTS_FT:
        frac = list(res[f"K_N=0.1 h={height:g}ft"]["fraction_of_step"].values())
        assert frac[0] < -0.2  # elevon non-minimum phase: the nose-up elevon first drops n_z
        assert np.all(np.diff(frac) > 0)  # then the load factor rises ...
        assert 0.8 < frac[-1] < 1.2  # ... to the commanded step within 1.5 s


def test_window_features_of_a_synthetic_log():
    from twin.touchdown import LOG_COLUMNS, FlightLog, Touchdown

    t = np.arange(0.0, 10.0, 0.04)
    cols = {c: np.zeros_like(t) for c in LOG_COLUMNS}
    cols["t_s"] = t
    cols["keas"] = 200.0 - 2.0 * t  # loses 3 kt in 1.5 s
    cols["hdot_fps"] = -t  # sink rate grows 1 ft/s per s
    cols["nz_g"] = np.where(t > 8.5, 0.9, 1.0)
    cols["nz_cmd_g"] = np.ones_like(t)
    td = Touchdown("ok", "", sink_rate_fps=10.0, time_s=10.0, log=FlightLog(cols))
    f = bench._window_features(td)
    assert abs(f["keas_lost"] - 3.0) < 0.1
    assert abs(f["sink_1p5s_fps"] - 8.5) < 0.05
    assert abs(f["sink_3s_fps"] - 7.0) < 0.05
    assert abs(f["nz_shortfall_g"] + 0.1) < 0.01
