"""twin.Runway: where a touchdown lands."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from twin.runway import Runway


def test_classify_each_region():
    r = Runway()
    assert r.classify(2500.0, 10.0) == ("ok", "")
    assert r.classify(-50.0, 0.0)[0] == "undershoot"
    assert r.classify(15_001.0, 0.0)[0] == "overrun"
    assert r.classify(3000.0, 151.0)[0] == "off_side"
    assert r.classify(3000.0, -151.0)[0] == "off_side"
    assert "50 ft before the threshold" in r.classify(-50.0, 0.0)[1]


def test_touchdown_zone_default_1000_to_4500():
    r = Runway()
    assert r.in_touchdown_zone(1000.0, 0.0) and r.in_touchdown_zone(4500.0, 0.0)
    assert not r.in_touchdown_zone(999.0, 0.0)
    assert not r.in_touchdown_zone(4501.0, 0.0)
    assert not r.in_touchdown_zone(2000.0, 200.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"length_ft": -1.0}, "must be > 0"),
        ({"zone_start_ft": 5000.0}, "zone_start_ft < zone_end_ft"),
        ({"zone_end_ft": 20_000.0}, "zone_end_ft <= length_ft"),
        ({"width_ft": float("nan")}, "runway.width_ft must be a finite number"),
    ],
)
def test_bad_geometry_names_the_field(kwargs, message):
    with pytest.raises(ValueError) as err:
        Runway(**kwargs)
    assert message in str(err.value)


@given(
    x=st.floats(min_value=-1e5, max_value=1e5, allow_nan=False),
    y=st.floats(min_value=-1e4, max_value=1e4, allow_nan=False),
)
def test_zone_implies_runway(x, y):
    r = Runway()
    if r.in_touchdown_zone(x, y):
        assert r.on_runway(x, y)
