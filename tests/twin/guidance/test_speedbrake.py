"""SpeedbrakeController: the glide's PI on KEAS, the join ramp, the flare's KEAS by height."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from twin.guidance import speedbrake
from twin.guidance.speedbrake import SpeedbrakeController
from twin.phases import Phase

DT = 0.04
RATE = 10.0  # deg/s: 0.4 deg a cycle


def controller() -> SpeedbrakeController:
    """ALIP's KEAS by height 200 kt at the runway + 0.1 kt/ft, up to a 1,000 ft flare point."""
    ref = SimpleNamespace(keas_at_h=[200.0 + 0.1 * h for h in range(1001)], h_keas_top=1000.0)
    return SpeedbrakeController(ref, DT, RATE)


def test_steep_glide_pi_on_keas():
    sb = controller()
    k, ki = speedbrake.K_SB, speedbrake.K_SBI
    # 5 kt fast: proportional 2 deg/kt now, the integral 0.2 deg/kt s from the next cycle
    assert sb.command(Phase.STEEP, 50.0, 280.0, 5000.0, 285.0) == pytest.approx(50.0 + k * 5)
    assert sb.glide_int_deg == pytest.approx(ki * 5 * DT)
    got = sb.command(Phase.STEEP, 50.0, 280.0, 5000.0, 285.0)
    assert got == pytest.approx(50.0 + k * 5 + ki * 5 * DT)
    assert sb.last_deg == got
    assert sb.command(Phase.STEEP, 50.0, 280.0, 5000.0, 280.0) == pytest.approx(
        50.0 + 2 * ki * 5 * DT
    )


def test_stops_and_anti_windup():
    sb = controller()
    assert sb.command(Phase.STEEP, 5.0, 280.0, 5000.0, 270.0) == 0.0  # 10 kt slow: closed
    assert sb.glide_int_deg == 0.0  # on the stop, pushed further: no integration
    top = speedbrake.SB_MAX_DEG
    assert sb.command(Phase.STEEP, top, 280.0, 5000.0, 285.0) == top
    assert sb.glide_int_deg == 0.0
    sb.command(Phase.STEEP, 5.0, 280.0, 5000.0, 281.0)  # inside the range: integrates
    assert sb.glide_int_deg == pytest.approx(speedbrake.K_SBI * DT)


def test_join_ramps_to_the_schedule_at_alip_rate():
    sb = controller()
    sb.command(Phase.STEEP, 50.0, 280.0, 5000.0, 285.0)  # last command 60 deg
    sb.join(40.0)
    assert sb.offset_deg == pytest.approx(20.0)
    low = 10.0  # below SB_HOLD_FT: the schedule and the ramp alone
    out = [sb.command(Phase.FLARE, 40.0, 0.0, low, 999.0) for _ in range(60)]
    assert out[0] == pytest.approx(60.0 - 0.4) and out[1] == pytest.approx(60.0 - 0.8)
    assert out[-1] == 40.0 and sb.offset_deg == 0.0  # joined after 20 / 0.4 = 50 cycles


def test_flare_keas_correction_by_height_and_held_low():
    sb = controller()
    k, ki = speedbrake.K_SB, speedbrake.K_SBI
    # at 500 ft ALIP flies 250 kt: 5 kt slow closes the panels by 10 deg
    assert sb.command(Phase.FLARE, 30.0, 0.0, 500.0, 245.0) == pytest.approx(30.0 - k * 5)
    assert sb.flare_int_deg == pytest.approx(-ki * 5 * DT)
    trim = sb.keas_trim_deg
    assert trim == pytest.approx(-k * 5)
    # below SB_HOLD_FT the correction is held, whatever the speed
    h = speedbrake.SB_HOLD_FT - 1.0
    assert sb.command(Phase.FINAL_FLARE, 30.0, 0.0, h, 150.0) == pytest.approx(30.0 + trim)
    assert sb.command(Phase.FINAL_FLARE, 20.0, 0.0, h, 260.0) == pytest.approx(20.0 + trim)
    assert sb.flare_int_deg == pytest.approx(-ki * 5 * DT)
