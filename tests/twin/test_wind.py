"""The steady wind and JSBSim's turbulence axes (twin/wind.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import twin
import twin.flight
from tests.twin.conftest import nominal_reference


class _RecordingFlight(twin.flight._Flight):
    """A flight that records JSBSim's turbulence rates and azimuth every control cycle."""

    def start(self) -> None:
        super().start()
        self.turb: list[tuple[float, float, float, float]] = []

    def control_cycle(self, step: int, h_cg_ft: float, f_gear_lbf: float) -> bool:
        fdm = self.fdm
        self.turb.append(
            (
                h_cg_ft,
                fdm["atmosphere/p-turb-rad_sec"],
                fdm["atmosphere/q-turb-rad_sec"],
                fdm["atmosphere/psiw-rad"],
            )
        )
        return super().control_cycle(step, h_cg_ft, f_gear_lbf)


def _turbulence(headwind_kt: float, crosswind_kt: float) -> tuple[np.ndarray, twin.Touchdown]:
    """(h, p_g, q_g, psiw) per control cycle of a moderate-turbulence flight (seed 3)."""
    dist = twin.Disturbances(
        headwind_kt=headwind_kt, crosswind_kt=crosswind_kt, turbulence="moderate", seed=3
    )
    flight = _RecordingFlight(nominal_reference(), twin.Vehicle(), dist, False, twin.Runway())
    td = flight.run()
    return np.array(flight.turb), td


@pytest.fixture(scope="module")
def head_and_cross():
    return _turbulence(10.0, 0.0), _turbulence(0.0, 10.0)


def test_pitch_gust_does_not_depend_on_the_wind_direction(head_and_cross):
    # JSBSim turns its turbulence by the steady wind's azimuth: a wind across the runway put the
    # roll gust (sigma ~12 deg/s near the ground) into pitch. The twin keeps the azimuth on the
    # runway, so a crosswind and a headwind of the same speed see the same pitch gust.
    sigma = {}
    for name, (rec, td) in zip(("head", "cross"), head_and_cross, strict=True):
        assert td.status == "ok", td.reason
        low = (rec[:, 0] > 5.0) & (rec[:, 0] < 60.0)
        assert low.sum() > 50
        sigma[name] = np.degrees(rec[low, 1:3].std(axis=0))  # (p_g, q_g), deg/s
        assert np.all(rec[:, 3] == 0.0)  # the turbulence azimuth never leaves the runway heading
        # MIL-F-8785C near the ground: the pitch gust is a fraction of the roll gust
        assert sigma[name][1] < 0.4 * sigma[name][0]
    assert sigma["cross"][1] == pytest.approx(sigma["head"][1], rel=0.25)


def test_the_wind_still_blows(head_and_cross):
    # the steady wind through JSBSim's gust channel acts as before: a crosswind drifts the
    # vehicle (the lateral loop holds the centre line within feet) and a headwind slows it
    (head, td_head), (cross, td_cross) = head_and_cross
    still = twin.fly(
        nominal_reference(), disturbances=twin.Disturbances(turbulence="moderate", seed=3)
    )
    assert td_head.horizontal_velocity_kt < still.horizontal_velocity_kt - 5.0
    assert math.isfinite(td_cross.crossrange_ft) and abs(td_cross.crossrange_ft) < 150.0
    assert td_cross.horizontal_velocity_kt == pytest.approx(still.horizontal_velocity_kt, abs=5.0)
