"""Braking rollout model (twin/rollout.py) against hand calculations; the runway record."""

from __future__ import annotations

import math

import pytest

from twin.constants import G_FPS2, KT_PER_FPS
from twin.ground import RunwayRecord
from twin.rollout import RolloutParams, RolloutStart, braking_rollout

W = 215_000.0
M = W / G_FPS2
RHO = 0.0023769
S = 2690.0


def start(v_fps: float = 230.0, cd: float = 0.0, cl: float = 0.0, wind: float = 0.0, **kw):
    values = dict(
        v_ground_fps=v_fps,
        x_ft=5000.0,
        weight_lb=W,
        headwind_fps=wind,
        rho_slug_ft3=RHO,
        cd=cd,
        cl=cl,
        s_ref_ft2=S,
    )
    values.update(kw)
    return RolloutStart(**values)


#: Brakes on from the start (230 ft/s = 136 kt < 140 kt), no rolling friction, no chute.
BRAKES_ONLY = RolloutParams(mu_roll=0.0, chute=False)
#: The braking model without the drag chute (the closed forms below).
NO_CHUTE = RolloutParams(chute=False)


def test_constant_deceleration_matches_the_hand_calculation():
    """Drag and rolling friction zeroed: x = V^2 / (2 a), E = m V^2 / 2, t = V / a exactly."""
    r = braking_rollout(start(), BRAKES_ONLY)
    assert r.distance_ft == pytest.approx(230.0**2 / (2 * 8.0), rel=1e-12)
    assert r.brake_energy_ftlb == pytest.approx(0.5 * M * 230.0**2, rel=1e-12)
    assert r.time_s == pytest.approx(230.0 / 8.0, rel=1e-9)
    assert r.stop_x_ft == pytest.approx(5000.0 + r.distance_ft)
    assert r.brake_on_x_ft == 5000.0


def test_quadratic_drag_matches_the_closed_form():
    """m V dV/dx = -(A + B V^2): x = m / (2 B) ln(1 + B V0^2 / A), E = F_b x."""
    cd = 0.13
    r = braking_rollout(start(cd=cd), NO_CHUTE)
    a_force = 0.02 * W + M * 8.0  # rolling + brakes
    b = 0.5 * RHO * S * cd
    x = M / (2.0 * b) * math.log(1.0 + b * 230.0**2 / a_force)
    assert r.distance_ft == pytest.approx(x, rel=1e-9)
    assert r.brake_energy_ftlb == pytest.approx(M * 8.0 * x, rel=1e-9)


def test_more_drag_stops_shorter_with_less_brake_energy():
    runs = [
        braking_rollout(start(v_fps=280.0, cd=cd), NO_CHUTE) for cd in (0.0, 0.05, 0.10, 0.15, 0.20)
    ]
    d = [r.distance_ft for r in runs]
    e = [r.brake_energy_ftlb for r in runs]
    assert all(a > b for a, b in zip(d, d[1:], strict=False))
    assert all(a > b for a, b in zip(e, e[1:], strict=False))
    # no drag: the run above the brake-on speed is rolling friction only, then brakes
    v_b = 140.0 / KT_PER_FPS
    mu_g = 0.02 * G_FPS2
    hand = (280.0**2 - v_b**2) / (2 * mu_g) + v_b**2 / (2 * (mu_g + 8.0))
    assert d[0] == pytest.approx(hand, rel=1e-9)
    assert e[0] == pytest.approx(M * 8.0 * v_b**2 / (2 * (mu_g + 8.0)), rel=1e-9)


def test_brakes_come_on_at_the_brake_on_speed():
    r = braking_rollout(start(v_fps=280.0, cd=0.1))
    assert 5000.0 < r.brake_on_x_ft < r.stop_x_ft
    late = braking_rollout(start(v_fps=280.0, cd=0.1), RolloutParams(brake_on_kt=100.0))
    assert late.brake_energy_ftlb < r.brake_energy_ftlb  # braking from lower speed
    assert late.distance_ft > r.distance_ft


def test_headwind_shortens_the_run_and_lift_lightens_the_wheels():
    still = braking_rollout(start(v_fps=280.0, cd=0.13))
    head = braking_rollout(start(v_fps=280.0, cd=0.13, wind=20.0))
    assert head.distance_ft < still.distance_ft  # more airspeed: more drag at the same V
    # lift unloads the wheels: less rolling friction, a longer run (brakes not friction-limited)
    lifted = braking_rollout(start(v_fps=280.0, cd=0.13, cl=0.3))
    assert lifted.distance_ft > still.distance_ft


def test_friction_limits_the_brakes():
    """mu_brake N below m a: the brake force is mu_brake W (no lift), x = V^2 / (2 mu g)."""
    p = RolloutParams(mu_roll=0.0, mu_brake=0.1, brake_decel_fps2=8.0, chute=False)
    r = braking_rollout(start(), p)
    assert r.distance_ft == pytest.approx(230.0**2 / (2 * 0.1 * G_FPS2), rel=1e-12)
    assert r.brake_energy_ftlb == pytest.approx(0.5 * M * 230.0**2, rel=1e-12)


def test_no_retarding_force_is_an_error_and_bad_input_is_named():
    with pytest.raises(ValueError, match="would not stop"):
        braking_rollout(start(), RolloutParams(mu_roll=0.0, brake_on_kt=0.0, chute=False))
    with pytest.raises(ValueError, match="brake_decel_fps2"):
        RolloutParams(brake_decel_fps2=-1.0)
    with pytest.raises(ValueError, match="weight_lb"):
        start(weight_lb=0.0)
    with pytest.raises(ValueError, match="cd"):
        start(cd=math.nan)
    with pytest.raises(ValueError, match="chute_full_s"):
        RolloutParams(chute_reefed_s=3.0, chute_full_s=2.0)
    with pytest.raises(ValueError, match="chute_jettison_kt"):
        RolloutParams(chute_jettison_kt=250.0)
    with pytest.raises(ValueError, match="chute must be a bool"):
        RolloutParams(chute=1)


# ---------------------------------------------------------------------- the drag chute
def test_open_chute_from_the_start_matches_the_closed_form():
    """Chute fully open from the command and never jettisoned: the time-integrated opening
    and the speed-integrated rest give m V dV/dx = -(A + B V^2) with B the aero and chute drag."""
    cd, cds = 0.13, 600.0
    p = RolloutParams(
        chute_cds_ft2=cds, chute_reefed_fraction=1.0, chute_reefed_s=0.0, chute_jettison_kt=0.0
    )
    r = braking_rollout(start(cd=cd), p)
    a_force = 0.02 * W + M * 8.0
    b = 0.5 * RHO * (S * cd + cds)
    x = M / (2.0 * b) * math.log(1.0 + b * 230.0**2 / a_force)
    assert r.distance_ft == pytest.approx(x, rel=1e-9)
    assert r.brake_energy_ftlb == pytest.approx(M * 8.0 * x, rel=1e-9)
    assert r.time_s == pytest.approx(
        M / math.sqrt(a_force * b) * math.atan(230.0 * math.sqrt(b / a_force)), rel=1e-9
    )
    assert r.chute_deploy_kt == pytest.approx(230.0 * KT_PER_FPS)


def test_chute_shortens_the_run_and_saves_brake_energy():
    """Orbiter-class numbers: 215 klb, nose-gear contact at 150-180 kt, three-point aero."""
    for v_kt in (150.0, 165.0, 180.0):
        s = start(v_fps=v_kt / KT_PER_FPS, cd=0.12, cl=0.05)
        with_chute, without = braking_rollout(s), braking_rollout(s, NO_CHUTE)
        saved = without.distance_ft - with_chute.distance_ft
        assert 400.0 < saved < 2_500.0, (v_kt, saved)
        assert with_chute.brake_energy_ftlb < without.brake_energy_ftlb
        assert with_chute.time_s < without.time_s
        assert with_chute.chute_deploy_kt == pytest.approx(v_kt)
        assert 5000.0 < with_chute.brake_on_x_ft < with_chute.stop_x_ft
    # a bigger chute stops shorter; a reefed-only chute lies between none and the default
    s = start(v_fps=280.0, cd=0.12)
    runs = [braking_rollout(s, RolloutParams(chute_cds_ft2=a)) for a in (0.0, 300.0, 628.0, 900.0)]
    d = [r.distance_ft for r in runs]
    assert all(a > b for a, b in zip(d, d[1:], strict=False))
    assert d[0] == pytest.approx(braking_rollout(s, NO_CHUTE).distance_ft, rel=1e-12)


def test_chute_waits_for_its_deploy_limit_and_not_below_its_jettison_speed():
    fast = braking_rollout(start(v_fps=260.0 / KT_PER_FPS, cd=0.1))
    assert fast.chute_deploy_kt == pytest.approx(230.0)
    slow_start = start(v_fps=50.0 / KT_PER_FPS, cd=0.1)
    slow = braking_rollout(slow_start)
    assert math.isnan(slow.chute_deploy_kt)
    assert slow.distance_ft == braking_rollout(slow_start, NO_CHUTE).distance_ft


def test_chute_opening_converges_with_its_time_step():
    """Brakes come on during the opening (150 kt -> 140 kt): the default step is within a foot
    and a kJ-ish of a 20x finer one."""
    s = start(v_fps=150.0 / KT_PER_FPS, cd=0.12, cl=0.05)
    coarse = braking_rollout(s)
    fine = braking_rollout(s, RolloutParams(opening_steps=4000, steps=1000))
    assert coarse.distance_ft == pytest.approx(fine.distance_ft, abs=0.5)
    assert coarse.brake_on_x_ft == pytest.approx(fine.brake_on_x_ft, abs=0.5)
    assert coarse.brake_energy_ftlb == pytest.approx(fine.brake_energy_ftlb, rel=1e-5)


def test_runway_record_counts_bounces_longer_than_0_2_s():
    g = RunwayRecord()
    for _ in range(20):  # 0.20 s airborne: not a bounce
        g.main_gear(False)
    g.main_gear(True)
    assert g.bounce_count == 0 and not g.bounced
    for _ in range(21):  # 0.21 s: one bounce
        g.main_gear(False)
    for _ in range(50):  # the same spell goes on: still one
        g.main_gear(False)
    g.main_gear(True)
    for _ in range(30):
        g.main_gear(False)
    assert g.bounce_count == 2 and g.bounced
    g.height(0.4)
    g.height(0.1)
    assert g.bounce_height_ft == 0.4
    g.pitch_rate(-0.03, False)  # holding: not the derotation's
    g.pitch_rate(-0.02, True)
    g.pitch_rate(-0.01, True)
    g.pitch_rate(0.01, True)
    assert g.derotation_rate_dps == pytest.approx(0.02 * 180.0 / math.pi)
    assert g.hold_rate_dps == pytest.approx(0.03 * 180.0 / math.pi)


# ---------------------------------------------------------------------- through twin.fly
def test_flown_derotation_and_rollout_are_plausible(rigid):
    from twin.guidance.derotation import DEROTATION_KEAS

    td = rigid
    assert td.status == "ok", td.reason
    assert td.bounce_count == 0 and td.bounce_height_ft == 0.0 and not td.bounced
    # nose lowered below the derotation speed, a few seconds after touchdown
    assert 140.0 < td.nose_gear_keas < DEROTATION_KEAS
    assert 4.0 < td.end_s - td.time_s < 20.0
    assert 1.0 < td.derotation_rate_dps < 4.0  # commanded 1.5 deg/s (docs/twin.md)
    # orbiter rollouts 6,000-11,000 ft; brake energy tens to a few hundred M ft*lb
    assert 6_000.0 < td.rollout_ft < 11_000.0
    assert td.stop_x_ft == pytest.approx(td.downrange_ft + td.rollout_ft)
    assert 2e7 < td.brake_energy_ftlb < 3e8
    assert 1.0 < td.nz_flare_max_g <= td.nz_max_g


def test_more_drag_rolls_out_shorter(rigid):
    import twin
    from tests.twin.conftest import OFF, flight

    draggy = flight(twin.Vehicle(drag=1.1), OFF)
    assert draggy.status == "ok", draggy.reason
    assert draggy.rollout_ft < rigid.rollout_ft - 200.0
    assert draggy.brake_energy_ftlb < rigid.brake_energy_ftlb


def test_heavy_weight_derotates_at_the_same_speed_and_needs_more_braking(rigid):
    import twin
    from tests.twin.conftest import OFF, flight

    heavy = flight(twin.Vehicle(weight_lb=235_000.0), OFF)
    assert heavy.status == "ok", heavy.reason
    # the same derotation speed (docs/twin.md): the nose comes down within a few knots
    assert abs(heavy.nose_gear_keas - rigid.nose_gear_keas) < 5.0
    assert heavy.brake_energy_ftlb > rigid.brake_energy_ftlb  # more mass to stop
