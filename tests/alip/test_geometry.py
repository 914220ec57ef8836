"""Geometry invariants over the whole i-load box (hypothesis)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from alip import ILoads, InfeasibleILoads
from alip.geometry import build_geometry

BOUNDS = np.array(list(ILoads.bounds().values()))
unit_box = st.lists(st.floats(0.0, 1.0), min_size=13, max_size=13)


def _iloads(u) -> ILoads:
    return ILoads.from_vector(BOUNDS[:, 0] + np.array(u) * (BOUNDS[:, 1] - BOUNDS[:, 0]))


def _geometry_or_skip(u):
    try:
        return build_geometry(_iloads(u))
    except InfeasibleILoads as exc:
        assume(False)
        raise AssertionError from exc


@settings(max_examples=150, deadline=None)
@given(unit_box)
def test_circle_is_tangent_to_the_steep_glide_at_h_cloop(u):
    g = _geometry_or_skip(u)
    # distance from the centre to the steep-glide line equals the radius
    g1 = math.atan(g.tan_steep)
    line_dist = (g.h_center_ft - (g.x_zero_ft - g.x_center_ft) * g.tan_steep) * math.cos(g1)
    assert line_dist == pytest.approx(g.r_flare_ft, rel=1e-9)
    eps = 1e-4
    h_before, h_after = g.altitude_ft(np.array([g.x_tangent_ft - eps, g.x_tangent_ft + eps]))
    assert h_before == pytest.approx(g.h_cloop_ft, abs=1e-3)
    assert h_after == pytest.approx(g.h_cloop_ft, abs=1e-3)
    s_before, s_after = g.slope(np.array([g.x_tangent_ft - eps, g.x_tangent_ft + eps]))
    assert s_before == pytest.approx(s_after, abs=1e-6)


@settings(max_examples=150, deadline=None)
@given(unit_box)
def test_exponential_joins_circle_with_continuous_height_and_slope(u):
    g = _geometry_or_skip(u)
    eps = 1e-5
    x = np.array([g.x_exp_ft - eps, g.x_exp_ft + eps])
    h = g.altitude_ft(x)
    s = g.slope(x)
    assert h[0] == pytest.approx(h[1], abs=1e-3)
    assert s[0] == pytest.approx(s[1], abs=1e-6)
    assert g.h_decay_ft > 0
    assert g.x_tangent_ft < g.x_exp_ft < g.x_center_ft


@settings(max_examples=150, deadline=None)
@given(unit_box)
def test_path_descends_monotonically_and_breakpoints_are_ordered(u):
    g = _geometry_or_skip(u)
    x = np.linspace(g.x_start_ft, g.x_final_flare_ft, 4000)
    h = g.altitude_ft(x)
    assert np.all(np.diff(h) < 0)
    assert np.all(g.slope(x) < 0)
    assert g.x_start_ft < g.x_flare_ft < g.x_tangent_ft < g.x_exp_ft < g.x_final_flare_ft
    assert g.altitude_ft(np.array([g.x_start_ft]))[0] == pytest.approx(g.h_start_ft)
    assert g.altitude_ft(np.array([g.x_final_flare_ft]))[0] == pytest.approx(
        g.h_final_flare_ft, abs=1e-6
    )
    assert g.altitude_ft(np.array([g.x_gear_ft]))[0] == pytest.approx(g.h_gear_ft, abs=1e-6)


def test_nominal_geometry_close_to_shuttle_values():
    g = build_geometry(ILoads.nominal())
    # SSV light/nominal: x_tangent -12171 ft, x_center ≈ -3300 ft, h_center ≈ 26,000 ft, h_decay ≈ 32 ft
    assert g.x_tangent_ft == pytest.approx(-12171, abs=2)
    assert g.x_center_ft == pytest.approx(-3313, abs=100)
    assert g.h_center_ft == pytest.approx(26035, abs=150)
    assert 10.0 < g.h_decay_ft < 99.0  # tens of feet
    assert 100.0 < g.h_exp_ft < 400.0


def test_too_small_radius_has_no_junction():
    with pytest.raises(InfeasibleILoads) as err:
        build_geometry(
            ILoads.nominal().replace(r_flare_ft=ILoads.bounds()["r_flare_ft"][0], h_cloop_ft=1750)
        )
    assert err.value.condition == "no_junction"
    assert "r_flare_ft" in str(err.value)
