"""Monte Carlo statistics on synthetic flights (no JSBSim)."""

from __future__ import annotations

import numpy as np
import pytest

from sbo.landing.montecarlo.summary import OUTPUTS, Flight, Limits, output_statistics, summarize
from twin.runway import Runway


def _flight(i, status="ok", sink=2.0, keas=195.0, x=2500.0, y=0.0, pitch=10.0):
    outputs = None
    if status in ("ok", "undershoot", "overrun", "off_side"):
        outputs = dict.fromkeys(OUTPUTS, 0.0)
        outputs.update(
            sink_rate_fps=sink, keas=keas, downrange_ft=x, crossrange_ft=y, pitch_deg=pitch
        )
    return Flight(i, status, "", outputs, {"headwind_kt": float(i)})


def test_statistics_match_numpy():
    v = np.random.default_rng(0).normal(3.0, 1.0, 1000)
    s = output_statistics(list(v))
    assert s["mean"] == pytest.approx(v.mean())
    assert s["std"] == pytest.approx(v.std(ddof=1))
    assert s["p50"] == pytest.approx(np.median(v))
    assert s["p01"] < s["p50"] < s["p99"] < s["p99865"]


def test_statistics_of_nothing_are_none():
    assert output_statistics([])["mean"] is None


def test_exceedances_count_each_event_against_all_flights():
    flights = [
        _flight(0),
        _flight(1, sink=10.0),  # above the 9.6 ft/s structural limit
        _flight(2, keas=183.0),  # below 195 - 10
        _flight(3, x=800.0),  # short of the touchdown zone
        _flight(4, pitch=16.0),  # tail strike
        _flight(5, status="crashed"),
        _flight(6, status="undershoot", x=-20.0),
        _flight(7),
    ]
    doc = summarize(flights, Runway(), Limits(), {"turbulence": "moderate"})
    e = doc["exceedance"]
    assert doc["n"] == 8
    assert doc["statuses"] == {"crashed": 1, "ok": 6, "undershoot": 1}
    assert e["sink_above_structural_limit"] == pytest.approx(1 / 8)
    assert e["keas_outside_window"] == pytest.approx(1 / 8)
    assert e["outside_touchdown_zone"] == pytest.approx(2 / 8)  # flight 3 and the undershoot
    assert e["tail_strike"] == pytest.approx(1 / 8)
    assert e["any_failure"] == pytest.approx(2 / 8)
    assert set(doc["outputs"]) == set(OUTPUTS)
    assert doc["outputs"]["sink_rate_fps"]["mean"] == pytest.approx(np.mean([2, 10, 2, 2, 2, 2, 2]))
