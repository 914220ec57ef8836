"""twin.Dispersions: validation, TOML, and draws addressed by (seed, index)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from twin.dispersion_sources import DEFAULT_SOURCES, HARD_LIMITS, NOMINAL, Source
from twin.dispersions import Dispersions, DispersionsError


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
    cd = np.array([x["cd_scale"] for x in draws])
    weight = np.array([x["weight_lb"] for x in draws])
    assert head.min() >= -10.0 and head.max() <= 25.0  # orbiter landing limits
    assert 4.0 < head.mean() < 6.0
    assert 0.033 < cd.std() < 0.041  # 1 sigma 3.7 %
    assert 200_000 <= weight.min() and weight.max() <= 230_000
    assert abs(weight.mean() - 215_000) < 500
    ramp = np.array([x["gust_ramp_s"] for x in draws])
    assert 1.0 <= ramp.min() and ramp.max() <= 3.0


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
