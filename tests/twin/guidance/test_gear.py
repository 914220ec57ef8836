"""GearLogic: down at h_gear, then latched down."""

from __future__ import annotations

from twin.guidance.gear import GearLogic


def test_gear_goes_down_at_h_gear_and_stays_down():
    gear = GearLogic(300.0)
    assert gear.command(300.01) == 0.0 and gear.cmd == 0.0
    assert gear.command(300.0) == 1.0
    assert gear.command(5000.0) == 1.0  # a climb (or a bounce) does not raise it
    assert gear.cmd == 1.0
