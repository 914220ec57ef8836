"""PitchLoop on hand-made sensed states: load factor -> pitch rate -> elevon PI, attitude hold."""

from __future__ import annotations

import math

import pytest

from twin.constants import G_FPS2
from twin.guidance import inner_loop
from twin.guidance.inner_loop import PitchLoop
from twin.phases import Phase
from twin.state import SensedState

DT = 0.04
GAMMA = -0.3  # rad
R2D = 180.0 / math.pi


def state(**over: float) -> SensedState:
    """On the glide at 1 g along the path, wings level, no pitch rate."""
    values = dict(theta_rad=0.0, gamma_rad=GAMMA, vt_fps=400.0, nz_sensed_g=math.cos(GAMMA))
    values.update(over)
    return SensedState(**values)


def elevon(pl: PitchLoop, s: SensedState, dnz=0.0, qs=1.0, phase=Phase.STEEP, hold=False, th=0.0):
    return pl.elevon(phase, hold, th, dnz, qs, s)


def test_on_the_load_factor_command_the_elevon_is_the_trim():
    pl = PitchLoop(DT, 3.0)
    assert elevon(pl, state()) == 3.0
    assert pl.nz_cmd == math.cos(GAMMA) and pl.elev_int_deg == 3.0


def test_pitch_rate_error_pi():
    q_err_deg = 1.0
    for qs in (1.0, 0.5):
        pl = PitchLoop(DT, 3.0)
        got = elevon(pl, state(q_sensed_rad_s=math.radians(q_err_deg)), qs=qs)
        integral = 3.0 + inner_loop.K_QI * qs * q_err_deg * DT
        assert pl.elev_int_deg == pytest.approx(integral)
        assert got == pytest.approx(integral + inner_loop.K_Q * qs * q_err_deg)


def test_load_factor_shortfall_asks_for_pitch_rate_and_dnz_adds_the_pull_up_rate():
    pl = PitchLoop(DT, 0.0)
    got = elevon(pl, state(nz_sensed_g=math.cos(GAMMA) - 0.1))
    q_c_deg = inner_loop.K_N * 0.1 * R2D  # deg/s
    assert got == pytest.approx(-(inner_loop.K_Q + inner_loop.K_QI * DT) * q_c_deg)
    pl = PitchLoop(DT, 0.0)
    got = elevon(pl, state(nz_sensed_g=math.cos(GAMMA) + 0.2, vt_fps=50.0), dnz=0.2)
    assert pl.nz_cmd == pytest.approx(math.cos(GAMMA) + 0.2)
    q_c_deg = G_FPS2 * 0.2 / 100.0 * R2D  # steady pull-up rate, V floored at 100 ft/s
    assert got == pytest.approx(-(inner_loop.K_Q + inner_loop.K_QI * DT) * q_c_deg)


def test_banked_load_factor_command_with_its_floor():
    pl = PitchLoop(DT, 0.0)
    elevon(pl, state(phi_rad=math.radians(30.0)))
    assert pl.nz_cmd == pytest.approx(math.cos(GAMMA) / math.cos(math.radians(30.0)))
    elevon(pl, state(phi_rad=math.radians(80.0)))
    assert pl.nz_cmd == pytest.approx(math.cos(GAMMA) / 0.5)


def test_attitude_hold_and_rollout_fly_the_attitude():
    for phase, hold in ((Phase.FINAL_FLARE, True), (Phase.ROLLOUT, False)):
        pl = PitchLoop(DT, 0.0)
        s = state(theta_rad=0.15, nz_sensed_g=0.4)  # load-factor error ignored
        got = elevon(pl, s, dnz=0.5, phase=phase, hold=hold, th=0.2)
        assert pl.nz_cmd == 0.4
        q_c_deg = inner_loop.K_THETA * 0.05 * R2D
        assert got == pytest.approx(-(inner_loop.K_Q + inner_loop.K_QI * DT) * q_c_deg)


def test_the_derotation_rate_command_replaces_the_attitude_hold():
    pl = PitchLoop(DT, 0.0)
    s = state(theta_rad=0.15, nz_sensed_g=1.0)
    q_c = -math.radians(1.5)  # 1.5 deg/s nose down, whatever the attitude error
    got = pl.elevon(Phase.ROLLOUT, False, 0.2, 0.0, 1.0, s, 0.0, q_c)
    assert (inner_loop.K_Q_RUNWAY, inner_loop.K_QI_RUNWAY) == (2.0, 3.0)
    k = inner_loop.K_Q_RUNWAY + inner_loop.K_QI_RUNWAY * DT  # derotating: the runway's PI
    assert got == pytest.approx(k * 1.5)  # trailing edge down: nose down
    # NaN: no rate command, the attitude hold's (with the airborne gains: the hold)
    nan = PitchLoop(DT, 0.0).elevon(Phase.ROLLOUT, False, 0.2, 0.0, 1.0, s, 0.0, math.nan)
    k_hold = inner_loop.K_Q + inner_loop.K_QI * DT
    assert nan == pytest.approx(-k_hold * inner_loop.K_THETA * 0.05 * R2D)


def test_tail_scrape_limit_in_the_final_flare_and_rollout_only():
    theta = math.radians(inner_loop.THETA_MAX_DEG)
    s = state(theta_rad=theta, nz_sensed_g=math.cos(GAMMA) - 0.5)  # asks for a pull-up
    for phase in (Phase.FINAL_FLARE, Phase.ROLLOUT):
        assert elevon(PitchLoop(DT, 0.0), s, phase=phase, th=theta + 0.1) == pytest.approx(0.0)
    assert elevon(PitchLoop(DT, 0.0), s, phase=Phase.FLARE) < -1.0


def test_integrator_limits():
    pl = PitchLoop(DT, 19.9)
    for _ in range(10):
        elevon(pl, state(q_sensed_rad_s=1.0))
    assert pl.elev_int_deg == 20.0
    pl = PitchLoop(DT, -34.9)
    for _ in range(10):
        elevon(pl, state(q_sensed_rad_s=-1.0))
    assert pl.elev_int_deg == -35.0
