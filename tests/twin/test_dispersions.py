"""twin.Dispersions: validation, TOML, and draws addressed by (seed, index)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twin.day import SensorErrors
from twin.dispersion_sources import DEFAULT_SOURCES, HARD_LIMITS, NOMINAL, Source
from twin.dispersions import (
    DAY_CLASSES,
    Dispersions,
    DispersionsError,
    day_class,
    day_classes,
)

_ROOT = Path(__file__).resolve().parents[2]
_EARLIER_SENSOR_FIELDS = {
    "altitude_bias_ft",
    "altitude_noise_ft",
    "airspeed_bias_kt",
    "nz_bias_g",
    "nz_noise_g",
    "q_bias_dps",
    "q_noise_dps",
}


def test_same_address_same_draw_and_different_addresses_differ():
    d = Dispersions.default()
    a, b = d.draw(3, 17), d.draw(3, 17)
    assert a == b
    assert a.values == b.values
    assert d.draw(3, 18).values != a.values
    assert d.draw(4, 17).values != a.values
    assert a.turbulence_seed != d.draw(3, 18).turbulence_seed


def test_draw_order_does_not_matter():
    d = Dispersions.default()
    forward = [d.draw(1, i).values for i in range(20)]
    backward = [d.draw(1, i).values for i in reversed(range(20))][::-1]
    assert forward == backward


def test_draw_is_the_same_in_another_process():
    d = Dispersions.default()
    code = (
        "from twin.dispersions import Dispersions;"
        "d = Dispersions.default().draw(5, 123);"
        "print(repr(sorted(d.values.items())), d.turbulence_seed, d.noise_seed)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    here = d.draw(5, 123)
    assert out.stdout.strip() == (
        f"{sorted(here.values.items())!r} {here.turbulence_seed} {here.noise_seed}"
    )


def test_default_draws_follow_the_stated_distributions():
    d = Dispersions.default()
    draws = [d.draw(0, i) for i in range(2000)]
    head = np.array([x["headwind_kt"] for x in draws])
    cross = np.array([x["crosswind_kt"] for x in draws])
    cd = np.array([x["cd_scale"] for x in draws])
    weight = np.array([x["weight_lb"] for x in draws])
    shear = np.array([x["wind_shear_exponent"] for x in draws])
    # the flight-rule envelope sampled uniformly: mean at the middle, sigma (hi - lo) / sqrt 12
    assert head.min() >= -10.0 and head.max() <= 25.0  # orbiter landing limits
    assert head.min() < -9.8 and head.max() > 24.8  # ... and reaches them
    assert abs(head.mean() - 7.5) < 0.6 and abs(head.std() - 35 / math.sqrt(12)) < 0.4
    assert abs(cross).max() <= 15.0 and abs(cross).max() > 14.9
    assert 0.033 < cd.std() < 0.041  # 1 sigma 3.7 %
    assert 200_000 <= weight.min() < 200_100 and 229_900 < weight.max() <= 230_000
    assert abs(weight.mean() - 215_000) < 500
    # shear exponent N(1/7, 0.06) clipped to [0.07, 0.35]: 11 % at the unstable clip
    assert shear.min() == 0.07 and shear.max() <= 0.35
    assert 0.08 < np.mean(shear == 0.07) < 0.14
    assert abs(np.median(shear) - 1 / 7) < 0.006
    ramp = np.array([x["gust_ramp_s"] for x in draws])
    assert 1.0 <= ramp.min() and ramp.max() <= 3.0
    # a navigation error: x bias N(0, 50) ft clipped +-150
    xb = np.array([x["x_bias_ft"] for x in draws])
    assert 46.0 < xb.std() < 54.0 and abs(xb).max() <= 150.0
    assert {x["x_noise_ft"] for x in draws[:20]} == {2.0}


def test_mild_set_is_the_previous_default():
    mild = Dispersions.mild()
    assert mild == Dispersions.default(day_set="mild")
    draws = [mild.draw(0, i) for i in range(2000)]
    head = np.array([x["headwind_kt"] for x in draws])
    assert 4.0 < head.mean() < 6.0 and 6.5 < head.std() < 7.5
    assert {x["wind_shear_exponent"] for x in draws} == {1 / 7}
    # no navigation errors beyond the four channels of the earlier twin
    for name in SensorErrors.field_names():
        if name not in _EARLIER_SENSOR_FIELDS:
            assert {x[name] for x in draws[:50]} == {0.0}, name
    # the sources the two sets share are drawn from the same variates: the same day
    default = Dispersions.default().draw(0, 7)
    assert mild.draw(0, 7)["cd_scale"] == default["cd_scale"]
    assert mild.draw(0, 7)["altitude_bias_ft"] == default["altitude_bias_ft"]


def test_mild_example_file_is_the_mild_set():
    d = Dispersions.from_file(_ROOT / "docs" / "examples" / "dispersions-mild.toml")
    assert d == Dispersions.mild()
    assert Dispersions.from_mapping({"day_set": "mild"}) == Dispersions.mild()


def test_day_set_is_named_and_checked():
    with pytest.raises(DispersionsError, match=r"dispersions.day_set='harsh'.*limits.*mild"):
        Dispersions.from_mapping({"day_set": "harsh"})
    with pytest.raises(DispersionsError, match="day_set"):
        Dispersions.default(day_set="harsh")
    assert Dispersions.default() != Dispersions.mild()


def test_normal_parameters_on_a_uniform_source_make_it_normal():
    d = Dispersions.from_mapping({"headwind_kt": {"mean": 0.0, "sigma": 3.0}})
    src = d.sources["headwind_kt"]
    assert (src.distribution, src.mean, src.sigma, src.lo, src.hi) == ("normal", 0.0, 3.0, -10, 25)
    # lo / hi alone keep it uniform
    src = Dispersions.from_mapping({"headwind_kt": {"lo": 15.0}}).sources["headwind_kt"]
    assert (src.distribution, src.lo, src.hi) == ("uniform", 15.0, 25.0)
    assert all(
        15.0 <= d["headwind_kt"] <= 25.0
        for d in (Dispersions(sources={"headwind_kt": src}).draw(0, i) for i in range(50))
    )


def test_day_classes_cover_the_default_set_and_label_the_bands():
    assert day_class("headwind_kt", -10.0) == "tailwind"
    assert day_class("headwind_kt", 0.0) == "light"
    assert day_class("headwind_kt", 14.999) == "light"
    assert day_class("headwind_kt", 15.0) == "strong"
    assert day_class("headwind_kt", 25.0) == "strong"
    assert day_class("headwind_kt", 25.01) is None
    assert day_class("weight_lb", 211_000.0) == "mid"
    assert day_class("weight_lb", 230_000.0) == "heavy"
    for name, bands in DAY_CLASSES.items():
        assert all(lo < hi for lo, hi, _ in bands), name
        assert all(a[1] == b[0] for a, b in zip(bands, bands[1:], strict=False)), name
    d = Dispersions.default()
    seen: dict[str, set] = {name: set() for name in DAY_CLASSES}
    for i in range(300):
        for name, label in day_classes(d.draw(2, i).values).items():
            assert label is not None, (name, i)
            seen[name].add(label)
    assert seen == {name: {b[2] for b in bands} for name, bands in DAY_CLASSES.items()}
    # the mild set rarely reaches the strong headwinds
    mild = [
        day_class("headwind_kt", Dispersions.mild().draw(2, i)["headwind_kt"]) for i in range(300)
    ]
    assert mild.count("strong") < 0.15 * 300


def test_none_set_is_the_nominal_day_every_time():
    d = Dispersions.none()
    assert d.turbulence == "none"
    for i in range(3):
        assert dict(d.draw(0, i).values) == NOMINAL


def test_from_mapping_merges_and_fixes():
    d = Dispersions.from_mapping(
        {"turbulence": "severe", "headwind_kt": {"mean": 0.0, "sigma": 3.0}, "crosswind_kt": 2.0}
    )
    assert d.turbulence == "severe"
    assert d.sources["headwind_kt"].sigma == 3.0
    assert d.sources["headwind_kt"].distribution == "normal"
    assert d.sources["headwind_kt"].lo == DEFAULT_SOURCES["headwind_kt"].lo
    assert d.sources["crosswind_kt"].distribution == "fixed"
    assert d.draw(0, 0)["crosswind_kt"] == 2.0


@pytest.mark.parametrize(
    "table, message",
    [
        ({"gusty": 1.0}, "unknown dispersion key 'gusty'"),
        ({"cd_scale": {"sigma": -0.1}}, "cd_scale.sigma=-0.1 must be >= 0"),
        ({"headwind_kt": {"hi": 40.0}}, "headwind_kt can draw values in [-10, 40] kt"),
        ({"crosswind_kt": 20.0}, "crosswind_kt"),
        ({"headwind_kt": {"lo": 5.0, "hi": 1.0}}, "lo=5.0 must be <= hi=1.0"),
        ({"turbulence": "extreme"}, "dispersions.turbulence='extreme'"),
        ({"cd_scale": {"width": 1}}, "unknown fields ['width']"),
        ({"cd_scale": "big"}, "must be a number or a table"),
        ({"weight_lb": {"distribution": "lognormal"}}, "distribution='lognormal'"),
    ],
)
def test_bad_tables_name_the_key(table, message):
    with pytest.raises(DispersionsError) as err:
        Dispersions.from_mapping(table)
    assert message in str(err.value)


def test_file_round_trip_and_bad_file(tmp_path):
    good = tmp_path / "d.toml"
    good.write_text('[dispersions]\nturbulence = "light"\ncm_scale = { sigma = 0.02 }\n')
    d = Dispersions.from_file(good)
    assert d.turbulence == "light" and d.sources["cm_scale"].sigma == 0.02
    bad = tmp_path / "bad.toml"
    bad.write_text("[dispersions\n")
    with pytest.raises(DispersionsError, match="not valid TOML"):
        Dispersions.from_file(bad)
    with pytest.raises(DispersionsError, match="cannot read"):
        Dispersions.from_file(tmp_path / "missing.toml")


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(sorted(DEFAULT_SOURCES)),
    mean=st.floats(allow_nan=True, allow_infinity=True, width=32),
    sigma=st.floats(allow_nan=True, allow_infinity=True, width=32),
)
def test_any_source_either_validates_inside_hard_limits_or_is_refused(name, mean, sigma):
    lo, hi = HARD_LIMITS[name]
    try:
        d = Dispersions.from_mapping(
            {name: {"distribution": "normal", "mean": mean, "sigma": sigma}}
        )
    except DispersionsError as exc:
        assert name in str(exc) or "dispersions" in str(exc)
        return
    src = d.sources[name]
    assert math.isfinite(src.mean) and src.sigma >= 0
    for i in range(5):
        v = d.draw(0, i)[name]
        assert lo <= v <= hi


@given(
    seed=st.integers(min_value=0, max_value=2**40), index=st.integers(min_value=0, max_value=2**40)
)
@settings(max_examples=30, deadline=None)
def test_every_default_draw_is_inside_its_clip_bounds(seed, index):
    d = Dispersions.default().draw(seed, index)
    for name, src in DEFAULT_SOURCES.items():
        assert src.lo <= d[name] <= src.hi


@pytest.mark.parametrize("seed, index", [(-1, 0), (0, -3), (1.5, 0), (True, 0)])
def test_bad_address_is_refused(seed, index):
    with pytest.raises(DispersionsError, match="must be an integer >= 0"):
        Dispersions.default().draw(seed, index)


def test_source_rejects_nan():
    with pytest.raises(DispersionsError, match="must be a number"):
        Source("normal", math.nan, 1.0).validate("x")


def test_mild_with_navigation_example_has_the_default_navigation_errors():
    d = Dispersions.from_file(_ROOT / "docs" / "examples" / "dispersions-mild-with-navigation.toml")
    mild = Dispersions.mild().sources
    for name, src in d.sources.items():
        if name in SensorErrors.field_names() and name not in _EARLIER_SENSOR_FIELDS:
            assert src == DEFAULT_SOURCES[name], name
        else:
            assert src == mild[name], name


def test_a_stable_profile_needs_a_light_wind():
    import twin
    from twin.dispersion_sources import shear_exponent_cap

    assert shear_exponent_cap(0.0) == shear_exponent_cap(10.0) == 0.35
    assert shear_exponent_cap(15.0) == shear_exponent_cap(25.0) == 0.20
    caps = [shear_exponent_cap(w) for w in np.linspace(0.0, 30.0, 61)]
    assert all(b <= a for a, b in zip(caps, caps[1:], strict=False))  # never rises with wind
    d = twin.Dispersions.default()
    draws = [d.draw(0, i) for i in range(400)]
    capped = 0
    for dr in draws:
        wind = float(np.hypot(dr["headwind_kt"], dr["crosswind_kt"]))
        assert dr["wind_shear_exponent"] <= shear_exponent_cap(wind) + 1e-12
        capped += dr["wind_shear_exponent"] == shear_exponent_cap(wind)
    assert 0 < capped < 100  # the cap bites on some strong-wind days, not on most days
    # a light-wind day keeps its drawn (stable) exponent: the cap is 0.35 there
    assert max(dr["wind_shear_exponent"] for dr in draws
               if np.hypot(dr["headwind_kt"], dr["crosswind_kt"]) < 10.0) > 0.2  # fmt: skip


def test_a_fixed_shear_exponent_is_never_capped():
    import twin

    d = twin.Dispersions.from_mapping({"wind_shear_exponent": 0.3, "headwind_kt": 25.0})
    assert d.draw(0, 0)["wind_shear_exponent"] == 0.3


# ---------------------------------------------------------------------- known before approach
def test_forecast_error_is_drawn_last_and_changes_no_other_value():
    from twin.dispersion_sources import DEFAULT_SOURCES, MILD_SOURCES

    assert list(DEFAULT_SOURCES)[-1] == list(MILD_SOURCES)[-1] == "headwind_forecast_error_kt"
    d = Dispersions.default()
    errors = np.array([d.draw(0, i)["headwind_forecast_error_kt"] for i in range(400)])
    assert abs(errors.mean()) < 0.6 and 3.5 < errors.std() < 4.5
    assert np.all(np.abs(errors) <= 12.0)
    fixed = Dispersions.none().draw(0, 0)
    assert fixed["headwind_forecast_error_kt"] == 0.0


def test_known_before_approach_is_the_weight_and_the_clipped_forecast():
    from twin.forecast import KNOWN_BEFORE_APPROACH, known_before_approach

    d = Dispersions.default()
    for i in range(50):
        v = d.draw(3, i).values
        known = known_before_approach(v)
        assert tuple(known) == KNOWN_BEFORE_APPROACH
        assert known["weight_lb"] == v["weight_lb"]
        raw = v["headwind_kt"] + v["headwind_forecast_error_kt"]
        assert known["headwind_kt"] == min(max(raw, -10.0), 25.0)
    assert (
        known_before_approach(
            {"weight_lb": 2e5, "headwind_kt": -8.0, "headwind_forecast_error_kt": -5.0}
        )["headwind_kt"]
        == -10.0
    )
