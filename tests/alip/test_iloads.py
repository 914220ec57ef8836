"""ILoads: construction, validation messages, conversions, files."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from alip import ILoads, ILoadsError
from alip.iloads import ILOAD_SPECS

NAMES = ILoads.names()


def test_thirteen_named_iloads_with_the_required_ones():
    assert len(NAMES) == 13
    for required in (
        "qbar_ref_psf",
        "v_land_keas",
        "gamma_steep_deg",
        "gamma_shallow_deg",
        "r_flare_ft",
    ):
        assert required in NAMES


def test_nominal_is_inside_bounds_and_round_trips():
    nominal = ILoads.nominal()
    for name, (lo, hi) in ILoads.bounds().items():
        assert lo <= getattr(nominal, name) <= hi
        assert lo < hi
    assert ILoads.from_dict(nominal.to_dict()) == nominal
    assert ILoads.from_vector(nominal.to_vector()) == nominal
    assert list(nominal.to_dict()) == list(NAMES)


@given(
    index=st.integers(0, len(ILOAD_SPECS) - 1),
    offset=st.floats(1e-6, 1e6, allow_nan=False),
    above=st.booleans(),
)
def test_out_of_range_value_names_field_value_and_range(index, offset, above):
    spec = ILOAD_SPECS[index]
    width = spec.hi - spec.lo
    value = spec.hi + offset * width if above else spec.lo - offset * width
    with pytest.raises(ILoadsError) as err:
        ILoads.from_dict({spec.name: value})
    message = str(err.value)
    assert spec.name in message
    assert f"[{spec.lo:g}, {spec.hi:g}]" in message
    assert err.value.field == spec.name


@given(
    index=st.integers(0, len(ILOAD_SPECS) - 1), bad=st.sampled_from([math.nan, math.inf, -math.inf])
)
def test_non_finite_values_are_rejected(index, bad):
    spec = ILOAD_SPECS[index]
    with pytest.raises(ILoadsError, match=spec.name):
        ILoads.from_dict({spec.name: bad})


@given(
    index=st.integers(0, len(ILOAD_SPECS) - 1),
    bad=st.one_of(
        st.text(max_size=5), st.none(), st.booleans(), st.lists(st.integers(), max_size=2)
    ),
)
def test_wrong_types_are_rejected(index, bad):
    spec = ILOAD_SPECS[index]
    with pytest.raises(ILoadsError, match=spec.name):
        ILoads.from_dict({spec.name: bad})


@given(st.text(min_size=1, max_size=20).filter(lambda s: s not in NAMES))
def test_unknown_names_are_rejected(name):
    with pytest.raises(ILoadsError, match="unknown i-load"):
        ILoads.from_dict({name: 1.0})


def test_missing_names_rejected_when_not_partial():
    values = ILoads.nominal().to_dict()
    del values["sigma_ft"]
    with pytest.raises(ILoadsError, match="missing i-load.*sigma_ft"):
        ILoads.from_dict(values, partial=False)


@settings(max_examples=40)
@given(st.lists(st.floats(0.0, 1.0), min_size=13, max_size=13))
def test_every_point_of_the_box_constructs(u):
    b = np.array(list(ILoads.bounds().values()))
    x = b[:, 0] + np.array(u) * (b[:, 1] - b[:, 0])
    il = ILoads.from_vector(x)
    np.testing.assert_allclose(il.to_vector(), x)


def test_partial_json_and_toml_files(tmp_path):
    j = tmp_path / "a.json"
    j.write_text(json.dumps({"v_land_keas": 190, "sigma_ft": 1000}))
    il = ILoads.from_file(j)
    assert il.v_land_keas == 190 and il.sigma_ft == 1000
    assert il.r_flare_ft == ILoads.nominal().r_flare_ft
    t = tmp_path / "a.toml"
    t.write_text("[iloads]\nv_land_keas = 200.0\nh_gear_ft = 250\n")
    il = ILoads.from_file(t)
    assert il.v_land_keas == 200 and il.h_gear_ft == 250


@pytest.mark.parametrize(
    "suffix, text, match",
    [
        (".json", "{not json", "not valid JSON"),
        (".toml", "v_land_keas = = 3", "not valid TOML"),
        (".json", '{"v_land_keas": NaN}', "v_land_keas"),
        (".json", '{"v_land_keas": "fast"}', "v_land_keas"),
        (".json", "[1, 2, 3]", "table of name"),
        (".toml", "v_land_keas = 500.0", r"v_land_keas = 500 KEAS is out of range"),
    ],
)
def test_bad_files_give_clear_errors(tmp_path, suffix, text, match):
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    with pytest.raises(ILoadsError, match=match):
        ILoads.from_file(path)


def test_missing_file(tmp_path):
    with pytest.raises(ILoadsError, match="cannot read"):
        ILoads.from_file(tmp_path / "nope.json")


def test_frozen():
    il = ILoads.nominal()
    with pytest.raises(AttributeError):
        il.v_land_keas = 100.0  # type: ignore[misc]
