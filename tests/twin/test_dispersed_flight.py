"""Dispersions in flight: each source moves the landing the right way; the runway statuses."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import pytest

import alip
import twin
from twin.dispersions import Dispersions, flight_inputs


@pytest.fixture(scope="module")
def ref():
    return alip.solve(alip.ILoads.nominal())


@pytest.fixture(scope="module")
def still(ref):
    return twin.fly(ref)


def test_nominal_draw_flies_exactly_like_twin_fly(ref, still):
    veh, dist = flight_inputs(Dispersions.none().draw(7, 3), twin.Vehicle(), ref.touchdown.time_s)
    assert veh == twin.Vehicle() and dist == twin.Disturbances()
    td = twin.fly(ref, vehicle=veh, disturbances=dist)
    assert replace(td, wall_s=0.0) == replace(still, wall_s=0.0)


def test_headwind_lands_shorter_and_slower_over_the_ground(ref, still):
    td = twin.fly(ref, disturbances=twin.Disturbances(headwind_kt=15.0, wind_shear_exponent=1 / 7))
    assert td.status == "ok", td.reason
    assert td.downrange_ft < still.downrange_ft - 200.0
    assert td.horizontal_velocity_kt < still.horizontal_velocity_kt - 10.0


def test_sheared_wind_differs_from_a_constant_one(ref):
    const = twin.fly(ref, disturbances=twin.Disturbances(headwind_kt=15.0))
    shear = twin.fly(
        ref, disturbances=twin.Disturbances(headwind_kt=15.0, wind_shear_exponent=1 / 7)
    )
    # the 1/7 profile has 15 kt at 20 ft and more above: more headwind on the way down, shorter
    assert shear.downrange_ft < const.downrange_ft


def test_heavier_touches_down_faster(ref, still):
    # the flare's speedbrake trim bleeds most of the extra energy; faster it still is
    td = twin.fly(ref, vehicle=twin.Vehicle(weight_lb=230_000.0))
    assert td.status == "ok", td.reason
    assert td.keas > still.keas + 1.0


def test_altitude_bias_moves_touchdown_as_its_sign_says(ref, still):
    # the radar altimeter reads high: guidance thinks it is higher and flies lower, touches
    # down earlier; reading low, it floats and touches down later
    high = twin.Disturbances(sensors=twin.SensorErrors(altitude_bias_ft=5.0))
    low = twin.Disturbances(sensors=twin.SensorErrors(altitude_bias_ft=-5.0))
    td_high, td_low = twin.fly(ref, disturbances=high), twin.fly(ref, disturbances=low)
    assert td_high.downrange_ft < still.downrange_ft < td_low.downrange_ft


def test_cg_and_control_scales_change_the_flight_but_land(ref, still):
    for vehicle in (
        twin.Vehicle(cg_dx_in=8.0),
        twin.Vehicle(elevon=0.9),
        twin.Vehicle(speedbrake=1.1),
        twin.Vehicle(ground_effect=0.5),
    ):
        td = twin.fly(ref, vehicle=vehicle)
        assert td.status == "ok", (vehicle, td.reason)
        assert td.sink_rate_fps != still.sink_rate_fps


def test_more_speedbrake_effectiveness_lands_slower(ref, still):
    td = twin.fly(ref, vehicle=twin.Vehicle(speedbrake=1.2))
    assert td.keas < still.keas


def test_updraft_gust_before_the_flare_lands_long(ref, still):
    gust = twin.Gust(vertical_fps=10.0, horizontal_fps=0.0, start_s=ref.touchdown.time_s - 25.0)
    td = twin.fly(ref, disturbances=twin.Disturbances(gust=gust))
    assert td.status == "ok" and td.downrange_ft != still.downrange_ft


def test_runway_statuses(ref, still):
    short = twin.fly(
        ref, runway=twin.Runway(length_ft=2_000.0, zone_start_ft=500.0, zone_end_ft=1_500.0)
    )
    assert short.status == "overrun" and "floated past the runway end" in short.reason
    assert short.time_s < still.time_s  # stopped while still airborne
    narrow = twin.fly(
        ref,
        disturbances=twin.Disturbances(crosswind_kt=10.0),
        runway=twin.Runway(width_ft=0.001),
    )
    assert narrow.status == "off_side"
    starved = twin.fly(ref, vehicle=twin.Vehicle(drag=1.25))
    assert starved.downrange_ft < still.downrange_ft


def test_same_draw_is_bit_identical_in_another_process(ref):
    d = Dispersions.default()
    veh, dist = flight_inputs(d.draw(11, 4), twin.Vehicle(), ref.touchdown.time_s)
    here = twin.fly(ref, vehicle=veh, disturbances=dist).to_dict()
    code = (
        "import json, alip, twin;"
        "from twin.dispersions import Dispersions, flight_inputs;"
        "r = alip.solve(alip.ILoads.nominal());"
        "v, d = flight_inputs(Dispersions.default().draw(11, 4), twin.Vehicle(), r.touchdown.time_s);"
        "t = twin.fly(r, vehicle=v, disturbances=d).to_dict(); t.pop('wall_s');"
        "print(json.dumps(t))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    here.pop("wall_s")
    assert json.loads(out.stdout.strip().splitlines()[-1]) == here
