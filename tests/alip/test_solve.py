"""alip.solve: energy solution, touchdown prediction, samplers, infeasibility."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import alip
from alip.atmosphere import G_FPS2
from alip.check import reintegrate
from alip.polar import SPEEDBRAKE_MAX_DEG


def test_nominal_touchdown_meets_the_targets(nominal_reference):
    ref = nominal_reference
    il = ref.iloads
    assert ref.touchdown.v_keas == pytest.approx(il.v_land_keas, abs=1e-3)
    assert ref.touchdown.hdot_fps == pytest.approx(il.hdot_final_fps, abs=1e-6)
    assert (
        1500.0 < ref.touchdown.x_ft < 3500.0
    )  # Shuttle touchdown zone ≈ 2500 ft past the threshold
    assert 60.0 < ref.touchdown.time_s < 100.0
    assert 8.0 < ref.touchdown.alpha_deg < 16.0
    assert 0.0 <= ref.speedbrake.final_deg <= SPEEDBRAKE_MAX_DEG
    assert 30.0 < ref.speedbrake.steep_deg < 80.0  # Shuttle OGS: ≈ 65 deg mid-range


def test_nominal_pullup_load_increment_is_shuttle_like(nominal_reference):
    ref = nominal_reference
    # Δn = V²/(gR) ≈ 0.3 g at 300 KEAS and R ≈ 26,000 ft
    assert ref.nz_pullup_g == pytest.approx(0.3, abs=0.07)
    x = np.array([ref.geometry.x_tangent_ft + 100.0])
    v_fps = 504.0
    assert v_fps**2 / (G_FPS2 * ref.geometry.r_flare_ft) == pytest.approx(0.3, abs=0.05)
    # on the circle h'' = 1/(R cos³γ): the path curvature is exactly 1/R
    cos_gamma = np.cos(np.radians(ref.flight_path_deg(x)[0]))
    assert ref.curvature_per_ft(x)[0] * cos_gamma**3 == pytest.approx(
        1.0 / ref.geometry.r_flare_ft, rel=1e-6
    )


def test_samplers_are_vectorised_continuous_and_reach_the_ground(nominal_reference):
    ref = nominal_reference
    x = np.linspace(ref.x_start_ft, ref.touchdown.x_ft, 5000)
    h = ref.altitude_ft(x)
    assert h.shape == x.shape
    assert h[0] == pytest.approx(ref.h_start_ft)
    assert h[-1] == pytest.approx(0.0, abs=1e-6)
    assert np.all(np.diff(h) <= 1e-9)
    assert np.max(np.abs(np.diff(h))) < 30.0  # no jumps (step ≈ 7.5 ft of x)
    gamma = ref.flight_path_deg(x)
    assert gamma[0] == pytest.approx(ref.iloads.gamma_steep_deg, abs=1e-6)
    assert np.max(np.abs(np.diff(gamma))) < 0.5
    v = ref.speed_keas(x)
    assert v[0] == pytest.approx(alip.atmosphere.keas_from_qbar(ref.qbar_ref_psf))
    assert v[-1] == pytest.approx(ref.iloads.v_land_keas, abs=0.01)
    sb = ref.speedbrake_deg(x)
    assert np.all((sb >= 0) & (sb <= SPEEDBRAKE_MAX_DEG))
    t = ref.time_s(x)
    assert np.all(np.diff(t) > 0)
    assert t[-1] == pytest.approx(ref.touchdown.time_s, abs=0.05)


def test_final_flare_law_joins_the_glide_and_ends_at_hdot_final(nominal_reference):
    ref = nominal_reference
    il = ref.iloads
    assert ref.final_flare_hdot_fps(0.0) == pytest.approx(il.hdot_final_fps)
    x_ff = ref.geometry.x_final_flare_ft
    v_fps = ref.speed_keas(np.array([x_ff]))[0] / alip.atmosphere.KT_PER_FPS
    hdot_glide = v_fps * np.sin(np.radians(ref.flight_path_deg(np.array([x_ff - 1.0]))[0]))
    assert ref.final_flare_hdot_fps(il.h_final_flare_ft) == pytest.approx(hdot_glide, rel=0.02)


def test_higher_landing_speed_needs_less_speedbrake():
    base = alip.ILoads.nominal()
    settings = [
        alip.solve(base.replace(v_land_keas=v)).speedbrake.final_deg for v in (185.0, 190.0, 195.0)
    ]
    assert settings[0] > settings[1] > settings[2]


def test_heavier_vehicle_needs_more_speedbrake():
    light = alip.load_vehicle()
    heavy = light.with_weight(light.weight_lb * 1.08)
    il = alip.ILoads.nominal()
    assert alip.solve(il, heavy).speedbrake.final_deg > alip.solve(il, light).speedbrake.final_deg


@pytest.mark.parametrize("index", range(4))
def test_reintegration_with_solve_ivp_agrees_within_one_knot(index):
    candidates = [r for r in _feasible(alip.ILoads.sobol(32, seed=7))][:4]
    ref = candidates[index]
    check = reintegrate(ref)
    assert abs(check.dv_kt) < 1.0
    assert abs(check.dx_ft) < 30.0


def test_reintegration_of_nominal(nominal_reference):
    check = reintegrate(nominal_reference)
    assert abs(check.dv_kt) < 1.0
    assert abs(check.dx_ft) < 30.0


def _feasible(iloads_list):
    for il in iloads_list:
        try:
            yield alip.solve(il)
        except alip.InfeasibleILoads:
            continue


def test_64_sobol_sets_solve_or_raise_infeasible_and_a_third_solve():
    # the engineering box: 39 % of 512 Sobol sets solve (docs/alip.md); 24 of these 64
    solved = 0
    for il in alip.ILoads.sobol(64, seed=0):
        try:
            ref = alip.solve(il)
        except alip.InfeasibleILoads as exc:
            assert exc.condition in {
                "no_junction",
                "flare_altitudes_out_of_order",
                "speedbrake_authority",
                "lift_coefficient",
                "load_factor",
                "energy_solution",
            }
            assert str(exc)
            continue
        solved += 1
        assert ref.touchdown.v_keas == pytest.approx(il.v_land_keas, abs=1e-2)
        assert ref.altitude_ft(np.array([ref.touchdown.x_ft]))[0] == pytest.approx(0.0, abs=1e-6)
    assert solved >= 20


def test_too_fast_landing_exceeds_speedbrake_authority():
    il = alip.ILoads.nominal().replace(
        v_land_keas=alip.ILoads.bounds()["v_land_keas"][1],
        qbar_ref_psf=alip.ILoads.bounds()["qbar_ref_psf"][0],
    )
    with pytest.raises(alip.InfeasibleILoads) as err:
        alip.solve(il)
    assert err.value.condition == "speedbrake_authority"
    assert "v_land_keas" in str(err.value)


def test_solve_rejects_non_iloads():
    with pytest.raises(alip.ILoadsError):
        alip.solve({"v_land_keas": 195})  # type: ignore[arg-type]


def test_solution_is_deterministic(nominal_reference):
    again = alip.solve(alip.ILoads.nominal())
    assert again.touchdown == nominal_reference.touchdown
    assert again.speedbrake == nominal_reference.speedbrake


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=13, max_size=13))
def test_in_bounds_iloads_solve_or_raise_infeasible_only(u):
    b = np.array(list(alip.ILoads.bounds().values()))
    il = alip.ILoads.from_vector(b[:, 0] + np.array(u) * (b[:, 1] - b[:, 0]))
    try:
        ref = alip.solve(il)
    except alip.InfeasibleILoads as exc:
        assert exc.condition and str(exc)
        return
    assert np.isfinite(ref.touchdown.x_ft)
    assert ref.touchdown.v_keas == pytest.approx(il.v_land_keas, abs=1e-2)


def test_references_stay_within_the_load_factor_limit():
    from alip.energy import NZ_LIMIT_G

    for il in alip.ILoads.sobol(48, seed=3):
        try:
            ref = alip.solve(il)
        except alip.InfeasibleILoads as exc:
            if exc.condition == "load_factor":
                assert f"{NZ_LIMIT_G} g limit" in str(exc)
            continue
        assert ref.nz_max_g <= NZ_LIMIT_G


def test_large_radius_small_sigma_exceeds_the_load_factor_limit():
    il = alip.ILoads.nominal().replace(r_flare_ft=34000.0, sigma_ft=600.0, v_land_keas=185.0)
    with pytest.raises(alip.InfeasibleILoads) as err:
        alip.solve(il)
    assert err.value.condition == "load_factor"
