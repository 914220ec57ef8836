"""Validation of the frozen configuration dataclasses and of the --aero parser."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

import twin
from twin.vehicle import SCALE_RANGE, parse_aero


def test_defaults_and_perturbed():
    v = twin.Vehicle()
    assert v.scales() == {"drag": 1.0, "lift": 1.0, "pitch_moment": 1.0}
    p = v.perturbed(drag=1.11, lift=0.99, pitch_moment=1.13)
    assert (p.drag, p.lift, p.pitch_moment) == (1.11, 0.99, 1.13)
    assert v.drag == 1.0  # frozen original untouched
    with pytest.raises(ValueError, match="unknown perturbation"):
        v.perturbed(cd=1.1)


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_scale_validation(x):
    lo, hi = SCALE_RANGE
    if math.isfinite(x) and lo <= x <= hi:
        assert twin.Vehicle(drag=x).drag == x
    else:
        with pytest.raises(ValueError, match="drag"):
            twin.Vehicle(drag=x)


@given(st.floats(-100, 100))
def test_wind_validation(w):
    if abs(w) <= 40:
        assert twin.Disturbances(headwind_kt=w).headwind_kt == w
    else:
        with pytest.raises(ValueError, match=r"headwind_kt.*\[-40"):
            twin.Disturbances(headwind_kt=w)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"flex": 1}, "flex"),
        ({"turbulence": "extreme"}, "turbulence"),
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"crosswind_kt": float("nan")}, "crosswind_kt"),
    ],
)
def test_disturbance_errors_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        twin.Disturbances(**kwargs)


def test_weight_and_mode_params_validation():
    with pytest.raises(ValueError, match="weight_lb"):
        twin.Vehicle(weight_lb=50_000.0)
    with pytest.raises(ValueError, match="freq_hz"):
        twin.FlexParams(freq_hz=50.0)
    with pytest.raises(ValueError, match="mass_lb"):
        twin.SloshParams(mass_lb=5000.0)


@given(
    st.dictionaries(
        st.sampled_from(["drag", "lift", "pitch_moment"]),
        st.floats(0.5, 1.5, allow_nan=False),
        min_size=1,  # an empty --aero is no option at all (the commands do not parse it)
    )
)
def test_parse_aero_roundtrip(d):
    text = ",".join(f"{k}={v!r}" for k, v in d.items())
    assert parse_aero(text) == d


@pytest.mark.parametrize(
    "text, msg",
    [
        ("drag", "not key=value"),
        ("cd=1.1", "unknown key 'cd'"),
        ("drag=abc", "not a number"),
        ("drag=1,drag=1.1", "twice"),
        ("lift=inf", "not finite"),
        # the rules of the former second parser (sbo.landing.spec), now the one parser's too
        ("lift=-1", "not positive"),
        ("pitch_moment=0", "not positive"),
        ("drag=nan", "not finite"),
        ("", "at least one"),
        (" , ", "at least one"),
    ],
)
def test_parse_aero_errors(text, msg):
    with pytest.raises(ValueError, match=msg) as exc:
        parse_aero(text)
    assert str(exc.value).startswith("--aero: ") and "\n" not in str(exc.value)


def test_parse_aero_strips_spaces_and_leaves_ranges_to_the_vehicle():
    assert parse_aero(" drag = 1.1 ,, lift=0.9 ") == {"drag": 1.1, "lift": 0.9}
    assert parse_aero("pitch_moment=3") == {"pitch_moment": 3.0}  # Vehicle refuses it
    with pytest.raises(ValueError, match="pitch_moment"):
        twin.Vehicle(**parse_aero("pitch_moment=3"))


def test_import_does_not_start_jsbsim():
    import subprocess
    import sys

    code = "import sys, twin; print('jsbsim' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_timing_constants_come_from_the_xml():
    import xml.etree.ElementTree as ET

    import aircraft

    root = ET.parse(aircraft.model_path("hv")).getroot()
    props = {p.text.strip(): float(p.get("value")) for p in root.iter("property") if p.get("value")}
    assert twin.GEAR_DEPLOY_TIME_S == props["fcs/gear-deploy-time-s"]
    assert twin.SPEEDBRAKE_RATE_DPS == props["fcs/speedbrake-rate-dps"]
    assert 1.0 <= twin.GEAR_DEPLOY_TIME_S <= 10.0
    assert 5.0 <= twin.SPEEDBRAKE_RATE_DPS <= 20.0


def test_mode_params_type_checked():
    with pytest.raises(ValueError, match="flex_params"):
        twin.Disturbances(flex_params={"freq_hz": 4.0})
    with pytest.raises(ValueError, match="slosh_params"):
        twin.Disturbances(slosh_params=None)
    d = twin.Disturbances(flex_params=twin.FlexParams(freq_hz=3.0))
    assert d.flex_params.freq_hz == 3.0
