"""Guidance and DAP on a sensed-state record, without JSBSim: phases, references, commands."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.twin.conftest import nominal_reference
from twin.guidance import Tracker
from twin.phases import Phase
from twin.state import SensedState

DT = 0.04


def at(fn, x_ft: float) -> float:
    """A reference sampler (vectorised, 1-element array for a scalar) at one x."""
    return float(np.ravel(fn(x_ft))[0])


def on_path(ref, x_ft: float, **over: float) -> SensedState:
    """State exactly on the reference at x (wings level, centre line, 1 g along the path)."""
    gamma = math.radians(at(ref.flight_path_deg, x_ft))
    keas = at(ref.speed_keas, x_ft)
    v = keas / 0.5924838  # sea level: true = equivalent airspeed, ft/s
    values = dict(
        x_ft=x_ft,
        h_ft=at(ref.altitude_ft, x_ft),
        hdot_fps=v * math.cos(gamma) * math.tan(gamma),
        vg_fps=v * math.cos(gamma),
        vt_fps=v,
        keas=keas,
        qbar_psf=0.5 * 0.0023768924 * v * v,
        gamma_rad=gamma,
        theta_rad=gamma + math.radians(5.0),
        nz_g=math.cos(gamma),
        nz_sensed_g=math.cos(gamma),
    )
    values.update(over)
    return SensedState(**values)


@pytest.fixture(scope="module")
def ref():
    return nominal_reference()


def test_on_the_steep_glide_the_commands_hold_the_reference(ref):
    tr = Tracker(ref, DT, 3.0)
    x = float(ref.x_start_ft) + 1000.0
    s = on_path(ref, x)
    elevon, sb, gear, ail, rud = tr.update(s)
    assert tr.phase is Phase.STEEP
    assert tr.h_ref == pytest.approx(s.h_ft, abs=0.05)  # 2 ft grid, linear interpolation
    assert tr.hdot_ref == pytest.approx(s.hdot_fps, rel=1e-3)
    assert tr.keas_ref == pytest.approx(s.keas, abs=0.01)
    # no path error: the load-factor command is the 1 g of the straight glide
    assert tr.nz_cmd == pytest.approx(math.cos(s.gamma_rad), abs=2e-3)
    assert sb == pytest.approx(at(ref.speedbrake_deg, x), abs=0.01)  # no speed error
    assert gear == 0.0
    assert ail == 0.0 and rud == 0.0  # wings level on the centre line
    assert elevon == pytest.approx(3.0, abs=0.1)  # the trim, as the rate error is ~0


def test_below_the_path_pulls_up_and_too_fast_opens_the_speedbrake(ref):
    x = float(ref.x_start_ft) + 1000.0
    nominal = Tracker(ref, DT, 3.0)
    nominal.update(on_path(ref, x))
    low = Tracker(ref, DT, 3.0)
    s = on_path(ref, x)
    low.update(on_path(ref, x, h_ft=s.h_ft - 100.0, keas=s.keas + 5.0))
    assert low.nz_cmd - nominal.nz_cmd == pytest.approx(0.0048 * 100.0 + 0.00012 * 50 * DT)
    assert low.speedbrake.last_deg - nominal.speedbrake.last_deg == pytest.approx(2.0 * 5.0)  # K_SB


def test_phases_flare_final_flare_and_rollout(ref):
    tr = Tracker(ref, DT, 3.0)
    x_flare = float(ref.geometry.x_flare_ft)
    tr.update(on_path(ref, x_flare - 10.0))
    assert tr.phase is Phase.STEEP
    tr.update(on_path(ref, x_flare + 10.0))
    assert tr.phase is Phase.FLARE
    h_ff = float(ref.iloads.h_final_flare_ft)
    tr.update(on_path(ref, x_flare + 20.0, h_ft=h_ff - 1.0))
    assert tr.phase is Phase.FINAL_FLARE
    # final flare: hdot reference of ALIP's law hdot_final - h / tau
    assert tr.hdot_ref == pytest.approx(
        float(ref.iloads.hdot_final_fps) - (h_ff - 1.0) / float(ref.tau_final_flare_s)
    )
    tr.touchdown(math.radians(9.0))
    assert tr.phase is Phase.ROLLOUT
    tr.update(on_path(ref, x_flare + 30.0, h_ft=0.5, theta_rad=math.radians(9.0)))
    assert tr.h_ref == 0.0 and tr.hdot_ref == 0.0


def test_gear_is_commanded_down_at_h_gear_and_stays_down(ref):
    tr = Tracker(ref, DT, 3.0)
    h_gear = float(ref.iloads.h_gear_ft)
    x = float(ref.x_start_ft) + 100.0
    assert tr.update(on_path(ref, x, h_ft=h_gear + 1.0))[2] == 0.0
    assert tr.update(on_path(ref, x, h_ft=h_gear))[2] == 1.0
    assert tr.update(on_path(ref, x, h_ft=h_gear + 500.0))[2] == 1.0


def test_rollout_ignores_the_height_and_levels_the_wings(ref):
    tr = Tracker(ref, DT, 3.0)
    tr.touchdown(math.radians(8.0))
    x = float(ref.touchdown.x_ft)
    # a bounce 1000 ft high is still rollout: guidance height 0 -> gear down
    elevon, sb, gear, ail, rud = tr.update(on_path(ref, x, h_ft=1000.0, y_ft=100.0))
    assert gear == 1.0
    assert ail == 0.0  # bank command 0 on the runway, whatever the offset
    flying = Tracker(ref, DT, 3.0)
    ail_air = flying.update(on_path(ref, float(ref.x_start_ft), y_ft=100.0))[3]
    assert ail_air < 0.0  # right of the centre line: bank left


def _in_final_flare(ref) -> tuple[Tracker, float]:
    tr = Tracker(ref, DT, 3.0)
    x_flare = float(ref.geometry.x_flare_ft)
    tr.update(on_path(ref, x_flare + 10.0))
    h_ff = float(ref.iloads.h_final_flare_ft) - 1.0
    tr.update(on_path(ref, x_flare + 20.0, h_ft=h_ff, hdot_fps=-10.0))  # 5.9 s to contact
    assert tr.phase is Phase.FINAL_FLARE and not tr.sequencer.attitude_hold
    return tr, x_flare + 30.0


def test_touchdown_attitude_hold_latches_at_the_time_to_contact(ref, monkeypatch):
    from twin.guidance import sequencer

    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.75)
    tr, x = _in_final_flare(ref)
    theta = math.radians(10.0)
    # 4 ft at 5 ft/s: 0.8 s to contact, still flying the load-factor loop
    tr.update(on_path(ref, x, h_ft=4.0, hdot_fps=-5.0, theta_rad=theta, nz_sensed_g=0.8))
    assert not tr.sequencer.attitude_hold
    assert tr.nz_cmd > 0.9  # the loop asks for more lift than the 0.8 g it has
    # 3.5 ft at 5 ft/s: 0.7 s -> the attitude it has is held, the load-factor error ignored
    tr.update(on_path(ref, x, h_ft=3.5, hdot_fps=-5.0, theta_rad=theta, nz_sensed_g=0.8))
    assert tr.sequencer.attitude_hold and tr.sequencer.theta_hold_rad == theta
    held = tr.update(on_path(ref, x, h_ft=3.0, hdot_fps=-5.0, theta_rad=theta, nz_sensed_g=0.5))
    same = tr.update(on_path(ref, x, h_ft=2.8, hdot_fps=-5.0, theta_rad=theta, nz_sensed_g=1.5))
    assert held[0] == pytest.approx(same[0])  # elevon: on attitude, not on the load factor
    # latched: climbing away (time to contact infinite) keeps the hold
    tr.update(on_path(ref, x, h_ft=5.0, hdot_fps=2.0, theta_rad=theta))
    assert tr.sequencer.attitude_hold
    # nose below the held attitude: pitch up (elevon more trailing-edge up = smaller)
    low = tr.update(on_path(ref, x, h_ft=2.0, hdot_fps=-5.0, theta_rad=theta - 0.05))[0]
    assert low < same[0]


def test_touchdown_attitude_hold_off_and_never_above_the_final_flare(ref, monkeypatch):
    from twin.guidance import sequencer

    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.0)
    tr, x = _in_final_flare(ref)
    tr.update(on_path(ref, x, h_ft=0.5, hdot_fps=-5.0))
    tr.update(on_path(ref, x, h_ft=-1.0, hdot_fps=-5.0))  # an altimeter bias: sensed below 0
    assert not tr.sequencer.attitude_hold
    monkeypatch.setattr(sequencer, "T_HOLD_S", 0.75)
    steep = Tracker(ref, DT, 3.0)  # on the steep glide a short time to contact means nothing
    steep.update(on_path(ref, float(ref.x_start_ft) + 100.0, h_ft=5.0, hdot_fps=-200.0))
    assert not steep.sequencer.attitude_hold


def test_below_the_flare_too_slow_closes_the_speedbrake_and_the_correction_holds_low(ref):
    # a headwind shortens the ground track: at a given height the vehicle is slow against ALIP's
    # plan; the speedbrake then closes below its schedule, by K_SB per kt (same PI as the glide)
    from twin.guidance import speedbrake

    x = ref.geometry.x_flare_ft + 3000.0
    tr = Tracker(ref, DT, 0.0)
    tr.update(on_path(ref, ref.geometry.x_flare_ft - 100.0))
    tr.update(on_path(ref, ref.geometry.x_flare_ft + 10.0))
    tr.speedbrake.offset_deg = 0.0
    on = on_path(ref, x)
    _, sb_on, *_ = tr.update(on)
    slow = on_path(ref, x, keas=on.keas - 5.0)
    _, sb_slow, *_ = tr.update(slow)
    assert sb_slow == pytest.approx(max(sb_on - 5.0 * speedbrake.K_SB, 0.0), abs=0.2)
    # below SB_HOLD_FT the correction no longer moves, whatever the speed
    low = on_path(ref, ref.touchdown.x_ft - 100.0)
    assert low.h_ft < speedbrake.SB_HOLD_FT
    tr.phase = Phase.FINAL_FLARE
    _, sb_low_a, *_ = tr.update(on_path(ref, ref.touchdown.x_ft - 100.0, keas=150.0))
    _, sb_low_b, *_ = tr.update(on_path(ref, ref.touchdown.x_ft - 99.0, keas=250.0))
    assert sb_low_a - tr.sb_ref == pytest.approx(sb_low_b - tr.sb_ref, abs=1e-9)


def test_a_patched_gain_changes_the_commands(ref, monkeypatch):
    from twin.guidance import inner_loop

    x = float(ref.x_start_ft) + 1000.0
    s = on_path(ref, x)
    s.nz_sensed_g -= 0.1  # 0.1 g short of the command
    base = Tracker(ref, DT, 3.0).update(s)[0]
    monkeypatch.setattr(inner_loop, "K_N", 2 * inner_loop.K_N)
    stiffer = Tracker(ref, DT, 3.0).update(s)[0]
    assert stiffer < base  # more pitch-up rate asked: elevon further trailing-edge up


def test_a_subclass_can_hook_the_outer_loop(ref):
    # benchmarks/bench_tracker.py steps the load-factor command through this hook
    seen = []

    from twin.guidance.outer_loop import OuterLoop

    class SteppedOuterLoop(OuterLoop):
        def dnz(self, phase, i, f, x_ft, h_ft, hdot_fps, vg_fps, vt_fps):
            dnz = super().dnz(phase, i, f, x_ft, h_ft, hdot_fps, vg_fps, vt_fps)
            seen.append(dnz)
            return dnz + 0.1

    class Stepped(Tracker):
        outer_loop_class = SteppedOuterLoop

    x = float(ref.x_start_ft) + 1000.0
    plain, stepped = Tracker(ref, DT, 3.0), Stepped(ref, DT, 3.0)
    plain.update(on_path(ref, x))
    stepped.update(on_path(ref, x))
    assert len(seen) == 1
    assert stepped.nz_cmd == pytest.approx(plain.nz_cmd + 0.1)


def test_rollout_opens_the_speedbrake_holds_then_derotates(ref):
    from twin.guidance.derotation import SB_ROLLOUT_DEG

    x = float(ref.touchdown.x_ft)
    theta = math.radians(9.0)
    tr = Tracker(ref, DT, 3.0, weight_lb=200_000.0)
    tr.touchdown(theta)
    ground = dict(h_ft=0.0, hdot_fps=0.0, theta_rad=theta, gamma_rad=0.0, nz_sensed_g=1.0)
    e_hold, sb, *_ = tr.update(on_path(ref, x, keas=195.0, **ground))
    assert sb == SB_ROLLOUT_DEG == 87.2  # weight on wheels: the panels open to their stop
    assert not tr.derotation.started
    assert tr.derotation.keas_start == 190.0
    # below the derotation speed the pitch-rate command leaves the hold (reached over the
    # onset, 1 s): the elevon goes trailing edge down (nose down) from the hold's setting
    tr2 = Tracker(ref, DT, 3.0, weight_lb=200_000.0)
    tr2.touchdown(theta)
    first, *_ = tr2.update(on_path(ref, x, keas=184.0, **ground))
    # (the hold asked K_THETA x 1 deg: the touchdown attitude less the 1 deg offset; the rate
    # command starts from one cycle's share of its onset, no step)
    assert tr2.derotation.started and 3.0 < first < e_hold
    for k in range(1, 25):
        e_derot, *_ = tr2.update(on_path(ref, x, keas=184.0, t_s=k * DT, **ground))
    assert e_derot > e_hold + 1.0
    # heavy: the same speed (a later derotation peaks faster in the twin, docs/twin.md)
    assert Tracker(ref, DT, 3.0, weight_lb=240_000.0).derotation.keas_start == 190.0
