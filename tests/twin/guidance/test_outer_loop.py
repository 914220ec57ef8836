"""OuterLoop on a hand-made reference grid: the ALGNCZ path law, feed-forward, final flare."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from twin.constants import G_FPS2
from twin.guidance import outer_loop
from twin.guidance.outer_loop import OuterLoop
from twin.phases import Phase

DT = 0.04
N = 2001


def grid() -> SimpleNamespace:
    """A 2 ft grid from x = 0: a straight -0.1 slope from 1000 ft, curvature growing with x."""
    xs = [2.0 * k for k in range(N)]
    return SimpleNamespace(
        x0=0.0,
        inv_dx=0.5,
        n=N,
        h=[1000.0 - 0.1 * x for x in xs],
        slope=[-0.1] * N,
        curv=[1e-7 * x for x in xs],
    )


def loop() -> OuterLoop:
    return OuterLoop(grid(), DT, hdot_final_fps=-3.0, tau_final_flare_s=2.0)


def dnz(ol: OuterLoop, phase: Phase, x: float, h: float, hdot: float, vg=400.0, vt=420.0):
    u = x * 0.5
    i = int(u)
    return ol.dnz(phase, i, u - i, x, h, hdot, vg, vt)


def test_on_the_path_no_command():
    ol = loop()
    assert dnz(ol, Phase.STEEP, 100.0, 990.0, -40.0) == 0.0
    assert ol.h_ref == 990.0 and ol.hdot_ref == pytest.approx(-40.0)


def test_height_error_proportional_and_integral_with_their_saturations(monkeypatch):
    monkeypatch.setattr(outer_loop, "DNZ_LIMIT_G", 5.0)  # 300 ft saturation: 1.44 g
    k_h, k_hi = outer_loop.K_H, outer_loop.K_HI
    ol = loop()
    # 100 ft low: proportional on 100 ft, integral on 50 ft (its saturation)
    assert dnz(ol, Phase.STEEP, 100.0, 890.0, -40.0) == pytest.approx(k_h * 100 + k_hi * 50 * DT)
    assert ol.path_int_g == pytest.approx(k_hi * 50 * DT)
    ol = loop()
    low = dnz(ol, Phase.STEEP, 100.0, -10.0, -40.0)  # 1000 ft low: 300 ft saturation
    assert low == pytest.approx(k_h * 300 + k_hi * 50 * DT)
    high = dnz(loop(), Phase.STEEP, 100.0, 1010.0, -40.0)  # 20 ft high
    assert high == pytest.approx(-(k_h * 20 + k_hi * 20 * DT))


def test_sink_rate_error_and_the_one_g_limit():
    ol = loop()
    assert dnz(ol, Phase.STEEP, 100.0, 990.0, -50.0) == pytest.approx(outer_loop.K_HDOT * 10.0)
    assert dnz(loop(), Phase.STEEP, 100.0, 990.0, -400.0) == outer_loop.DNZ_LIMIT_G
    assert dnz(loop(), Phase.STEEP, 100.0, 990.0, 400.0) == -outer_loop.DNZ_LIMIT_G


def test_flare_adds_the_curvature_feed_forward_ahead():
    vg, vt = 400.0, 420.0
    x = 100.0
    steep = dnz(loop(), Phase.STEEP, x, 990.0, -40.0, vg, vt)
    flare = dnz(loop(), Phase.FLARE, x, 990.0, -40.0, vg, vt)
    x_ahead = x + vg * outer_loop.FF_LEAD_S  # 340 ft: curvature 3.4e-5 /ft
    ff = vt * vg * (1.0 / (1.0 + 0.01)) * 1e-7 * x_ahead / G_FPS2
    assert flare - steep == pytest.approx(ff, rel=1e-12)


def test_final_flare_tracks_alip_sink_rate_law_with_the_integral_carried():
    ol = loop()
    # hdot_ref = hdot_final - h / tau = -3 - 10 / 2 = -8 ft/s; 6 ft/s sink: 2 ft/s too slow
    got = dnz(ol, Phase.FINAL_FLARE, 3000.0, 10.0, -6.0)
    want = outer_loop.K_FF * (-8.0 + 6.0) + 6.0 / (2.0 * G_FPS2)
    assert got == pytest.approx(want)
    assert ol.h_ref == 10.0 and ol.hdot_ref == -8.0
    ol = loop()
    dnz(ol, Phase.STEEP, 100.0, 890.0, -40.0)  # integrate 100 ft low once
    carried = ol.path_int_g
    got = dnz(ol, Phase.FINAL_FLARE, 3000.0, -1.0, -3.0)  # sensed below 0: h_ref 0
    assert ol.h_ref == 0.0 and ol.hdot_ref == -3.0
    assert got == pytest.approx(3.0 / (2.0 * G_FPS2) + carried)


def test_rollout_commands_nothing():
    ol = loop()
    assert dnz(ol, Phase.ROLLOUT, 4000.0, 0.0, -2.0) == 0.0
    assert ol.h_ref == 0.0 and ol.hdot_ref == 0.0
