"""PhaseSequencer on hand-made sensed states: the transitions and the attitude-hold latch."""

from __future__ import annotations

import pytest

from twin.guidance import sequencer
from twin.guidance.sequencer import PhaseSequencer
from twin.phases import Phase
from twin.state import SensedState

X_FLARE = 5000.0  # ft
H_FF = 30.0  # ft


def state(hdot_fps: float = -10.0, theta_rad: float = 0.1) -> SensedState:
    return SensedState(hdot_fps=hdot_fps, theta_rad=theta_rad)


@pytest.fixture
def seq() -> PhaseSequencer:
    return PhaseSequencer(X_FLARE, H_FF)


def test_steep_glide_until_the_flare_point_then_flare(seq):
    assert seq.advance(Phase.STEEP, X_FLARE - 0.01, 900.0, state()) is Phase.STEEP
    assert seq.advance(Phase.STEEP, X_FLARE, 900.0, state()) is Phase.FLARE
    # the height alone does not end the steep glide
    assert seq.advance(Phase.STEEP, 0.0, 10.0, state()) is Phase.STEEP


def test_final_flare_at_its_height_and_both_steps_in_one_cycle(seq):
    assert seq.advance(Phase.FLARE, X_FLARE + 10.0, H_FF + 0.01, state()) is Phase.FLARE
    assert seq.advance(Phase.FLARE, X_FLARE + 10.0, H_FF, state()) is Phase.FINAL_FLARE
    assert seq.advance(Phase.STEEP, X_FLARE, H_FF - 1.0, state()) is Phase.FINAL_FLARE


def test_phases_never_go_back(seq):
    # climbing back above h_final_flare, or an x before the flare point: no way back
    assert seq.advance(Phase.FINAL_FLARE, 0.0, 500.0, state()) is Phase.FINAL_FLARE
    assert seq.advance(Phase.FLARE, 0.0, 500.0, state()) is Phase.FLARE
    assert seq.advance(Phase.ROLLOUT, 0.0, 0.0, state()) is Phase.ROLLOUT


def test_attitude_hold_latches_at_the_time_to_contact(seq, monkeypatch):
    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.75)
    ff = Phase.FINAL_FLARE
    # 4 ft at 5 ft/s: 0.8 s to contact
    seq.advance(ff, 0.0, 4.0, state(hdot_fps=-5.0, theta_rad=0.2))
    assert not seq.attitude_hold and seq.theta_hold_rad == 0.0
    # 3.75 ft at 5 ft/s: 0.75 s -> latched at the attitude of that cycle
    assert seq.advance(ff, 0.0, 3.75, state(hdot_fps=-5.0, theta_rad=0.17)) is ff
    assert seq.attitude_hold and seq.theta_hold_rad == 0.17
    # latched: a climb (no contact ahead) and a new attitude change nothing
    seq.advance(ff, 0.0, 5.0, state(hdot_fps=3.0, theta_rad=0.25))
    assert seq.attitude_hold and seq.theta_hold_rad == 0.17


def test_attitude_hold_only_in_the_final_flare_and_off_at_zero(seq, monkeypatch):
    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.75)
    for phase in (Phase.FLARE, Phase.ROLLOUT):
        seq.advance(phase, 0.0 if phase is Phase.ROLLOUT else X_FLARE, 40.0, state(-200.0))
        assert not seq.attitude_hold
    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.0)
    seq.advance(Phase.FINAL_FLARE, 0.0, 0.5, state(hdot_fps=-5.0))
    seq.advance(Phase.FINAL_FLARE, 0.0, -1.0, state(hdot_fps=-5.0))  # sensed below the runway
    assert not seq.attitude_hold


def test_touchdown_is_rollout_at_the_contact_attitude(seq):
    assert seq.touchdown(0.16) is Phase.ROLLOUT
    assert seq.theta_hold_rad == 0.16
